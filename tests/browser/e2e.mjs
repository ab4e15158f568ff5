// End-to-end test of the browser build in real headless Chromium, with WebGPU and with
// WebGL2: the page loads, the default scene renders (pixels checked), a mouse drag over the
// mesh paints a stroke in the brush color, Ctrl+Z restores the pixels, a recovery snapshot
// goes to IndexedDB and a reload offers and restores it, and the console has no errors.
// Writes screenshots and a JSON summary to target/test-output/.
//
// Usage: node e2e.mjs [webgpu] [webgl2]   (both by default). Needs web/pkg (scripts/build-web.sh).
import { mkdir, writeFile, stat } from "node:fs/promises";
import { join, resolve, dirname } from "node:path";
import { fileURLToPath } from "node:url";
import { FLAGS, launch, serve } from "./harness.mjs";
import { PNG } from "pngjs";

const root = resolve(dirname(fileURLToPath(import.meta.url)), "../..");
const out = join(root, "target/test-output");
const modes = process.argv.slice(2).length ? process.argv.slice(2) : ["webgpu", "webgl2"];
const server = await serve(root);
const port = server.address().port;

const expectedBackend = { webgl2: "Gl", webgpu: "BrowserWebGpu" };

const decode = (buffer) => PNG.sync.read(buffer);
const pixel = (png, x, y) => {
  const i = (Math.round(y) * png.width + Math.round(x)) * 4;
  return [png.data[i], png.data[i + 1], png.data[i + 2]];
};
const isGreen = ([r, g, b]) => g > 90 && r < 0.6 * g && b < 0.6 * g;
const near = (a, b, tol) => a.every((v, i) => Math.abs(v - b[i]) <= tol);

