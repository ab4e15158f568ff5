// The export checks' figures as Markdown (scripts/bench-export.sh writes them to
// docs/bench/export-three.md): reads the JSON summaries that scripts/test-export.sh left in DIR.
import { readFile } from "node:fs/promises";
import { join } from "node:path";
import { execSync } from "node:child_process";

const dir = process.argv[2];
const read = async (name) => JSON.parse(await readFile(join(dir, `${name}.json`), "utf8"));
const cell = (r) => `${r.mean_abs_diff.toFixed(2)} (${(100 * r.bad_fraction).toFixed(2)} %)`;
const dists = [["close", "close-up (0.3)"], ["whole", "whole object (1.0)"], ["small", "whole object small (5.0)"]];
let gl = "";
const lines = [];
lines.push("# Exports in three.js");
lines.push("");
let machine = "";
try { machine = execSync("uname -srm", { encoding: "utf8" }).trim(); } catch { machine = "unknown"; }
lines.push(`Machine: ${machine}. Command: \`bash scripts/bench-export.sh\` (runs \`scripts/test-export.sh --report\`).`);
lines.push("");
lines.push("three.js r187 GLTFLoader in headless Chromium (WebGL2 on SwiftShader) draws each export (unlit) from the camera of our own render");
lines.push("(`meshcolor-studio render --filter trilinear --unlit`, lavapipe) at three orbit distances: with the plain fallback");
lines.push("(the viewer atlas as base-color texture, the viewer's own mips) and with the plugin `web/three/MeshcolorFilteredAtlas.js`");
lines.push("(exact trilinear mesh-color filtering from `MESHCOLOR_filtered_atlas`). Figures: mean |difference| in 8-bit sRGB steps");
lines.push("(largest channel per pixel) and, in brackets, the pixels over 24, over the pixels both images cover. The last column");
lines.push("renders both at 2560×1920 and averages 4×4 pixels in linear light (the bound of the test, mean <= 1, applies there):");
lines.push("where faces are smaller than a pixel, one sample per pixel shows the two rasterisers' sub-pixel positions, not the filtering.");
lines.push("");
lines.push("| mesh | distance | fallback vs ours | plugin vs ours | plugin vs ours, 4×4 samples per pixel |");
lines.push("|---|---|---|---|---|");
const meshes = [["bunny", "bunny (built-in, R = 4)"], ["random", "bunny, random color per vertex (PLY)"], ["textured", "dragon 11 102 faces, baked 1024² lines texture (OBJ)"]];
for (const [mesh, label] of meshes) {
  for (const [d, dl] of dists) {
    const f = await read(`${mesh}-${d}-fallback`), p1 = await read(`${mesh}-${d}-plugin-1x`), p = await read(`${mesh}-${d}-plugin`);
    gl = f.gl_renderer;
    lines.push(`| ${label} | ${dl} | ${cell(f)} | ${cell(p1)} | ${cell(p)} |`);
  }
}
lines.push("");
lines.push("The baked textured mesh against its original (the same mesh with its UVs and texture as a plain glTF), each");
lines.push("rendered by three.js at 4×4 supersampling and box-averaged in linear light (what each file shows, without the");
lines.push("aliasing of one-texel lines at one sample per pixel); beside it, the original at one sample per pixel against the same:");
lines.push("");
lines.push("| distance | fallback vs original | plugin vs original | original at 1 sample per pixel vs original |");
lines.push("|---|---|---|---|");
for (const [d, dl] of dists) {
  const f = await read(`textured-${d}-fallback-vs-original`), p = await read(`textured-${d}-plugin-vs-original`), o = await read(`textured-${d}-original-1x`);
  lines.push(`| ${dl} | ${cell(f)} | ${cell(p)} | ${cell(o)} |`);
}
const truthCell = (r) => `${r.mean_abs_diff.toFixed(2)} / ${r.p99_abs_diff} / ${r.max_abs_diff}`;
for (const [filter, title, about] of [
  ["linear", "the mesh colors linear filter (the surface itself)",
    "Where two faces share a block (paired along their diagonal), the atlas shows the bilinear interpolation of the pair's cell, which differs from\n" +
    "the linear filter by up to |D|/4 (D = C00 + C11 - C10 - C01): small on smooth paint, large on an independent random color per vertex (R = 1)."],
  ["atlas-bilinear", "the atlas-bilinear field in our atlas's face frames (what the atlas shows when magnified)",
    "The test's bound: the plugin at 4×4 samples per pixel within a mean of 2 of this truth (4 for the whole object small)."],
]) {
  lines.push("");
  lines.push(`Against the f64 ground truth of ${title}: \`meshcolor-studio ground-truth --filter ${filter} --rays 8\`, each pixel the mean of`);
  lines.push("8×8 jittered rays cast on the CPU and evaluated at the finest level in f64, averaged in linear light. Figures: mean / p99 / max");
  lines.push("|difference| (8-bit sRGB, largest channel), over the pixels both images cover. 4×4: rendered at 2560×1920 and averaged down.");
  lines.push(about);
  lines.push("");
  lines.push("| mesh | distance | ours | fallback | plugin | ours, 4×4 | plugin, 4×4 |");
  lines.push("|---|---|---|---|---|---|---|");
  for (const [mesh, label] of meshes) {
    for (const [d, dl] of dists) {
      const cells = [];
      for (const img of ["ours", "fallback", "plugin-1x", "ours4", "plugin"]) cells.push(truthCell(await read(`${mesh}-${d}-${img}-vs-${filter}`)));
      lines.push(`| ${label} | ${dl} | ${cells.join(" | ")} |`);
    }
  }
}
lines.push("");
lines.push("The PBR export (`builtin:material`: the bunny at R = 8 with every material channel painted on a layer: metal, glossy to");
lines.push("rough, emission, strong bumps) drawn by three.js's MeshStandardMaterial from its metallic-roughness, emissive and normal");
lines.push("textures and tangents, lit by one point light at the eye without falloff, against our PBR shading with the headlight alone");
lines.push("(`render --shading pbr --no-environment`), both at 2560×1920 averaged 4×4. The models differ: three.js uses the");
lines.push("height-correlated Smith term (ours: glTF's separable one), no (1 - F) on the diffuse, a roughness floor of 0.0525 raised by");
lines.push("its normals' screen derivatives, and its own mips of the 8-bit normal texture where we differentiate the height at the");
lines.push("trilinear level; the test's bounds are the means 5 / 6 / 11. The same on the 202k-face dragon scan with a random");
lines.push("material per vertex (`--resolution 1 --paint-material random`: base color, roughness, metal or not, emission and height");
lines.push("per vertex, linear over each face; exported with `--export-density 20`), where half the vertices are metal with");
lines.push("roughness down to 0; bounds 12 / 12 / 20.");
lines.push("");
lines.push("| distance | bunny, smooth material | dragon 202k, random material per vertex |");
lines.push("|---|---|---|");
for (const [d, dl] of dists) lines.push(`| ${dl} | ${cell(await read(`material-${d}-lit`))} | ${cell(await read(`dragon-material-${d}-lit`))} |`);
lines.push("");
lines.push(`WebGL renderer: ${gl}.`);
console.log(lines.join("\n"));
