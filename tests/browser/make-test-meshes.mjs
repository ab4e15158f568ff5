// Writes the export checks' input files, as another tool would write them:
//   random-bunny.ply       the Stanford bunny with an independent random color per vertex
//                          (8-bit sRGB vertex colors, ASCII PLY);
//   textured.obj/.mtl/.png a UV-textured mesh (the dragon scan given as an ASCII PLY, about 11k
//                          faces) with a spherical projection whose UVs wrap (vertices split
//                          along the seam) and a 1024² texture of thin lines and dots;
//   textured-original.glb  the same mesh and texture as a plain glTF (unlit), the original a
//                          viewer shows, for comparison with the baked export.
// Usage: node make-test-meshes.mjs OUT_DIR BUNNY.obj DRAGON.ply
import { readFile, writeFile, mkdir } from "node:fs/promises";
import { join } from "node:path";
import { PNG } from "pngjs";

const [outDir, bunnyPath, dragonPath] = process.argv.slice(2);
if (!outDir || !bunnyPath || !dragonPath) {
  console.error("usage: node make-test-meshes.mjs OUT_DIR BUNNY.obj DRAGON.ply");
  process.exit(2);
}
await mkdir(outDir, { recursive: true });

// xorshift64 (13, 7, 17), as the benchmarks' generator.
let state = 0x9e3779b97f4a7c15n;
function random() {
  state ^= (state << 13n) & 0xffffffffffffffffn;
  state ^= state >> 7n;
  state ^= (state << 17n) & 0xffffffffffffffffn;
  return Number(state >> 11n) / 2 ** 53;
}

// The bunny with random vertex colors.
{
  const text = await readFile(bunnyPath, "utf8");
  const v = [], f = [];
  for (const line of text.split("\n")) {
    const t = line.trim().split(/\s+/);
    if (t[0] === "v") v.push(t.slice(1, 4).map(Number));
    if (t[0] === "f") f.push(t.slice(1, 4).map((x) => parseInt(x, 10) - 1));
  }
  const lines = ["ply", "format ascii 1.0", "comment random color per vertex", `element vertex ${v.length}`,
    "property float x", "property float y", "property float z", "property uchar red", "property uchar green", "property uchar blue",
    `element face ${f.length}`, "property list uchar int vertex_indices", "end_header"];
  for (const p of v) lines.push(`${p.join(" ")} ${[0, 1, 2].map(() => Math.floor(random() * 256)).join(" ")}`);
  for (const t of f) lines.push(`3 ${t.join(" ")}`);
  await writeFile(join(outDir, "random-bunny.ply"), lines.join("\n") + "\n");
}

// The textured dragon.
const ply = await readFile(dragonPath, "utf8");
const [head, body] = ply.split("end_header\n");
const nv = +/element vertex (\d+)/.exec(head)[1];
const nf = +/element face (\d+)/.exec(head)[1];
const rows = body.split("\n");
const pos = rows.slice(0, nv).map((r) => r.trim().split(/\s+/).slice(0, 3).map(Number));
const faces = rows.slice(nv, nv + nf).map((r) => r.trim().split(/\s+/).slice(1, 4).map(Number));
const lo = [0, 1, 2].map((k) => Math.min(...pos.map((p) => p[k])));
const hi = [0, 1, 2].map((k) => Math.max(...pos.map((p) => p[k])));
const c = lo.map((l, k) => (l + hi[k]) / 2);
// Spherical UVs about the centre; a face that crosses the seam (u jumps by more than 1/2)
// gets its own texture coordinates with u + 1 where it is small (the texture wraps).
const uvOf = (p) => {
  const d = [p[0] - c[0], p[1] - c[1], p[2] - c[2]];
  const r = Math.hypot(...d) || 1;
  return [Math.atan2(d[2], d[0]) / (2 * Math.PI) + 0.5, Math.acos(Math.max(-1, Math.min(1, d[1] / r))) / Math.PI];
};
const vt = pos.map(uvOf);
const faceUv = faces.map((t) => {
  const us = t.map((i) => vt[i][0]);
  if (Math.max(...us) - Math.min(...us) <= 0.5) return t;
  return t.map((i) => {
    if (vt[i][0] >= 0.5) return i;
    vt.push([vt[i][0] + 1, vt[i][1]]);
    return vt.length - 1;
  });
});
const objLines = ["# UV-textured dragon (spherical projection, wrapping UVs)", "mtllib textured.mtl", "usemtl lines"];
for (const p of pos) objLines.push(`v ${p.join(" ")}`);
for (const t of vt) objLines.push(`vt ${t[0].toFixed(6)} ${(1 - t[1]).toFixed(6)}`);
faces.forEach((t, i) => objLines.push(`f ${t.map((v, k) => `${v + 1}/${faceUv[i][k] + 1}`).join(" ")}`));
await writeFile(join(outDir, "textured.obj"), objLines.join("\n") + "\n");
await writeFile(join(outDir, "textured.mtl"), "newmtl lines\nKd 1 1 1\nmap_Kd textured.png\n");

