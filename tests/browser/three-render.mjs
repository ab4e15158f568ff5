// Renders a GLB with three.js (GLTFLoader, WebGLRenderer) in headless Chromium (SwiftShader
// WebGL2) from a given camera, writes the picture as a PNG and, with --reference, compares it
// with a reference PNG (e.g. the exporter's own render of the same view).
//
// Usage:
//   node three-render.mjs --glb FILE.glb --camera CAMERA.json --out OUT.png [--plugin] [--lit]
//        [--reference REF.png] [--max-mean 4] [--max-bad-fraction 0.02] [--bad-threshold 24]
//
// --plugin registers web/three/MeshcolorFilteredAtlas.js with the GLTFLoader (exact mesh-color
// filtering from the MESHCOLOR_filtered_atlas extension); the run fails if it patched nothing.
// --supersample N renders at N times the camera's size and box-averages (linear light) down to
// it. --downsample N averages both the picture and the reference down by N after rendering at
// the camera's size (a reference rendered at that size too). --mask both compares only the
// pixels both images cover (default either: the union, silhouettes included).
//
// CAMERA.json: { "width": W, "height": H, "eye": [x,y,z], "target": [x,y,z], "up": [x,y,z],
//                "fovYDegrees": f, "near": n, "far": f, "background": [r,g,b] }
//   eye/target in the GLB's world coordinates, background as 0..255 sRGB bytes.
//
// No lights are added unless --lit: the asset is then expected to use KHR_materials_unlit
// (MeshBasicMaterial). --lit adds a white point light at the eye without falloff (decay 0) of
// the camera file's "headlight" radiance: our renderer's headlight (L = V at every point), for
// lit PBR materials (MeshStandardMaterial), and no other light.
// The comparison considers the pixels where either image differs from the background by more
// than 8 in some channel (the union of both coverage masks); per pixel it takes the largest
// channel difference. It fails (exit 1) when the mean of that difference over the mask exceeds
// --max-mean, when the fraction of mask pixels whose difference exceeds --bad-threshold exceeds
// --max-bad-fraction, when fewer than 97% of all pixels agree on background vs. mesh, or when
// the sizes differ. Console errors or page errors also fail. With --reference, OUT-diff.png
// holds the absolute difference ×4. The last stdout line is a JSON summary.
import { createServer } from "node:http";
import { readFile, writeFile, mkdir } from "node:fs/promises";
import { dirname, extname, join, normalize, resolve, sep, basename } from "node:path";
import { fileURLToPath } from "node:url";
import { CHROMIUM_PATH, FLAGS, launch } from "./harness.mjs";
import { PNG } from "pngjs";
import { compare, downsample, MIN_COVERAGE_AGREEMENT } from "./image-compare.mjs";

const TIMEOUT_MS = 120000;
const here = dirname(fileURLToPath(import.meta.url));

function usage(message) {
  if (message) console.error(`three-render: ${message}`);
  console.error("usage: node three-render.mjs --glb FILE.glb --camera CAMERA.json --out OUT.png [--reference REF.png --max-mean 4 --max-bad-fraction 0.02 --bad-threshold 24]");
  process.exit(2);
}