await mkdir(out, { recursive: true });
const summary = {};
let failed = false;
for (const mode of modes) {
  const errors = [];
  const browser = await launch(FLAGS[mode]);
  try {
    const page = await browser.newPage({ viewport: { width: 1200, height: 760 }, deviceScaleFactor: 1 });
    page.on("console", (m) => { if (m.type() === "error") errors.push(m.text()); });
    page.on("pageerror", (e) => errors.push(String(e)));
    const started = Date.now();
    await page.goto(`http://127.0.0.1:${port}/index.html?backend=${mode}`);
    await page.waitForFunction(() => window.meshcolorError || (window.meshcolor && JSON.parse(window.meshcolor.status()).drawn === true), null, { timeout: 180000 });
    const pageError = await page.evaluate(() => window.meshcolorError || null);
    if (pageError) throw new Error(`the page reports: ${pageError}`);
    const status = async () => JSON.parse(await page.evaluate(() => window.meshcolor.status()));
    let s = await status();
    const loadMs = Date.now() - started;
    if (s.backend !== expectedBackend[mode]) throw new Error(`expected backend ${expectedBackend[mode]}, got ${s.backend}`);
    const [vx, vy, vw, vh] = s.viewport;
    const settle = async () => { await page.mouse.move(3, 3); await page.waitForTimeout(700); };
    await settle();
    const shot = async (name) => {
      const buffer = await page.screenshot();
      await writeFile(join(out, `browser-${mode}-${name}.png`), buffer);
      return decode(buffer);
    };
    const first = await shot("first-frame");
    // The default scene: the corner of the viewport is background, its centre is mesh, and
    // the mesh covers a good share of the viewport.
    const background = pixel(first, vx + 4, vy + 4);
    const center = pixel(first, vx + vw / 2, vy + vh / 2);
    if (near(center, background, 12)) throw new Error(`the viewport centre ${center} looks like the background ${background}`);
    let covered = 0, total = 0;
    for (let y = vy; y < vy + vh; y += 8) for (let x = vx; x < vx + vw; x += 8) { total++; if (!near(pixel(first, x, y), background, 12)) covered++; }
    if (covered < 0.08 * total) throw new Error(`only ${covered} of ${total} sampled viewport pixels show the mesh`);
    // A stroke: green brush, drag across the middle of the mesh.
    await page.evaluate(() => window.meshcolor.set_brush(0, 220, 0, 14));
    const y = vy + vh * 0.58;
    const x0 = vx + vw * 0.40, x1 = vx + vw * 0.60;
    const line = [];
    for (let i = 0; i <= 40; i++) line.push([x0 + (x1 - x0) * i / 40, y]);
    const onMesh = line.filter(([x, yy]) => !near(pixel(first, x, yy), background, 12));
    if (onMesh.length < 20) throw new Error("the stroke line misses the mesh");
    await page.mouse.move(x0, y);
    await page.mouse.down();
    const frameTimes = [];
    for (let i = 1; i <= 30; i++) {
      await page.mouse.move(x0 + (x1 - x0) * i / 30, y);
      await page.waitForTimeout(30);
      frameTimes.push((await status()).frame_ms);
    }
    await page.mouse.up();
    await page.waitForFunction(() => JSON.parse(window.meshcolor.status()).undo === 1, null, { timeout: 30000 });
    await settle();
    const painted = await shot("painted");
    const green = onMesh.filter(([x, yy]) => isGreen(pixel(painted, x, yy))).length;
    if (green < 0.6 * onMesh.length) throw new Error(`only ${green} of ${onMesh.length} points under the stroke turned green`);
    // Ctrl+Z restores the pixels.
    await page.keyboard.press("Control+z");
    await page.waitForFunction(() => { const s = JSON.parse(window.meshcolor.status()); return s.undo === 0 && s.redo === 1; }, null, { timeout: 30000 });
    await settle();
    const undone = await shot("undone");
    const restored = onMesh.filter(([x, yy]) => near(pixel(undone, x, yy), pixel(first, x, yy), 3)).length;
    if (restored < onMesh.length) {
      const diffs = onMesh.filter(([x, yy]) => !near(pixel(undone, x, yy), pixel(first, x, yy), 3)).map(([x, yy]) => `${pixel(first, x, yy)} -> ${pixel(undone, x, yy)}`);
      throw new Error(`undo restored ${restored} of ${onMesh.length} points; differing: ${diffs.join("; ")}`);
    }
    // Recovery: the unsaved work goes to IndexedDB, a reload offers it, Recover restores it.
    await page.waitForFunction(() => typeof window.meshcolorSnapshotNow === "function", null, { timeout: 30000 });
    const wrote = await page.evaluate(() => window.meshcolorSnapshotNow());
    if (!wrote) throw new Error("no recovery snapshot was written after the edits");
    const facesBefore = (await status()).faces;
    await page.reload();
    await page.waitForFunction(() => window.meshcolor && JSON.parse(window.meshcolor.status()).drawn === true, null, { timeout: 180000 });
    await page.waitForSelector("#recovery", { state: "visible", timeout: 30000 });
    await page.click("#recover");
    await page.waitForFunction(() => JSON.parse(window.meshcolor.status()).message.startsWith("recovered unsaved work"), null, { timeout: 60000 });
    if ((await status()).faces !== facesBefore) throw new Error("the recovered document has another face count");
    if (errors.length) throw new Error(`console errors: ${errors.join(" | ")}`);
    frameTimes.sort((a, b) => a - b);
    s = await status();
    summary[mode] = { backend: s.backend, load_to_first_frame_ms: loadMs, painting_frame_ms_median: frameTimes[frameTimes.length >> 1], stroke_points_green: `${green}/${onMesh.length}` };
    console.log(`${mode}: ok`, JSON.stringify(summary[mode]));
  } catch (e) {
    failed = true;
    console.error(`${mode}: FAILED: ${e.message}${errors.length ? `\nconsole errors: ${errors.join("\n")}` : ""}`);
  } finally {
    await browser.close();
  }
}
server.close();
try {
  summary.wasm_bytes = (await stat(join(root, "web/pkg/meshcolor_studio_bg.wasm"))).size;
} catch { /* no build */ }
await writeFile(join(out, "browser-summary.json"), JSON.stringify(summary, null, 2));
process.exit(failed ? 1 : 0);