// 1024² texture: a warm ground, thin dark lines every 32 texels (1 texel wide) and every 128
// (2 texels), and a blue dot every 64 texels.
const size = 1024;
const png = new PNG({ width: size, height: size });
for (let y = 0; y < size; y++) {
  for (let x = 0; x < size; x++) {
    const i = (y * size + x) * 4;
    let rgb = [236, 214, 170];
    if (x % 32 === 0 || y % 32 === 0) rgb = [40, 30, 25];
    if (x % 128 < 2 || y % 128 < 2) rgb = [10, 10, 10];
    const dx = (x % 64) - 48, dy = (y % 64) - 48;
    if (dx * dx + dy * dy <= 9) rgb = [30, 90, 220];
    png.data.set([...rgb, 255], i);
  }
}
const pngBytes = PNG.sync.write(png);
await writeFile(join(outDir, "textured.png"), pngBytes);

// The original as GLB: every face corner its own vertex (positions, UVs), one unlit material.
{
  const n = faces.length * 3;
  const p32 = new Float32Array(n * 3), t32 = new Float32Array(n * 2);
  faces.forEach((t, i) => t.forEach((v, k) => {
    p32.set(pos[v], (3 * i + k) * 3);
    const uv = vt[faceUv[i][k]];
    t32.set([uv[0], uv[1]], (3 * i + k) * 2);
  }));
  const pad = (b) => Buffer.concat([b, Buffer.alloc((4 - (b.length % 4)) % 4)]);
  const parts = [pad(Buffer.from(p32.buffer)), pad(Buffer.from(t32.buffer)), pad(pngBytes)];
  const offsets = []; let at = 0;
  for (const b of parts) { offsets.push(at); at += b.length; }
  const min = [0, 1, 2].map((k) => Math.min(...pos.map((p) => p[k])));
  const max = [0, 1, 2].map((k) => Math.max(...pos.map((p) => p[k])));
  const json = {
    asset: { version: "2.0", generator: "make-test-meshes.mjs" },
    extensionsUsed: ["KHR_materials_unlit"],
    scene: 0, scenes: [{ nodes: [0] }], nodes: [{ mesh: 0 }],
    meshes: [{ primitives: [{ attributes: { POSITION: 0, TEXCOORD_0: 1 }, material: 0, mode: 4 }] }],
    materials: [{ pbrMetallicRoughness: { baseColorTexture: { index: 0 }, metallicFactor: 0, roughnessFactor: 1 }, extensions: { KHR_materials_unlit: {} } }],
    textures: [{ source: 0, sampler: 0 }],
    samplers: [{ magFilter: 9729, minFilter: 9987, wrapS: 10497, wrapT: 10497 }],
    images: [{ bufferView: 2, mimeType: "image/png" }],
    buffers: [{ byteLength: at }],
    bufferViews: [
      { buffer: 0, byteOffset: offsets[0], byteLength: p32.byteLength, target: 34962 },
      { buffer: 0, byteOffset: offsets[1], byteLength: t32.byteLength, target: 34962 },
      { buffer: 0, byteOffset: offsets[2], byteLength: pngBytes.length },
    ],
    accessors: [
      { bufferView: 0, componentType: 5126, count: n, type: "VEC3", min, max },
      { bufferView: 1, componentType: 5126, count: n, type: "VEC2" },
    ],
  };
  const jsonBuf = Buffer.from(JSON.stringify(json));
  const jsonChunk = Buffer.concat([jsonBuf, Buffer.alloc((4 - (jsonBuf.length % 4)) % 4, 0x20)]);
  const bin = Buffer.concat(parts);
  const header = Buffer.alloc(12);
  header.writeUInt32LE(0x46546c67, 0); header.writeUInt32LE(2, 4);
  header.writeUInt32LE(12 + 8 + jsonChunk.length + 8 + bin.length, 8);
  const chunk = (type, data) => { const h = Buffer.alloc(8); h.writeUInt32LE(data.length, 0); h.writeUInt32LE(type, 4); return Buffer.concat([h, data]); };
  await writeFile(join(outDir, "textured-original.glb"), Buffer.concat([header, chunk(0x4e4f534a, jsonChunk), chunk(0x004e4942, bin)]));
}
console.log(`wrote ${outDir}: random-bunny.ply, textured.obj/.mtl/.png (${faces.length} faces, ${vt.length} UVs), textured-original.glb`);
