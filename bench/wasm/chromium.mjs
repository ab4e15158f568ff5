// The wasm half of the wasm/native comparison in headless Chromium: serves the wasm-bindgen
// (web target) build of meshcolors-bench-wasm on 127.0.0.1, loads it in a page, times every
// unit there (median of 15 runs, performance.now) and prints `name,seconds` lines as CSV,
// then the browser's version on stderr. Usage: node chromium.mjs PKG_DIR
// (Chromium's flags, launch and the server: tests/browser/harness.mjs; CHROMIUM overrides
// /usr/bin/chromium).
import { resolve } from "node:path";
import { FLAGS, launch, serve } from "../../tests/browser/harness.mjs";

const pkg = resolve(process.argv[2]);

const page_html = `<!doctype html><meta charset="utf-8"><title>wasm units</title><script type="module">
import init, { unit_count, unit_name, run_unit } from "./meshcolors_bench_wasm.js";
try {
  await init();
  const rows = [];
  for (let i = 0; i < unit_count(); i++) {
    const t = [];
    for (let k = 0; k < 15; k++) {
      const start = performance.now();
      run_unit(i);
      t.push((performance.now() - start) / 1e3);
    }
    t.sort((a, b) => a - b);
    rows.push([unit_name(i), t[t.length >> 1]]);
  }
  window.results = rows;
} catch (e) {
  window.failure = String(e);
}
</script>`;
const server = await serve(pkg, { "/": page_html, "/index.html": page_html });
const browser = await launch(FLAGS.webgl2);
let code = 0;
try {
  const page = await browser.newPage();
  await page.goto(`http://127.0.0.1:${server.address().port}/`);
  await page.waitForFunction(() => window.results || window.failure, null, { timeout: 600000, polling: 500 });
  const failure = await page.evaluate(() => window.failure || null);
  if (failure) throw new Error(failure);
  const rows = await page.evaluate(() => window.results);
  console.log("unit,chromium_s");
  for (const [name, s] of rows) console.log(`${name},${s}`);
  console.error(`Chromium ${browser.version()}`);
} catch (e) {
  console.error(`wasm units in Chromium failed: ${e.message}`);
  code = 1;
} finally {
  await browser.close();
  server.close();
}
process.exit(code);
