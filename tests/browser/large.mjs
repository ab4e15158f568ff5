// Painting a real-size mesh in the browser build (headless Chromium, WebGPU and WebGL2): the
// page opens a 202 520-triangle scan of the Stanford dragon (the file is fetched and opened
// as a dropped file is, in the import worker and then in steps, once cancelled with Escape;
// the page's longest frame gap meanwhile is recorded and bounded as the export's), then a dozen strokes of varied radius and color are dragged over it
// with the mouse, with undo and redo between them. After every stroke the status must show
// no error and one more undo step; at the end the last stroke's color must be on screen, the
// recovery journal is pumped into IndexedDB, and the figures are recorded: Chromium's resident
// memory (all its processes), the wasm memory, the atlas on the GPU, and the time each
// snapshot task spent on the UI thread; then Export glTF runs in its Web Worker, cancelled
// once with Escape and then to its download, while the page's animation frames are timed (the
// longest gap may exceed the one while the pointer moves over the scan by 2 s at most).
//
// Usage: node large.mjs PLY [webgpu] [webgl2] [--strokes N] [--report FILE.md]. Writes
// target/test-output/browser-large.json (and the report when asked). Needs web/pkg.
import { mkdir, writeFile } from "node:fs/promises";
import { basename, join, resolve, dirname } from "node:path";
import { fileURLToPath } from "node:url";
import { FLAGS, launch, serve, treeMemory } from "./harness.mjs";
import { PNG } from "pngjs";

const root = resolve(dirname(fileURLToPath(import.meta.url)), "../..");
const out = join(root, "target/test-output");
const args = process.argv.slice(2);
const reportAt = args.indexOf("--report");
const report = reportAt >= 0 ? args.splice(reportAt, 2)[1] : null;
const strokesAt = args.indexOf("--strokes");
const STROKES = strokesAt >= 0 ? Number(args.splice(strokesAt, 2)[1]) : 12;
const [ply, ...rest] = args;
if (!ply) throw new Error("usage: node large.mjs PLY [webgpu] [webgl2] [--report FILE.md]");
const modes = rest.length ? rest : ["webgpu", "webgl2"];
const server = await serve(root, {}, { "/large.ply": resolve(ply) });
const port = server.address().port;

const pixel = (png, x, y) => {
  const i = (Math.round(y) * png.width + Math.round(x)) * 4;
  return [png.data[i], png.data[i + 1], png.data[i + 2]];
};
const near = (a, b, tol) => a.every((v, i) => Math.abs(v - b[i]) <= tol);
const mib = (b) => (b / 1048576).toFixed(1);

