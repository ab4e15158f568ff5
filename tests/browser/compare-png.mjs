// Compares two PNGs of one view (no rendering): e.g. our own render or a three.js render
// against the f64 ground truth that `meshcolor-studio ground-truth` writes.
//
// Usage:
//   node compare-png.mjs --image A.png --reference B.png --camera CAMERA.json
//        [--downsample N] [--mask either|both] [--max-mean 255] [--max-bad-fraction 1] [--bad-threshold 24]
//
// --camera gives the background (see three-render.mjs for the file). --downsample N averages
// the image (not the reference) down by N in linear light first: an image rendered at N times
// the reference's size. The comparison is image-compare.mjs's compare(); by default it only
// measures (no bound). The last stdout line is a JSON summary; exit 1 when a bound fails.
import { readFile } from "node:fs/promises";
import { PNG } from "pngjs";
import { compare, downsample } from "./image-compare.mjs";

function usage(message) {
  if (message) console.error(`compare-png: ${message}`);
  console.error("usage: node compare-png.mjs --image A.png --reference B.png --camera CAMERA.json [--downsample N] [--mask either|both] [--max-mean M] [--max-bad-fraction F] [--bad-threshold T]");
  process.exit(2);
}

const opts = { maxMean: 255, maxBadFraction: 1, badThreshold: 24, mask: "either", downsample: 1 };
const names = { "--image": "image", "--reference": "reference", "--camera": "camera", "--downsample": "downsample", "--mask": "mask", "--max-mean": "maxMean", "--max-bad-fraction": "maxBadFraction", "--bad-threshold": "badThreshold" };
const argv = process.argv.slice(2);
for (let i = 0; i < argv.length; i++) {
  const key = names[argv[i]];
  if (!key) usage(`unknown argument ${argv[i]}`);
  if (i + 1 >= argv.length) usage(`${argv[i]} needs a value`);
  const value = argv[++i];
  if (["image", "reference", "camera"].includes(key)) opts[key] = value;
  else if (key === "mask") {
    if (!["either", "both"].includes(value)) usage(`--mask needs either or both, got ${value}`);
    opts.mask = value;
  } else {
    const n = Number(value);
    if (!Number.isFinite(n) || n < 0 || (key === "downsample" && !(Number.isInteger(n) && n >= 1 && n <= 8))) usage(`${argv[i - 1]}: bad value ${value}`);
    opts[key] = n;
  }
}
for (const k of ["image", "reference", "camera"]) if (!opts[k]) usage(`--${k} is required`);

const summary = { image: opts.image, reference: opts.reference, ok: false };
let exitCode = 1;
try {
  const camera = JSON.parse(await readFile(opts.camera, "utf8"));
  if (!Array.isArray(camera.background) || camera.background.length !== 3) throw new Error(`${opts.camera}: no "background" of 3 numbers`);
  let image = PNG.sync.read(await readFile(opts.image));
  const reference = PNG.sync.read(await readFile(opts.reference));
  if (opts.downsample > 1) {
    if (image.width % opts.downsample || image.height % opts.downsample) throw new Error(`--downsample ${opts.downsample} does not divide ${image.width}x${image.height}`);
    image = downsample(image, opts.downsample);
  }
  const c = compare(image, reference, camera.background, opts);
  if (c.stats) Object.assign(summary, c.stats);
  summary.mask = opts.mask;
  summary.ok = c.ok;
  if (!c.ok) { summary.compare_failure = c.reason; console.error(`compare-png: ${opts.image} vs ${opts.reference}: FAILED: ${c.reason}`); }
  else console.log(`compare ${opts.image} with ${opts.reference}: mean |diff| ${summary.mean_abs_diff}, p99 ${summary.p99_abs_diff}, max ${summary.max_abs_diff}`);
  exitCode = c.ok ? 0 : 1;
} catch (e) {
  summary.error = e.message;
  console.error(`compare-png: FAILED: ${e.message}`);
}
console.log(JSON.stringify(summary));
process.exit(exitCode);
