// The browser build's download and start: loads the page N times in headless Chromium
// (WebGL2, a fresh profile each time, served from 127.0.0.1) and reports the wasm's size and
// the time from navigation to the first drawn frame (median, min, max), for the build in
// web/pkg or in the directory given. Prints one JSON line.
//
// Usage: node load-time.mjs [PKG_DIR] [--runs N]
import { stat } from "node:fs/promises";
import { join, resolve, dirname } from "node:path";
import { fileURLToPath } from "node:url";
import { FLAGS, launch, serve } from "./harness.mjs";

const root = resolve(dirname(fileURLToPath(import.meta.url)), "../..");
const args = process.argv.slice(2);
const runsAt = args.indexOf("--runs");
const runs = runsAt >= 0 ? Number(args[runsAt + 1]) : 5;
const pkg = resolve(args.find((a, i) => !a.startsWith("--") && (runsAt < 0 || i !== runsAt + 1)) || join(root, "web/pkg"));
const files = { "/web/pkg/meshcolor_studio_bg.wasm": join(pkg, "meshcolor_studio_bg.wasm"), "/web/pkg/meshcolor_studio.js": join(pkg, "meshcolor_studio.js") };
const server = await serve(root, {}, files);
const port = server.address().port;
const times = [];
for (let i = 0; i < runs; i++) {
  const browser = await launch(FLAGS.webgl2);
  try {
    const page = await browser.newPage({ viewport: { width: 1200, height: 760 } });
    const t0 = Date.now();
    await page.goto(`http://127.0.0.1:${port}/index.html?backend=webgl2`);
    await page.waitForFunction(() => window.meshcolorError || (window.meshcolor && JSON.parse(window.meshcolor.status()).drawn === true), null, { timeout: 180000 });
    const error = await page.evaluate(() => window.meshcolorError || null);
    if (error) throw new Error(error);
    times.push(Date.now() - t0);
  } finally {
    await browser.close();
  }
}
server.close();
times.sort((a, b) => a - b);
console.log(JSON.stringify({ pkg, wasm_bytes: (await stat(files["/web/pkg/meshcolor_studio_bg.wasm"])).size, runs, first_frame_ms_median: times[times.length >> 1], first_frame_ms_min: times[0], first_frame_ms_max: times[times.length - 1] }));