await mkdir(out, { recursive: true });
const summary = { mesh: basename(ply) };
let failed = false;
for (const mode of modes) {
  const errors = [];
  const browser = await launch(FLAGS[mode]);
  const pid = process.pid; // Chromium's processes are this script's descendants
  try {
    const page = await browser.newPage({ viewport: { width: 1200, height: 760 }, deviceScaleFactor: 1 });
    page.on("console", (m) => { if (m.type() === "error") errors.push(m.text()); });
    page.on("pageerror", (e) => errors.push(String(e)));
    await page.goto(`http://127.0.0.1:${port}/index.html?backend=${mode}`);
    await page.waitForFunction(() => window.meshcolorError || (window.meshcolor && JSON.parse(window.meshcolor.status()).drawn === true), null, { timeout: 180000 });
    const status = async () => JSON.parse(await page.evaluate(() => window.meshcolor.status()));
    // The longest gap between two of the page's animation frames while `run` runs.
    const frameGaps = async (run) => {
      await page.evaluate(() => {
        window.__gaps = { max: 0, last: performance.now(), on: true };
        const tick = (t) => { const g = window.__gaps; g.max = Math.max(g.max, t - g.last); g.last = t; if (g.on) requestAnimationFrame(tick); };
        requestAnimationFrame(tick);
      });
      const r = await run();
      return [r, await page.evaluate(() => { window.__gaps.on = false; return window.__gaps.max; })];
    };
    // Open the scan as a dropped file is opened (its bytes and its name): read and imported in
    // the import worker, then built in steps on the page. Once cancelled with Escape while the
    // worker imports (the bunny stays), then to the end, with the page's frames timed.
    await page.evaluate(async () => { window.__scan = new Uint8Array(await (await fetch("/large.ply")).arrayBuffer()); });
    const before = await status();
    await page.evaluate(() => window.meshcolor.open_file("dragon.ply", window.__scan.slice(), false));
    await page.waitForFunction(() => JSON.parse(window.meshcolor.status()).opening !== null, null, { timeout: 10000 });
    await page.keyboard.press("Escape");
    await page.waitForFunction(() => JSON.parse(window.meshcolor.status()).opening === null, null, { timeout: 10000 });
    let s = await status();
    if (s.faces !== before.faces || !/not opened/.test(s.message)) throw new Error(`Escape did not cancel the open: ${s.faces} faces, “${s.message}”`);
    const openSteps = new Set();
    const opened = Date.now();
    const [, openGap] = await frameGaps(async () => {
      await page.evaluate(() => window.meshcolor.open_file("dragon.ply", window.__scan, false));
      for (;;) {
        const st = await status();
        if (st.opening) openSteps.add(st.opening.step);
        else if (st.faces > 200000 && st.drawn) break;
        else if (Date.now() - opened > 300000) throw new Error(`the scan did not open: “${st.message}”`);
        await page.waitForTimeout(20);
      }
    });
    const openMs = Date.now() - opened;
    for (const step of ["reading and importing", "preparing the canvas", "building the atlas"]) {
      if (!openSteps.has(step)) throw new Error(`opening never showed “${step}” (${[...openSteps].join(", ")})`);
    }
    if (process.env.MESHCOLOR_VERBOSE) console.log(`${mode}: opened in ${openMs} ms, longest frame gap ${openGap} ms`);
    s = await status();
    const faces = s.faces;
    const [vx, vy, vw, vh] = s.viewport;
    // The pointer parked in the viewport's bottom-right corner: background, no tooltip.
    const settle = async () => { await page.mouse.move(vx + vw - 3, vy + vh - 3); await page.waitForTimeout(500); };
    await settle();
    const first = PNG.sync.read(await page.screenshot());
    const background = pixel(first, vx + 4, vy + 4);
    const onMesh = (png, x, y) => !near(pixel(png, x, y), background, 12);
    const colors = [[230, 30, 30], [30, 200, 40], [40, 60, 230], [240, 200, 20], [200, 40, 200], [20, 210, 210]];
    const strokeMs = [];
    let undo = s.undo, lastLine = [], lastColor = null;
    await page.evaluate(() => window.meshcolor.clear_latency());
    for (let i = 0; i < STROKES; i++) {
      const color = colors[i % colors.length];
      const radius = [6, 14, 30, 10, 22, 4][i % 6];
      await page.evaluate(([c, r]) => window.meshcolor.set_brush(c[0], c[1], c[2], r), [color, radius]);
      const y = vy + vh * (0.25 + 0.5 * (i / (STROKES - 1)));
      const line = [];
      for (let k = 0; k <= 60; k++) {
        const x = vx + vw * (0.2 + 0.6 * k / 60);
        if (onMesh(first, x, y)) line.push([x, y]);
      }
      if (line.length < 4) continue;
      const t0 = Date.now();
      await page.mouse.move(line[0][0], line[0][1]);
      await page.mouse.down();
      for (const [x, yy] of line.slice(1).filter((_, k) => k % 2 === 0)) {
        await page.mouse.move(x, yy, { steps: 2 });
      }
      await page.mouse.up();
      await page.waitForFunction((u) => JSON.parse(window.meshcolor.status()).undo > u, undo, { timeout: 120000 });
      strokeMs.push(Date.now() - t0);
      if (process.env.MESHCOLOR_VERBOSE) console.log(`${mode}: stroke ${i + 1} (radius ${radius}) took ${Date.now() - t0} ms`, (await status()).message);
      s = await status();
      undo = s.undo;
      if (/error|do not match|failed/i.test(s.message)) throw new Error(`after stroke ${i + 1}: the status says “${s.message}”`);
      [lastLine, lastColor] = [line, color];
      if (i === 4 || i === 8) {
        // Undo and redo between strokes.
        await page.keyboard.press("Control+z");
        await page.waitForFunction((u) => JSON.parse(window.meshcolor.status()).undo === u - 1, undo, { timeout: 60000 });
        await page.keyboard.press("Control+y");
        await page.waitForFunction((u) => JSON.parse(window.meshcolor.status()).undo === u, undo, { timeout: 60000 });
      }
    }
    if (strokeMs.length < STROKES - 2) throw new Error(`only ${strokeMs.length} strokes found the mesh`);
    // The CPU side of the pointer moves: input read to atlas upload submitted, per frame.
    const latency = (await status()).stroke_input_to_upload;
    await settle();
    const painted = PNG.sync.read(await page.screenshot());
    await writeFile(join(out, `browser-large-${mode}.png`), PNG.sync.write(painted));
    const close = (c) => lastLine.filter(([x, yy]) => near(pixel(painted, x, yy), c, 90)).length;
    const shown = close(lastColor);
    if (shown < 0.4 * lastLine.length) throw new Error(`only ${shown} of ${lastLine.length} points under the last stroke show its color`);
    // The recovery journal, one record per task.
    await page.waitForFunction(() => typeof window.meshcolorSnapshotNow === "function", null, { timeout: 30000 });
    await page.evaluate(() => window.meshcolorSnapshotNow());
    const snapshotTimes = await page.evaluate(() => window.meshcolorSnapshotTimes.slice());
    if (!snapshotTimes.length) throw new Error("no recovery records were written");
    // Memory after the painting, then after a save (the project file from the canvas's mip
    // chain), then the earlier snapshot (the whole project file rebuilt from a copy of the
    // samples, on the UI thread: what every snapshot did before the journal) is timed last,
    // since what it allocates stays in the wasm memory.
    const measure = async (label) => {
      const perProcess = {};
      const memory = await treeMemory(pid, perProcess);
      if (process.env.MESHCOLOR_VERBOSE) console.log(`${mode}: memory ${label} by process type (MiB) ${JSON.stringify(Object.fromEntries(Object.entries(perProcess).map(([k, v]) => [k, `rss ${mib(v.rss)} pss ${mib(v.pss)}`])))}`);
      const wasm = await page.evaluate(() => window.meshcolorWasmMemory ? window.meshcolorWasmMemory() : 0);
      return { ...memory, wasm };
    };
    const memory = await measure("after painting");
    const timed = (fromChain) => page.evaluate((c) => { const t = performance.now(); const n = window.meshcolor.project_file_len(c); return [performance.now() - t, n]; }, fromChain);
    const [saveMs, saveBytes] = await timed(true);
    if (!saveBytes) throw new Error("the project file could not be written");
    const saved = await measure("after a save");
    const [fullMs, fullBytes] = await timed(false);
    if (fullBytes !== saveBytes) throw new Error(`the project file from the chain has ${saveBytes} bytes, rebuilt ${fullBytes}`);
    // Export glTF runs in a Web Worker: the page keeps drawing frames (the longest gap between
    // two animation frames is recorded), the status shows its stages, and it is cancelled
    // with Escape once, then let run to its download.
    await page.mouse.click(vx + vw - 3, vy + vh - 3);
    // For comparison: the longest gap while the pointer moves over the scan for 3 s (each move
    // draws a frame, as the job's progress does; SwiftShader draws the 202k faces in software).
    const [, idleGap] = await frameGaps(async () => {
      for (let k = 0; k < 30; k++) {
        await page.mouse.move(vx + vw * (0.3 + 0.4 * (k % 10) / 10), vy + vh / 2);
        await page.waitForTimeout(100);
      }
      await page.mouse.move(vx + vw - 3, vy + vh - 3);
    });
    const stages = new Set();
    let maxFraction = 0;
    const [, cancelGap] = await frameGaps(async () => {
      await page.keyboard.press("Control+Shift+e");
      await page.waitForFunction(() => { const j = JSON.parse(window.meshcolor.status()).job; return j && j.stage === "viewer atlas" && j.fraction > 0; }, null, { timeout: 120000 });
      await page.keyboard.press("Escape");
      await page.waitForFunction(() => JSON.parse(window.meshcolor.status()).job === null, null, { timeout: 10000 });
    });
    s = await status();
    if (!/cancelled/.test(s.message)) throw new Error(`Escape did not cancel the export: “${s.message}”`);
    const exportStarted = Date.now();
    const [exported, exportGap] = await frameGaps(async () => {
      const download = page.waitForEvent("download", { timeout: 590000 });
      await page.keyboard.press("Control+Shift+e");
      await page.waitForFunction(() => JSON.parse(window.meshcolor.status()).job !== null, null, { timeout: 30000 });
      for (;;) {
        const j = (await status()).job;
        if (!j) break;
        stages.add(j.stage);
        maxFraction = Math.max(maxFraction, j.fraction);
        await page.waitForTimeout(250);
      }
      return download;
    });
    const exportMs = Date.now() - exportStarted;
    if (exported.suggestedFilename() !== "dragon.glb") throw new Error(`the export downloaded ${exported.suggestedFilename()}`);
    for (const stage of ["viewer atlas", "texture page 1 of 1"]) {
      if (![...stages].some((x) => x.startsWith(stage.split(" of")[0]))) throw new Error(`the export never showed “${stage}” (${[...stages].join(", ")})`);
    }
    // Done on the page, the export would hold it for its whole run (25–33 s); in the worker the
    // page draws as it does when the pointer moves, give or take its start and its end (the
    // document's journal, the files handed back) and the CPU the worker takes from the page and
    // SwiftShader on this 2-core machine: 633–1733 ms were measured, so 2 s over the pointer's.
    // Opening: the import in the worker, then each step on the page in its own frame (433–600 ms
    // were measured against 400 ms for the pointer; on the page the open held it 0.7–0.8 s).
    if (openGap > idleGap + 1000) throw new Error(`the page froze while the scan opened: ${openGap.toFixed(0)} ms between two frames, ${idleGap.toFixed(0)} ms while the pointer moved`);
    if (Math.max(exportGap, cancelGap) > idleGap + 2000) throw new Error(`the page froze during the export: ${exportGap.toFixed(0)} ms (cancelled run ${cancelGap.toFixed(0)} ms) between two frames, ${idleGap.toFixed(0)} ms while the pointer moved`);
    s = await status();
    const wasm = memory.wasm;
    if (errors.length) throw new Error(`console errors: ${errors.join(" | ")}`);
    strokeMs.sort((a, b) => a - b);
    snapshotTimes.sort((a, b) => a - b);
    summary[mode] = {
      faces,
      open_ms: openMs,
      open_longest_frame_gap_ms: openGap,
      open_steps_seen: [...openSteps],
      strokes: strokeMs.length,
      stroke_ms_median: strokeMs[strokeMs.length >> 1],
      last_stroke_points_shown: `${shown}/${lastLine.length}`,
      input_to_upload_frames: latency.frames,
      input_to_upload_ms_median: latency.median_ms,
      input_to_upload_ms_max: latency.max_ms,
      chromium_rss_bytes: memory.rss,
      chromium_pss_bytes: memory.pss,
      wasm_memory_bytes: wasm,
      chromium_pss_after_save_bytes: saved.pss,
      wasm_memory_after_save_bytes: saved.wasm,
      gpu_atlas_bytes: s.gpu_atlas_bytes,
      cpu_atlas_bytes: s.atlas_bytes,
      sample_bytes: s.sample_bytes,
      levels: s.levels,
      snapshot_records: snapshotTimes.length,
      snapshot_task_ms_max: snapshotTimes[snapshotTimes.length - 1],
      snapshot_task_ms_median: snapshotTimes[snapshotTimes.length >> 1],
      earlier_snapshot_ms: fullMs,
      save_from_chain_ms: saveMs,
      project_bytes: fullBytes,
      export_in_worker_ms: exportMs,
      pointer_moves_longest_frame_gap_ms: idleGap,
      export_longest_frame_gap_ms: exportGap,
      export_cancelled_longest_frame_gap_ms: cancelGap,
      export_stages_seen: [...stages],
    };
    console.log(`${mode}: ok`, JSON.stringify(summary[mode]));
  } catch (e) {
    failed = true;
    console.error(`${mode}: FAILED: ${e.message}${errors.length ? `\nconsole errors: ${errors.join("\n")}` : ""}`);
  } finally {
    await browser.close();
  }
}
server.close();
await writeFile(join(out, "browser-large.json"), JSON.stringify(summary, null, 2));
if (report && !failed) {
  const rows = modes.map((m) => {
    const r = summary[m];
    return `| ${m} | ${r.faces} | ${(r.open_ms / 1000).toFixed(1)} s | ${r.open_longest_frame_gap_ms.toFixed(0)} ms | ${r.strokes} | ${(r.stroke_ms_median / 1000).toFixed(1)} s | ${mib(r.chromium_pss_bytes)} | ${mib(r.chromium_rss_bytes)} | ${mib(r.wasm_memory_bytes)} | ${mib(r.chromium_pss_after_save_bytes)} / ${mib(r.wasm_memory_after_save_bytes)} | ${mib(r.gpu_atlas_bytes)} | ${mib(r.cpu_atlas_bytes)} | ${mib(r.sample_bytes)} | ${r.levels} | ${r.snapshot_records} | ${r.snapshot_task_ms_median.toFixed(1)} / ${r.snapshot_task_ms_max.toFixed(1)} ms | ${r.earlier_snapshot_ms.toFixed(0)} ms | ${r.save_from_chain_ms.toFixed(0)} ms | ${(r.export_in_worker_ms / 1000).toFixed(1)} s | ${r.export_longest_frame_gap_ms.toFixed(0)} / ${r.export_cancelled_longest_frame_gap_ms.toFixed(0)} / ${r.pointer_moves_longest_frame_gap_ms.toFixed(0)} ms |`;
  });
  const md = `# Painting a large mesh in the browser

Headless Chromium (software rendering: SwiftShader), 1200×760, on this project's machine kind. Command: \`bash scripts/bench-browser-large.sh\` (\`node tests/browser/large.mjs ${summary.mesh} --report …\`).

The scan is opened as a dropped file is (*open*: read and imported in the import Web Worker, then the mesh's topology, the canvas and the atlas built on the page, one step per frame; *open: longest frame gap*: the longest time between two of the page's animation frames meanwhile; the open is cancelled with Escape once before); then ${STROKES} strokes of varied radius and color are dragged over it with the mouse (undo and redo after the 5th and 9th), then the recovery journal is written into IndexedDB one record per task. *Chromium PSS*: the proportional set size of all of Chromium's processes together after the strokes and the journal (a page shared by several processes counts once); *RSS sum*: their resident sets added up (shared pages counted in each process); *wasm*: the wasm memory (it never shrinks: its peak so far); *after a save*: Chromium PSS / wasm once the project file has been written; *GPU atlas*: the packed texture as allocated; *snapshot task*: time one journal record took on the UI thread (the wasm record and the IndexedDB request), median / max; *earlier snapshot*: the whole project file rebuilt from a copy of the samples, on the UI thread, as every snapshot did before the journal; *save*: the project file from the canvas's mip chain, on the UI thread (what \`project_file_len\` times; the app's *Save project* runs it in a Web Worker); *export*: *Export glTF* in its Web Worker, from the key press to the download (cancelled once with Escape before); *longest frame gap*: the longest time between two animation frames of the page during that export / during the cancelled one / while the pointer merely moves over the scan (each frame draws the 202k faces in software, so this is the page's frame time, not a freeze).

| backend | faces | open | open: longest frame gap | strokes | per stroke (median) | Chromium PSS (MiB) | RSS sum (MiB) | wasm (MiB) | after a save: PSS / wasm (MiB) | GPU atlas (MiB) | CPU atlas (MiB) | samples (MiB) | levels | journal records | snapshot task | earlier snapshot | save | export (worker) | longest frame gap: export / cancelled / pointer moves |
|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|
${rows.join("\n")}
`;
  await writeFile(resolve(report), md);
}
process.exit(failed ? 1 : 0);