function parseArgs(argv) {
  const opts = { maxMean: 4, maxBadFraction: 0.02, badThreshold: 24, plugin: false, lit: false, supersample: 1, mask: "either", downsample: 1 };
  const names = { "--glb": "glb", "--camera": "camera", "--out": "out", "--reference": "reference", "--max-mean": "maxMean", "--max-bad-fraction": "maxBadFraction", "--bad-threshold": "badThreshold", "--supersample": "supersample", "--mask": "mask", "--downsample": "downsample" };
  for (let i = 0; i < argv.length; i++) {
    let arg = argv[i], value;
    if (arg === "-h" || arg === "--help") usage();
    if (arg === "--plugin") { opts.plugin = true; continue; }
    if (arg === "--lit") { opts.lit = true; continue; }
    const eq = arg.indexOf("=");
    if (arg.startsWith("--") && eq > 0) { value = arg.slice(eq + 1); arg = arg.slice(0, eq); }
    const key = names[arg];
    if (!key) usage(`unknown argument ${arg}`);
    if (value === undefined) {
      if (i + 1 >= argv.length) usage(`${arg} needs a value`);
      value = argv[++i];
    }
    if (key === "supersample" || key === "downsample") {
      const n = Number(value);
      if (!Number.isInteger(n) || n < 1 || n > 8) usage(`--${key} needs an integer in 1..8, got ${value}`);
      opts[key] = n;
    } else if (key === "mask") {
      if (!["either", "both"].includes(value)) usage(`--mask needs either or both, got ${value}`);
      opts.mask = value;
    } else if (["maxMean", "maxBadFraction", "badThreshold"].includes(key)) {
      const n = Number(value);
      if (!Number.isFinite(n) || n < 0) usage(`${arg} needs a non-negative number, got ${value}`);
      opts[key] = n;
    } else opts[key] = value;
  }
  for (const k of ["glb", "camera", "out"]) if (!opts[k]) usage(`--${k} is required`);
  return opts;
}

function parseCamera(text, file) {
  let c;
  try { c = JSON.parse(text); } catch (e) { throw new Error(`${file}: not valid JSON: ${e.message}`); }
  const vec = (k, n) => {
    if (!Array.isArray(c[k]) || c[k].length !== n || !c[k].every(Number.isFinite)) throw new Error(`${file}: "${k}" must be an array of ${n} numbers`);
  };
  const num = (k, positive = true) => {
    if (!Number.isFinite(c[k]) || (positive && !(c[k] > 0))) throw new Error(`${file}: "${k}" must be a positive number`);
  };
  for (const k of ["width", "height"]) if (!Number.isInteger(c[k]) || c[k] < 1 || c[k] > 8192) throw new Error(`${file}: "${k}" must be an integer in 1..8192`);
  vec("eye", 3); vec("target", 3); vec("up", 3); vec("background", 3);
  num("fovYDegrees"); num("near"); num("far");
  if (!(c.fovYDegrees < 180)) throw new Error(`${file}: "fovYDegrees" must be below 180`);
  if (!(c.far > c.near)) throw new Error(`${file}: "far" must exceed "near"`);
  if (!c.background.every((v) => v >= 0 && v <= 255)) throw new Error(`${file}: "background" values must be in 0..255`);
  if (c.headlight !== undefined && !(Number.isFinite(c.headlight) && c.headlight >= 0)) throw new Error(`${file}: "headlight" must be a non-negative number`);
  return { width: c.width, height: c.height, eye: c.eye, target: c.target, up: c.up, fovYDegrees: c.fovYDegrees, near: c.near, far: c.far, background: c.background, headlight: c.headlight };
}

