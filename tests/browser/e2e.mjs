// End-to-end test of the browser build in real headless Chromium, with WebGPU and with
// WebGL2: the page loads, the default scene renders (pixels checked), a mouse drag over the
// mesh paints a stroke in the brush color, Ctrl+Z restores the pixels and Ctrl+Shift+Z
// redoes; a click's disc is as wide on screen as its radius in pixels says, a stroke that
// starts off the mesh paints once it enters, and a stroke starts at the press point; pen
// pressure (synthetic pen input through Chromium's pipeline) sets a stroke's width; a
// recovery snapshot goes to IndexedDB and a reload offers and restores it; Save project and
// Export glTF download differently named files, after which a reload offers no recovery; a
// file dropped on unsaved work asks first and keeps the brush; undoing every stroke gives back
// the picture pixel for pixel and redoing them the painted one; Open… (Ctrl+O) opens an OBJ
// chosen with its .mtl in the file chooser, the Open… button a PLY; a dab on a second layer
// (Ctrl + Shift + N) shows, hiding the layer (Ctrl + ,) gives the picture back and showing it
// brings the dab back; and the console has no errors.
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

// A file to drop on the window: an octahedron (8 faces), ASCII PLY.
const OCTAHEDRON_PLY = ["ply", "format ascii 1.0", "element vertex 6", "property float x", "property float y", "property float z",
  "element face 8", "property list uchar int vertex_indices", "end_header",
  "1 0 0", "-1 0 0", "0 1 0", "0 -1 0", "0 0 1", "0 0 -1",
  "3 0 2 4", "3 2 1 4", "3 1 3 4", "3 3 0 4", "3 2 0 5", "3 1 2 5", "3 3 1 5", "3 0 3 5", ""].join("\n");

// A tetrahedron whose material (in its .mtl, chosen with it) is orange.
const TETRA_OBJ = ["mtllib tetra.mtl", "v 0 0 0", "v 1 0 0", "v 0 1 0", "v 0 0 1", "usemtl orange",
  "f 1 3 2", "f 1 2 4", "f 1 4 3", "f 2 3 4", ""].join("\n");
