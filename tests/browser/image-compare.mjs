// Image comparisons shared by the browser checks (three-render.mjs, compare-png.mjs): a
// linear-light box downsampling, and the per-pixel comparison of a picture with a reference.
//
// compare(): a pixel is covered where it differs from the background by more than 8 in some
// channel; the compared pixels are those either image covers (mask "either", silhouettes
// included) or both cover (mask "both"). Per pixel it takes the largest channel difference
// (8-bit sRGB steps) and reports their mean, 99th percentile and maximum, and the fraction
// over opts.badThreshold; it fails when the mean exceeds opts.maxMean, the bad fraction exceeds
// opts.maxBadFraction, fewer than 97% of all pixels agree on background vs. mesh, or the sizes
// differ.
import { PNG } from "pngjs";

/** A pixel differs from the background by more than this in some channel: it shows the mesh. */
export const COVERAGE_TOLERANCE = 8;
/** The fraction of all pixels that must agree on background vs. mesh. */
export const MIN_COVERAGE_AGREEMENT = 0.97;

// N×N box average in linear light (sRGB decoded, averaged, encoded): the supersampled image
// at the camera's size.
export function downsample(big, n) {
  const width = big.width / n, height = big.height / n;
  const out = new PNG({ width, height });
  const toLinear = (c) => { const x = c / 255; return x <= 0.04045 ? x / 12.92 : ((x + 0.055) / 1.055) ** 2.4; };
  const toSrgb = (x) => Math.round(255 * (x <= 0.0031308 ? 12.92 * x : 1.055 * x ** (1 / 2.4) - 0.055));
  for (let y = 0; y < height; y++) {
    for (let x = 0; x < width; x++) {
      for (let c = 0; c < 3; c++) {
        let sum = 0;
        for (let dy = 0; dy < n; dy++) for (let dx = 0; dx < n; dx++) sum += toLinear(big.data[((y * n + dy) * big.width + x * n + dx) * 4 + c]);
        out.data[(y * width + x) * 4 + c] = toSrgb(sum / (n * n));
      }
      out.data[(y * width + x) * 4 + 3] = 255;
    }
  }
  return out;
}

export function compare(image, reference, background, opts) {
  if (image.width !== reference.width || image.height !== reference.height) {
    return { ok: false, reason: `size mismatch: render ${image.width}x${image.height}, reference ${reference.width}x${reference.height}` };
  }
  const { width, height } = image;
  const n = width * height;
  const diff = new PNG({ width, height });
  let masked = 0, sum = 0, bad = 0, agree = 0, coveredA = 0, coveredB = 0, both = 0, maxDiff = 0;
  const histogram = new Uint32Array(256);
  for (let p = 0; p < n; p++) {
    const i = p * 4;
    let d = 0, offA = 0, offB = 0;
    for (let c = 0; c < 3; c++) {
      const a = image.data[i + c], b = reference.data[i + c];
      const dc = Math.abs(a - b);
      if (dc > d) d = dc;
      offA = Math.max(offA, Math.abs(a - background[c]));
      offB = Math.max(offB, Math.abs(b - background[c]));
      diff.data[i + c] = Math.min(255, dc * 4);
    }
    diff.data[i + 3] = 255;
    const inA = offA > COVERAGE_TOLERANCE, inB = offB > COVERAGE_TOLERANCE;
    if (inA) coveredA++;
    if (inB) coveredB++;
    if (inA && inB) both++;
    if (inA === inB) agree++;
    if (opts.mask === "both" ? inA && inB : inA || inB) {
      masked++;
      sum += d;
      if (d > opts.badThreshold) bad++;
      if (d > maxDiff) maxDiff = d;
      histogram[d]++;
    }
  }
  const mean = masked ? sum / masked : 0;
  // The 99th percentile: the smallest difference that at least 99% of the pixels stay within.
  let p99 = 0;
  for (let seen = 0; p99 < 255 && (seen += histogram[p99]) < 0.99 * masked; p99++);
  const badFraction = masked ? bad / masked : 0;
  const coverageAgreement = agree / n;
  const reasons = [];
  if (mean > opts.maxMean) reasons.push(`mean difference ${mean.toFixed(3)} > ${opts.maxMean}`);
  if (badFraction > opts.maxBadFraction) reasons.push(`bad-pixel fraction ${badFraction.toFixed(5)} > ${opts.maxBadFraction} (threshold ${opts.badThreshold})`);
  if (coverageAgreement < MIN_COVERAGE_AGREEMENT) reasons.push(`coverage agreement ${coverageAgreement.toFixed(5)} < ${MIN_COVERAGE_AGREEMENT}`);
  if (!masked) reasons.push("neither image shows anything but the background");
  return {
    ok: reasons.length === 0, reason: reasons.join("; ") || null, diff,
    stats: {
      compared_pixels: masked, mean_abs_diff: +mean.toFixed(4), p99_abs_diff: p99, max_abs_diff: maxDiff, bad_pixels: bad, bad_fraction: +badFraction.toFixed(6),
      coverage_agreement: +coverageAgreement.toFixed(6), coverage_render: coveredA, coverage_reference: coveredB,
      coverage_iou: coveredA + coveredB - both ? +(both / (coveredA + coveredB - both)).toFixed(6) : 1,
    },
  };
}