// The page: an import map for three and its addons, and a module that loads /model.glb,
// renders one frame and leaves the result (or an error) on window.
function pageHtml(camera, plugin, supersample, headlight) {
  return `<!doctype html>
<html><head><meta charset="utf-8"><link rel="icon" href="data:,">
<style>html,body{margin:0;padding:0;overflow:hidden;background:#000}canvas{display:block}</style>
<script type="importmap">{"imports":{"three":"/three/build/three.module.js","three/addons/":"/three/examples/jsm/"}}</script>
</head><body>
<script type="module">
const camera = ${JSON.stringify(camera)};
try {
  const THREE = await import("three");
  const { GLTFLoader } = await import("three/addons/loaders/GLTFLoader.js");
  const started = performance.now();
  const loader = new GLTFLoader();
  if (${plugin}) {
    const { MeshcolorFilteredAtlas } = await import("/plugin/MeshcolorFilteredAtlas.js");
    loader.register((parser) => new MeshcolorFilteredAtlas(parser));
  }
  const gltf = await loader.loadAsync("/model.glb");
  const pluginMaterials = gltf.userData.meshcolorFilteredAtlas ? gltf.userData.meshcolorFilteredAtlas.materials : 0;
  if (${plugin} && !pluginMaterials) throw new Error("the plugin patched no material (no MESHCOLOR_filtered_atlas in the file?)");
  const loadMs = performance.now() - started;
  const renderer = new THREE.WebGLRenderer({ antialias: false, preserveDrawingBuffer: true });
  renderer.setPixelRatio(1);
  renderer.setSize(camera.width * ${supersample}, camera.height * ${supersample}, false);
  renderer.outputColorSpace = THREE.SRGBColorSpace;
  renderer.toneMapping = THREE.NoToneMapping;
  const [r, g, b] = camera.background;
  renderer.setClearColor(new THREE.Color().setRGB(r / 255, g / 255, b / 255, THREE.SRGBColorSpace), 1);
  document.body.appendChild(renderer.domElement);
  const scene = new THREE.Scene();
  scene.add(gltf.scene);
  const cam = new THREE.PerspectiveCamera(camera.fovYDegrees, camera.width / camera.height, camera.near, camera.far);
  cam.position.set(...camera.eye);
  cam.up.set(...camera.up);
  cam.lookAt(...camera.target);
  cam.updateMatrixWorld(true);
  if (${headlight} > 0) {
    const light = new THREE.PointLight(0xffffff, ${headlight}, 0, 0);
    light.position.set(...camera.eye);
    scene.add(light);
  }
  const gl = renderer.getContext();
  // A first frame compiles the shaders and uploads the textures; the second one is timed.
  renderer.render(scene, cam);
  gl.finish();
  const firstMs = performance.now() - started - loadMs;
  const t = performance.now();
  renderer.render(scene, cam);
  gl.finish();
  const renderMs = performance.now() - t;
  let meshes = 0, unlit = 0, triangles = 0;
  gltf.scene.traverse((o) => {
    if (!o.isMesh) return;
    meshes++;
    for (const m of [].concat(o.material)) if (m.isMeshBasicMaterial) unlit++;
    const g = o.geometry;
    triangles += (g.index ? g.index.count : g.attributes.position.count) / 3;
  });
  window.renderResult = {
    dataUrl: renderer.domElement.toDataURL("image/png"),
    width: renderer.domElement.width, height: renderer.domElement.height,
    webgl2: renderer.capabilities.isWebGL2 !== false && typeof WebGL2RenderingContext !== "undefined" && gl instanceof WebGL2RenderingContext,
    glRenderer: (() => { const e = gl.getExtension("WEBGL_debug_renderer_info"); return e ? gl.getParameter(e.UNMASKED_RENDERER_WEBGL) : gl.getParameter(gl.RENDERER); })(),
    threeRevision: THREE.REVISION,
    loadMs, firstFrameMs: firstMs, renderMs, meshes, unlitMaterials: unlit, triangles, pluginMaterials,
  };
} catch (e) {
  window.renderError = (e && (e.stack || e.message)) || String(e);
}
</script></body></html>`;
}