const TETRA_MTL = ["newmtl orange", "Kd 0.9 0.3 0.02", ""].join("\n");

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
  let stage = "start";
  const browser = await launch(FLAGS[mode]);
  try {
    const page = await browser.newPage({ viewport: { width: 1200, height: 760 }, deviceScaleFactor: 1 });
    const choosers = [];
    page.on("filechooser", (c) => choosers.push(c));
    const recentConsole = [];
    page.on("console", (m) => {
      if (m.type() === "error") errors.push(m.text());
      recentConsole.push(`${m.type()}: ${m.text()}`);
      if (recentConsole.length > 12) recentConsole.shift();
    });
    page.on("pageerror", (e) => errors.push(String(e)));
    const started = Date.now();
    await page.goto(`http://127.0.0.1:${port}/index.html?backend=${mode}`);
    await page.waitForFunction(() => window.meshcolorError || (window.meshcolor && JSON.parse(window.meshcolor.status()).drawn === true), null, { timeout: 180000 });
    const pageError = await page.evaluate(() => window.meshcolorError || null);
    if (pageError) throw new Error(`the page reports: ${pageError}`);
    const status = async () => JSON.parse(await page.evaluate(() => window.meshcolor.status()));
    // Waits until the app's status satisfies `pred` (a function of it, run in the page).
    const until = async (pred, what, timeout = 30000) => {
      try {
        await page.waitForFunction(`(${pred})(JSON.parse(window.meshcolor.status()))`, null, { timeout });
      } catch {
        throw new Error(`${what}: not within ${timeout / 1000} s; status ${JSON.stringify(await status())}`);
      }
    };
    let s = await status();
    const loadMs = Date.now() - started;
    if (s.backend !== expectedBackend[mode]) throw new Error(`expected backend ${expectedBackend[mode]}, got ${s.backend}`);
    const [vx, vy, vw, vh] = s.viewport;
    // Waits with the pointer parked in the viewport's bottom-right corner (background, no
    // tooltip, no brush ring).
    // The pointer off the mesh, a relayout's upload finished, and time for the frames after.
    const settle = async () => {
      await page.mouse.move(vx + vw - 3, vy + vh - 3);
      await page.waitForFunction(() => !JSON.parse(window.meshcolor.status()).gpu_building, null, { timeout: 60000 });
      await page.waitForTimeout(700);
    };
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
    await page.evaluate(() => window.meshcolor.clear_latency());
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
    const latency = (await status()).stroke_input_to_upload;
    await settle();
    const painted = await shot("painted");
    const green = onMesh.filter(([x, yy]) => isGreen(pixel(painted, x, yy))).length;
    if (green < 0.6 * onMesh.length) throw new Error(`only ${green} of ${onMesh.length} points under the stroke turned green`);
    stage = "undo";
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
    stage = "redo";
    // Ctrl+Shift+Z redoes (it used to undo: egui's Ctrl+Z matched it first), then Ctrl+Z again.
    await page.keyboard.press("Control+Shift+z");
    await until((s) => s.undo === 1 && s.redo === 0, "Ctrl+Shift+Z redoes");
    await settle();
    const redone = await shot("redone");
    const greenAgain = onMesh.filter(([x, yy]) => isGreen(pixel(redone, x, yy))).length;
    if (greenAgain < 0.6 * onMesh.length) throw new Error(`redo: only ${greenAgain} of ${onMesh.length} points under the stroke are green again`);
    await page.keyboard.press("Control+z");
    await until((s) => s.undo === 0, "Ctrl+Z undoes again");
    await settle();
    const base = await shot("before-input-checks");
    // Points where a box of +-half pixels around is all mesh, away from the first stroke's row.
    const inside = (x, yy, half) => {
      for (let dy = -half; dy <= half; dy += 4) for (let dx = -half; dx <= half; dx += 4) if (near(pixel(base, x + dx, yy + dy), background, 12)) return false;
      return true;
    };
    const findInside = (half, exclude = []) => {
      for (let yy = vy + half; yy < vy + vh - half; yy += 6) {
        for (let x = vx + half; x < vx + vw - half; x += 6) {
          if (Math.abs(yy - y) < half + 20 || exclude.some(([ex, ey]) => Math.abs(ex - x) < 2 * half + 40 && Math.abs(ey - yy) < 2 * half + 40)) continue;
          if (inside(x, yy, half)) return [x, yy];
        }
      }
      throw new Error(`no part of the mesh ${2 * half} px wide away from the first stroke`);
    };
    const isMagenta = ([r, g, b]) => r > 140 && b > 140 && g < 0.5 * Math.min(r, b);
    const isBlue = ([r, g, b]) => b > 140 && r < 0.3 * b && g < 0.3 * b;
    const isYellow = ([r, g, b]) => r > 140 && g > 140 && b < 0.45 * Math.min(r, g);
    stage = "dab";
    // "radius (px)" is in screen pixels: a click with radius 40 paints a disc about 80 px
    // across (its longest chord over 8 directions; shorter chords are the surface's slant).
    const radius = 40;
    const [cx, cy] = findInside(radius + 16);
    await page.evaluate((r) => window.meshcolor.set_brush(230, 0, 230, r), radius);
    await page.mouse.click(cx, cy);
    await until((s) => s.undo === 1, `a click at (${cx}, ${cy}) paints a dab`);
    await settle();
    const dab = await shot("dab");
    let chord = 0;
    for (let k = 0; k < 8; k++) {
      const [dx, dy] = [Math.cos(k * Math.PI / 8), Math.sin(k * Math.PI / 8)];
      let run = 0;
      for (const sign of [1, -1]) for (let t = sign > 0 ? 0 : 1; t < 3 * radius; t++) { if (!isMagenta(pixel(dab, cx + sign * t * dx, cy + sign * t * dy))) break; run++; }
      chord = Math.max(chord, run);
    }
    if (!(chord >= 1.7 * radius && chord <= 2.3 * radius)) throw new Error(`a click with radius ${radius} px painted a disc ${chord} px across (expected about ${2 * radius})`);
    stage = "entry";
    // A stroke that starts off the mesh paints once it reaches it: from the background into
    // the mesh along a row where the mesh begins.
    let entry = null;
    for (let yy = vy + vh * 0.3; yy < vy + vh * 0.8 && !entry; yy += 5) {
      if (Math.abs(yy - y) < 40 || Math.abs(yy - cy) < 2 * radius + 30) continue;
      for (let x = vx + 70; x < vx + vw - 200; x += 2) {
        if (!near(pixel(base, x, yy), background, 12)) {
          const solid = [...Array(50).keys()].every((i) => !near(pixel(base, x + 10 + 2 * i, yy), background, 12));
          if (solid && [...Array(30).keys()].every((i) => near(pixel(base, x - 2 - 2 * i, yy), background, 12))) entry = [x, yy];
          break;
        }
      }
    }
    if (!entry) throw new Error("no row where the mesh begins after 60 px of background");
    const [ex, ey] = entry;
    await page.evaluate(() => window.meshcolor.set_brush(0, 0, 230, 10));
    await page.mouse.move(ex - 60, ey);
    await page.mouse.down();
    for (let i = 1; i <= 35; i++) { await page.mouse.move(ex - 60 + 4 * i, ey); await page.waitForTimeout(15); }
    await page.mouse.up();
    await until((s) => s.undo === 2, "a stroke from the background onto the mesh paints");
    stage = "press point";
    // A stroke starts where the button went down, not where egui decides it is a drag (a
    // few pixels on): 6 px behind the press point, inside the 10 px radius, is painted.
    const [sx, sy] = findInside(30, [[cx, cy], [ex + 40, ey]]);
    await page.evaluate(() => window.meshcolor.set_brush(230, 230, 0, 10));
    await page.mouse.move(sx, sy);
    await page.mouse.down();
    for (let i = 1; i <= 25; i++) { await page.mouse.move(sx + i, sy); await page.waitForTimeout(15); }
    await page.mouse.up();
    await until((s) => s.undo === 3, "a stroke on the mesh paints");
    await settle();
    const strokes = await shot("entry-and-start");
    const entered = [...Array(25).keys()].filter((i) => isBlue(pixel(strokes, ex + 10 + 2 * i, ey))).length;
    if (entered < 20) throw new Error(`a stroke entering the mesh from the background painted ${entered} of 25 points on the mesh`);
    if (!isYellow(pixel(strokes, sx - 6, sy))) throw new Error(`6 px behind the press point of a stroke is ${pixel(strokes, sx - 6, sy)}, not painted`);
    stage = "pen";
    // Pen pressure (the page's own pointer listener; egui keeps none): a pen stroke through
    // Chromium's input pipeline (CDP, pointerType pen, tilt) with pressure rising from 0.1
    // to 1 and pressure setting the size is thin where it starts and wide where it ends.
    const [px, py] = findInside(45, [[cx, cy], [ex + 40, ey], [sx + 12, sy]]);
    await page.evaluate(() => { window.meshcolor.set_brush(0, 230, 230, 20); window.meshcolor.set_pressure(true, false, 1.0); });
    const cdp = await page.context().newCDPSession(page);
    const pen = (type, x, yy, force) => cdp.send("Input.dispatchMouseEvent", { type, x, y: yy, button: "left", buttons: type === "mouseReleased" ? 0 : 1, clickCount: 1, pointerType: "pen", force, tiltX: 20, tiltY: -10 });
    await pen("mousePressed", px - 40, py, 0.1);
    for (let i = 1; i <= 40; i++) { await pen("mouseMoved", px - 40 + 2 * i, py, 0.1 + 0.9 * i / 40); await page.waitForTimeout(15); }
    await pen("mouseReleased", px + 40, py, 0);
    await until((s) => s.undo === 4, "a pen stroke paints");
    const penStatus = (await status()).pen;
    await page.evaluate(() => window.meshcolor.set_pressure(false, true, 1.0));
    await settle();
    const penShot = await shot("pen-pressure");
    const isCyan = ([r, g, b]) => g > 140 && b > 140 && r < 0.45 * Math.min(g, b);
    const thickness = (x) => { let n = 0; for (let d = -44; d <= 44; d++) if (isCyan(pixel(penShot, x, py + d))) n++; return n; };
    const thin = thickness(px - 30), wide = thickness(px + 30);
    if (!penStatus || penStatus.kind !== "Pen" || penStatus.tilt[0] !== 20 || penStatus.tilt[1] !== -10) throw new Error(`the app did not get the pen's samples: ${JSON.stringify(penStatus)}`);
    if (!(wide >= 25 && wide >= 2.5 * Math.max(thin, 1))) throw new Error(`pressure 0.1 -> 1 painted ${thin} px -> ${wide} px thick (expected thin -> about 40)`);
    stage = "undo all";
    // Undoing every stroke gives back the picture, pixel for pixel: what is drawn depends on
    // the document only, not on the atlas layout the strokes grew (it used to keep a
    // different pairing of faces: 2 287 pixels off by up to 17/255). Two thin strokes first,
    // across the others, refine faces further (faces leave their class and come back in
    // another order than they left it); then Ctrl+Z six times, and Ctrl+Shift+Z six times
    // gives back the painted picture.
    for (const [r, c, dy] of [[3, [250, 120, 0], -0.04], [1.5, [120, 0, 250], 0.05]]) {
      await page.evaluate(([r, c]) => window.meshcolor.set_brush(c[0], c[1], c[2], r), [r, c]);
      const yy = vy + vh * (0.5 + dy);
      await page.mouse.move(vx + vw * 0.3, yy - 60);
      await page.mouse.down();
      for (let i = 1; i <= 40; i++) { await page.mouse.move(vx + vw * (0.3 + 0.4 * i / 40), yy - 60 + 3 * i); await page.waitForTimeout(15); }
      await page.mouse.up();
    }
    await until((s) => s.undo === 6, "two thin strokes paint");
    await settle();
    const allPainted = await shot("all-strokes");
    const compareViewport = (a, b) => {
      let differing = 0, over2 = 0, max = 0;
      for (let yy = vy; yy < vy + vh; yy++) for (let x = vx; x < vx + vw; x++) {
        const [p, q] = [pixel(a, x, yy), pixel(b, x, yy)];
        const d = Math.max(...p.map((v, k) => Math.abs(v - q[k])));
        if (d > 0) differing++;
        if (d > 2) over2++;
        max = Math.max(max, d);
      }
      return { differing, over2, max };
    };
    for (let i = 6; i > 0; i--) {
      await page.keyboard.press("Control+z");
      await until(`(s) => s.undo === ${i - 1}`, `undo ${7 - i} of 6`);
    }
    await settle();
    const allUndone = compareViewport(await shot("all-undone"), base);
    if (allUndone.over2 > 0) throw new Error(`after undoing every stroke ${allUndone.over2} viewport pixels differ from before them by more than 2/255 (${allUndone.differing} at all, up to ${allUndone.max}/255)`);
    for (let i = 0; i < 6; i++) {
      await page.keyboard.press("Control+Shift+z");
      await until(`(s) => s.undo === ${i + 1}`, `redo ${i + 1} of 6`);
    }
    await settle();
    const allRedone = compareViewport(await shot("all-redone"), allPainted);
    if (allRedone.over2 > 0) throw new Error(`after redoing every stroke ${allRedone.over2} viewport pixels differ from the painted picture by more than 2/255 (${allRedone.differing} at all, up to ${allRedone.max}/255)`);
    summary[mode] = { dab_chord_px: chord, dab_radius_px: radius, entry_points_blue: `${entered}/25`, pen_stroke_px: `${thin} -> ${wide}`, undo_all_pixels_differing: allUndone.differing, undo_all_max_diff: allUndone.max, redo_all_pixels_differing: allRedone.differing, redo_all_max_diff: allRedone.max };
    stage = "recovery";
    // Recovery: the unsaved work goes to IndexedDB, a reload offers it, Recover restores it.
    await page.waitForFunction(() => typeof window.meshcolorSnapshotNow === "function", null, { timeout: 30000 });
    // (The page pumps records a few seconds after each stroke; this writes what is left.)
    await page.evaluate(() => window.meshcolorSnapshotNow());
    const kept = await page.evaluate(async () => {
      const d = await new Promise((ok, err) => { const r = indexedDB.open("meshcolor-studio"); r.onsuccess = () => ok(r.result); r.onerror = () => err(r.error); });
      return new Promise((ok) => { const g = d.transaction("recovery").objectStore("recovery").get("latest"); g.onsuccess = () => ok(g.result || null); g.onerror = () => ok(null); });
    });
    if (!kept || kept.saved) throw new Error(`no recovery snapshot of unsaved work after the edits: ${JSON.stringify(kept)}`);
    const facesBefore = (await status()).faces;
    await page.reload();
    await page.waitForFunction(() => window.meshcolor && JSON.parse(window.meshcolor.status()).drawn === true, null, { timeout: 180000 });
    await page.waitForSelector("#recovery", { state: "visible", timeout: 30000 });
    await page.click("#recover");
    await page.waitForFunction(() => JSON.parse(window.meshcolor.status()).message.startsWith("recovered unsaved work"), null, { timeout: 60000 });
    if ((await status()).faces !== facesBefore) throw new Error("the recovered document has another face count");
    stage = "save and export";
    // Save and export download clearly named files; after the save, a reload offers no
    // recovery (nothing is unsaved).
    const name = await page.evaluate(() => window.meshcolor.document_name());
    // The keyboard to the canvas again (the Recover button had it): a click on the
    // viewport's background, which paints nothing.
    await page.mouse.click(vx + vw - 3, vy + vh - 3);
    const [saved] = await Promise.all([page.waitForEvent("download", { timeout: 60000 }), page.keyboard.press("Control+s")]);
    if (saved.suggestedFilename() !== `${name}.meshcolor.glb`) throw new Error(`Save project downloaded ${saved.suggestedFilename()}, expected ${name}.meshcolor.glb`);
    const [exported] = await Promise.all([page.waitForEvent("download", { timeout: 60000 }), page.keyboard.press("Control+Shift+e")]);
    if (exported.suggestedFilename() !== `${name}.glb`) throw new Error(`Export glTF downloaded ${exported.suggestedFilename()}, expected ${name}.glb`);
    if (await page.evaluate(() => window.meshcolor.unsaved())) throw new Error("the document is still unsaved after Save project");
    await page.evaluate(() => window.meshcolorSnapshotNow());
    await page.reload();
    await page.waitForFunction(() => window.meshcolor && JSON.parse(window.meshcolor.status()).drawn === true, null, { timeout: 180000 });
    await page.waitForTimeout(2000);
    if (await page.isVisible("#recovery")) throw new Error("recovery is offered right after a save");
    stage = "drop";
    // A file dropped on unsaved work asks first: Escape keeps the document, Enter saves it
    // (a download) and then opens the file; the brush stays as the painter set it.
    await page.evaluate(() => window.meshcolor.set_brush(10, 120, 250, 33));
    await page.mouse.click(vx + vw / 2, vy + vh / 2);
    await until((s) => s.undo === 1, "a click paints");
    const facesBefore2 = (await status()).faces;
    const drop = async () => {
      const dt = await page.evaluateHandle((text) => { const d = new DataTransfer(); d.items.add(new File([text], "octahedron.ply")); return d; }, OCTAHEDRON_PLY);
      await page.dispatchEvent("#canvas", "drop", { dataTransfer: dt });
      await until((s) => s.pending_replace === "octahedron.ply", "a dropped file waits for an answer");
      if ((await status()).faces !== facesBefore2) throw new Error("a dropped file replaced unsaved work without asking");
    };
    await drop();
    await page.keyboard.press("Escape");
    await until((s) => s.pending_replace === null, "Escape cancels");
    s = await status();
    if (s.faces !== facesBefore2 || s.undo !== 1) throw new Error(`Cancel changed the document: ${s.faces} faces, undo ${s.undo}`);
    await drop();
    const [savedFirst] = await Promise.all([page.waitForEvent("download", { timeout: 60000 }), page.keyboard.press("Enter")]);
    if (!savedFirst.suggestedFilename().endsWith(".meshcolor.glb")) throw new Error(`"Save, then open" downloaded ${savedFirst.suggestedFilename()}`);
    await until((s) => s.faces === 8, "the dropped file opens after the save");
    s = await status();
    if (JSON.stringify(s.brush) !== JSON.stringify([10, 120, 250, 33])) throw new Error(`the brush was reset by opening a file: ${JSON.stringify(s.brush)}`);
    stage = "open";
    // Open… (Ctrl+O) shows the browser's file chooser; an OBJ chosen with its .mtl opens with
    // the material found by name (no warning), in the material's color.
    // Every file chooser the page opens is caught by the listener set when the page was made:
    // Playwright turns interception on asynchronously when a listener is added, and a chooser
    // opened before that is a real (headless) dialog that never closes and blocks every later
    // one (a browser shows one chooser at a time).
    const nextChooser = async (what) => {
      const deadline = Date.now() + 30000;
      while (!choosers.length && Date.now() < deadline) await page.waitForTimeout(100);
      if (!choosers.length) {
        await shot("open-no-chooser");
        const where = await page.evaluate(() => JSON.stringify({ visibility: document.visibilityState, hasFocus: document.hasFocus(), active: document.activeElement && document.activeElement.tagName, activation: navigator.userActivation && navigator.userActivation.isActive }));
        throw new Error(`${what} showed no file chooser within 30 s; page ${where}; status ${JSON.stringify(await status())}; last console lines: ${recentConsole.join(" | ")}`);
      }
      return choosers.shift();
    };
    if (choosers.length) throw new Error("a file chooser opened before Open… was asked for");
    await page.mouse.click(vx + vw - 3, vy + vh - 3);
    await page.waitForTimeout(300);
    await page.keyboard.press("Control+o");
    const chooser = await nextChooser("Ctrl+O");
    if (!chooser.isMultiple()) throw new Error("the file chooser takes one file only (an OBJ needs its .mtl)");
    await chooser.setFiles([
      { name: "tetra.obj", mimeType: "text/plain", buffer: Buffer.from(TETRA_OBJ) },
      { name: "tetra.mtl", mimeType: "text/plain", buffer: Buffer.from(TETRA_MTL) },
    ]);
    await until((s) => s.faces === 4, "the chosen OBJ opens");
    s = await status();
    if (/mtl|missing|not found|warning/i.test(s.message)) throw new Error(`the OBJ's .mtl chosen with it was not used: “${s.message}”`);
    await settle();
    const tetra = await shot("opened-obj");
    let orange = 0;
    for (let yy = vy; yy < vy + vh; yy += 6) for (let x = vx; x < vx + vw; x += 6) {
      const [r, g, b] = pixel(tetra, x, yy);
      if (r > 120 && g > 0.25 * r && g < 0.8 * r && b < 0.3 * r) orange++;
    }
    if (orange < 50) throw new Error(`the opened OBJ does not show its material's orange (${orange} sampled pixels)`);
    // The Open… button (the file bar's first widget) asks the same.
    await page.mouse.click(38, vy / 2);
    const again = await nextChooser("the Open… button");
    await again.setFiles([{ name: "octahedron.ply", mimeType: "text/plain", buffer: Buffer.from(OCTAHEDRON_PLY) }]);
    await until((s) => s.faces === 8, "the PLY chosen with the Open… button opens");
    stage = "optimise";
    // Optimise runs in slices between frames with its progress, Escape puts every face back,
    // and run to its end it is one undo step. On the default bunny refined to R = 16 (done
    // on the page at once it took seconds).
    await page.reload();
    await page.waitForFunction(() => window.meshcolor && JSON.parse(window.meshcolor.status()).drawn === true, null, { timeout: 180000 });
    for (let k = 0; k < 2; k++) {
      const e = await page.evaluate(() => window.meshcolor.refine_all());
      if (e) throw new Error(`refine all: ${e}`);
    }
    await page.mouse.click(vx + vw - 3, vy + vh - 3);
    s = await status();
    const refined = { samples: s.samples, undo: s.undo };
    const optimiseGaps = async (run) => {
      await page.evaluate(() => {
        window.__gaps = { list: [], last: performance.now(), on: true };
        const tick = (t) => { const g = window.__gaps; g.list.push(t - g.last); g.last = t; if (g.on) requestAnimationFrame(tick); };
        requestAnimationFrame(tick);
      });
      await run();
      // The longest gap between two frames, and the median one (what a frame of the
      // optimisation's slices costs on this machine).
      return page.evaluate(() => {
        window.__gaps.on = false;
        const gaps = [...window.__gaps.list].sort((a, b) => a - b);
        return { max: gaps[gaps.length - 1], median: gaps[Math.floor(gaps.length / 2)] };
      });
    };
    const cancelledGap = await optimiseGaps(async () => {
      await page.evaluate(() => window.meshcolor.optimise(0.004));
      await until((s) => s.optimising !== null && s.optimising.faces_lowered > 0, "optimise shows its progress");
      await page.keyboard.press("Escape");
      await until((s) => s.optimising === null && !s.gpu_building, "Escape stops optimise");
    });
    s = await status();
    if (s.samples !== refined.samples || s.undo !== refined.undo || !/cancelled/.test(s.message)) throw new Error(`a cancelled optimise changed the document: ${s.samples} samples (${refined.samples} before), undo ${s.undo}, “${s.message}”`);
    const passes = new Set();
    const optimiseStarted = Date.now();
    const optimiseGap = await optimiseGaps(async () => {
      await page.evaluate(() => window.meshcolor.optimise(0.004));
      // Until the optimised scene is uploaded too (a relayout goes up over several frames).
      for (;;) {
        const st = await status();
        if (!st.optimising && !st.gpu_building) break;
        if (st.optimising) passes.add(st.optimising.pass);
        await page.waitForTimeout(50);
      }
    });
    const optimiseMs = Date.now() - optimiseStarted;
    s = await status();
    if (!(s.samples < refined.samples) || s.undo !== refined.undo + 1 || !/optimised/.test(s.message)) throw new Error(`optimise did not lower the document in one step: ${s.samples} samples (${refined.samples} before), undo ${s.undo}, “${s.message}”`);
    if (passes.size < 2) throw new Error(`optimise showed ${[...passes].join(", ")} passes`);
    // Slices of about 50 ms a frame, and the relayout at the end uploaded over several
    // frames: the page never waits for the whole (a second at most between two frames, as
    // for the export in large.mjs).
    if (Math.max(optimiseGap.max, cancelledGap.max) > 1000) throw new Error(`the page froze during optimise: ${optimiseGap.max.toFixed(0)} ms between two frames, median ${optimiseGap.median.toFixed(0)} ms (cancelled run ${cancelledGap.max.toFixed(0)} ms)`);
    await page.keyboard.press("Control+z");
    await until((s) => s.undo === 0 || s.redo === 1, "undo after optimise");
    if ((await status()).samples !== refined.samples) throw new Error("undoing optimise did not bring the samples back");
    summary[mode] = { ...summary[mode], optimise_ms: optimiseMs, optimise_longest_frame_gap_ms: optimiseGap.max, optimise_median_frame_gap_ms: optimiseGap.median, optimise_cancelled_longest_frame_gap_ms: cancelledGap.max, optimise_samples: `${refined.samples} -> ${s.samples}` };
    stage = "layers";
    // Ctrl + Shift + N turns layers on (the colors become the Background, the history starts
    // again) and adds a layer; a dab paints on it; Ctrl + , hides it (the picture before the
    // dab comes back) and shows it again.
    await page.keyboard.press("Control+Shift+N");
    await until((s) => s.layers === 2 && s.undo === 1, "Ctrl + Shift + N adds a second layer");
    await settle();
    const beforeLayer = await shot("layers-before");
    let spot = null;
    for (let yy = vy + vh * 0.35; yy < vy + vh * 0.65 && !spot; yy += 6) {
      for (let x = vx + vw * 0.3; x < vx + vw * 0.7; x += 6) {
        let all = true;
        for (let dy = -20; dy <= 20 && all; dy += 5) for (let dx = -20; dx <= 20 && all; dx += 5) if (near(pixel(beforeLayer, x + dx, yy + dy), background, 12) || isMagenta(pixel(beforeLayer, x + dx, yy + dy))) all = false;
        if (all) { spot = [x, yy]; break; }
      }
    }
    if (!spot) throw new Error("no mesh 40 px wide near the middle of the view for the layer dab");
    const [lx, ly] = spot;
    await page.evaluate(() => window.meshcolor.set_brush(230, 0, 230, 24));
    await page.mouse.click(lx, ly);
    await until((s) => s.undo === 2, "a dab on the second layer");
    await settle();
    const onLayer = await shot("layers-painted");
    if (!isMagenta(pixel(onLayer, lx, ly))) throw new Error(`the dab on the second layer does not show: ${pixel(onLayer, lx, ly)}`);
    await page.keyboard.press("Control+Comma");
    await until((s) => s.undo === 3, "Ctrl + , hides the layer");
    await settle();
    const hidden = await shot("layers-hidden");
    let off = 0;
    for (let dy = -12; dy <= 12; dy += 4) for (let dx = -12; dx <= 12; dx += 4) if (!near(pixel(hidden, lx + dx, ly + dy), pixel(beforeLayer, lx + dx, ly + dy), 10)) off++;
    if (off > 0) throw new Error(`hiding the layer did not give the picture back: ${off} of 49 pixels differ`);
    await page.keyboard.press("Control+Comma");
    await until((s) => s.undo === 4, "Ctrl + , shows the layer again");
    await settle();
    if (!isMagenta(pixel(await shot("layers-shown"), lx, ly))) throw new Error("showing the layer again did not bring the dab back");
    s = await status();
    summary[mode] = { ...summary[mode], layers: s.layers };
    if (errors.length) throw new Error(`console errors: ${errors.join(" | ")}`);
    frameTimes.sort((a, b) => a - b);
    s = await status();
    summary[mode] = { backend: s.backend, load_to_first_frame_ms: loadMs, painting_cpu_ms_per_frame_median: frameTimes[frameTimes.length >> 1], input_to_upload_ms_median: latency.median_ms, input_to_upload_ms_max: latency.max_ms, upload_share_ms_median: latency.upload_median_ms, input_to_upload_frames: latency.frames, stroke_points_green: `${green}/${onMesh.length}`, ...summary[mode] };
    console.log(`${mode}: ok`, JSON.stringify(summary[mode]));
  } catch (e) {
    failed = true;
    console.error(`${mode}: FAILED at ${stage}: ${e.message}${errors.length ? `\nconsole errors: ${errors.join("\n")}` : ""}`);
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