const opts = parseArgs(process.argv.slice(2));
const glbPath = resolve(opts.glb);
const outPath = resolve(opts.out);
const diffPath = outPath.replace(/(\.png)?$/i, "-diff.png");
const summary = { glb: opts.glb, out: opts.out, ok: false };
const errors = [];
let server, browser;
let exitCode = 1;
try {
  const camera = parseCamera(await readFile(resolve(opts.camera), "utf8").catch((e) => { throw new Error(`cannot read the camera file ${opts.camera}: ${e.message}`); }), opts.camera);
  const glb = await readFile(glbPath).catch((e) => { throw new Error(`cannot read the GLB ${opts.glb}: ${e.message}`); });
  if (glb.length < 12 || glb.readUInt32LE(0) !== 0x46546c67) throw new Error(`${opts.glb} is not a GLB file (no glTF magic)`);
  let reference = null;
  if (opts.reference) {
    const buf = await readFile(resolve(opts.reference)).catch((e) => { throw new Error(`cannot read the reference ${opts.reference}: ${e.message}`); });
    try { reference = PNG.sync.read(buf); } catch (e) { throw new Error(`the reference ${opts.reference} is not a readable PNG: ${e.message}`); }
  }

  let threeRoot;
  try { threeRoot = resolve(dirname(fileURLToPath(import.meta.resolve("three"))), ".."); } catch { threeRoot = join(here, "node_modules/three"); }
  if (opts.lit && camera.headlight === undefined) throw new Error(`--lit: the camera file ${opts.camera} has no "headlight"`);
  const html = pageHtml(camera, opts.plugin, opts.supersample, opts.lit ? camera.headlight : 0);
  const pluginRoot = resolve(here, "../../web/three");
  const types = { ".js": "text/javascript", ".mjs": "text/javascript", ".json": "application/json", ".wasm": "application/wasm" };
  server = createServer(async (req, res) => {
    const path = decodeURIComponent(new URL(req.url, "http://x").pathname);
    const send = (status, type, body) => { res.writeHead(status, { "content-type": type, "cache-control": "no-store" }); res.end(body); };
    if (path === "/" || path === "/index.html") return send(200, "text/html", html);
    if (path === "/model.glb") return send(200, "model/gltf-binary", glb);
    if (path.startsWith("/plugin/")) {
      const file = normalize(join(pluginRoot, path.slice("/plugin/".length)));
      if (file.startsWith(pluginRoot + sep)) {
        try { return send(200, "text/javascript", await readFile(file)); } catch { /* 404 below */ }
      }
    }
    if (path.startsWith("/three/")) {
      const file = normalize(join(threeRoot, path.slice("/three/".length)));
      if (file.startsWith(threeRoot + sep)) {
        try { return send(200, types[extname(file)] || "application/octet-stream", await readFile(file)); } catch { /* 404 below */ }
      }
    }
    send(404, "text/plain", "not found");
  });
  await new Promise((ok, fail) => { server.once("error", fail); server.listen(0, "127.0.0.1", ok); });
  const port = server.address().port;

  const started = Date.now();
  try {
    browser = await launch(FLAGS.webgl2, { timeout: TIMEOUT_MS });
  } catch (e) {
    throw new Error(`cannot launch Chromium at ${CHROMIUM_PATH} (set CHROMIUM): ${e.message.split("\n")[0]}`);
  }
  const page = await browser.newPage({ viewport: { width: camera.width, height: camera.height }, deviceScaleFactor: 1 });
  page.setDefaultTimeout(TIMEOUT_MS);
  page.on("console", (m) => { if (m.type() === "error") errors.push(`console: ${m.text()}`); });
  page.on("pageerror", (e) => errors.push(`page error: ${e}`));
  // (Not "requestfailed": three's FileLoader reads the body as a stream, which Chromium
  // reports as net::ERR_ABORTED although the load succeeds.)
  page.on("response", (r) => { if (r.status() >= 400) errors.push(`HTTP ${r.status()} for ${r.url()}`); });
  await page.goto(`http://127.0.0.1:${port}/index.html`, { timeout: TIMEOUT_MS });
  try {
    await page.waitForFunction(() => window.renderResult || window.renderError, null, { timeout: TIMEOUT_MS });
  } catch (e) {
    throw new Error(`the page did not finish rendering within ${TIMEOUT_MS / 1000} s${errors.length ? ` (${errors.join(" | ")})` : ""}`);
  }
  const pageError = await page.evaluate(() => window.renderError || null);
  if (pageError) throw new Error(`rendering failed in the page: ${pageError}`);
  const result = await page.evaluate(() => window.renderResult);
  const wallMs = Date.now() - started;
  let png = PNG.sync.read(Buffer.from(result.dataUrl.replace(/^data:image\/png;base64,/, ""), "base64"));
  const ss = opts.supersample;
  if (png.width !== camera.width * ss || png.height !== camera.height * ss) throw new Error(`the canvas is ${png.width}x${png.height}, expected ${camera.width * ss}x${camera.height * ss}`);
  if (ss > 1) png = downsample(png, ss);
  // --downsample: the picture and the reference (rendered at the camera's size) both averaged
  // down, to compare what two rasterisers show without their sub-pixel sample positions.
  if (opts.downsample > 1) {
    if (png.width % opts.downsample || png.height % opts.downsample) throw new Error(`--downsample ${opts.downsample} does not divide ${png.width}x${png.height}`);
    png = downsample(png, opts.downsample);
    if (reference) reference = downsample(reference, opts.downsample);
  }
  for (let i = 3; i < png.data.length; i += 4) png.data[i] = 255; // the canvas is opaque
  await mkdir(dirname(outPath), { recursive: true });
  await writeFile(outPath, PNG.sync.write(png));
  Object.assign(summary, {
    width: png.width, height: png.height, three: result.threeRevision, webgl2: result.webgl2, gl_renderer: result.glRenderer,
    meshes: result.meshes, unlit_materials: result.unlitMaterials, triangles: result.triangles,
    plugin: opts.plugin, plugin_materials: result.pluginMaterials, headlight: opts.lit ? camera.headlight : 0,
    load_ms: Math.round(result.loadMs), first_frame_ms: Math.round(result.firstFrameMs), render_ms: +result.renderMs.toFixed(2), wall_ms: wallMs,
  });
  console.log(`rendered ${opts.glb} -> ${opts.out}: ${png.width}x${png.height}, ${result.meshes} meshes (${result.unlitMaterials} unlit materials), ${result.triangles} triangles; load ${summary.load_ms} ms, first frame ${summary.first_frame_ms} ms, render ${summary.render_ms} ms, wall ${wallMs} ms (${result.glRenderer}, three r${result.threeRevision})`);
  if (!result.webgl2) errors.push("not a WebGL2 context");
  if (result.meshes && result.unlitMaterials < result.meshes && !opts.lit) console.log(`warning: only ${result.unlitMaterials} of the meshes' materials are unlit (MeshBasicMaterial); with no lights, lit ones render black`);

  let compareOk = true;
  if (reference) {
    const c = compare(png, reference, camera.background, opts);
    summary.reference = opts.reference;
    summary.mask = opts.mask;
    summary.thresholds = { max_mean: opts.maxMean, max_bad_fraction: opts.maxBadFraction, bad_threshold: opts.badThreshold, min_coverage_agreement: MIN_COVERAGE_AGREEMENT };
    if (c.diff) { await writeFile(diffPath, PNG.sync.write(c.diff)); summary.diff = diffPath; }
    if (c.stats) {
      Object.assign(summary, c.stats);
      const s = c.stats;
      console.log(`compare with ${opts.reference}: ${s.compared_pixels} pixels compared, mean |diff| ${s.mean_abs_diff} (max ${opts.maxMean}), max ${s.max_abs_diff}, bad (> ${opts.badThreshold}) ${s.bad_pixels} = ${s.bad_fraction} (max ${opts.maxBadFraction}), coverage agreement ${s.coverage_agreement} (min ${MIN_COVERAGE_AGREEMENT}), coverage render ${s.coverage_render} / reference ${s.coverage_reference} px, IoU ${s.coverage_iou}`);
    }
    if (!c.ok) { compareOk = false; summary.compare_failure = c.reason; console.error(`three-render: comparison FAILED: ${c.reason}`); }
    else console.log("compare: ok");
  }
  if (errors.length) console.error(`three-render: FAILED: ${errors.length} console/page error(s):\n  ${errors.join("\n  ")}`);
  summary.errors = errors;
  summary.ok = compareOk && errors.length === 0;
  exitCode = summary.ok ? 0 : 1;
} catch (e) {
  summary.error = e.message;
  if (errors.length) summary.errors = errors;
  console.error(`three-render: FAILED: ${e.message}${errors.length ? `\n  console/page errors:\n  ${errors.join("\n  ")}` : ""}`);
  exitCode = 1;
} finally {
  if (browser) await browser.close().catch(() => {});
  if (server) { server.closeAllConnections?.(); await new Promise((ok) => server.close(ok)); }
}
console.log(JSON.stringify(summary));
process.exit(exitCode);
