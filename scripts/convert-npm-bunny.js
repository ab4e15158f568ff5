// Converts the npm package `bunny` (Stanford bunny, public domain; positions and cells in
// index.js) into assets/meshes/bunny.obj. Run: npm pack bunny && tar xzf bunny-*.tgz &&
// node scripts/convert-npm-bunny.js package/index.js > assets/meshes/bunny.obj
const path = require("path");
const bunny = require(path.resolve(process.argv[2]));
const lines = [
  "# Stanford bunny (low resolution), from the npm package `bunny` 1.0.1 (public domain).",
  "# Original: Stanford 3D Scanning Repository, http://graphics.stanford.edu/data/3Dscanrep/",
  `# ${bunny.positions.length} vertices, ${bunny.cells.length} triangles`,
];
for (const p of bunny.positions) lines.push(`v ${p[0]} ${p[1]} ${p[2]}`);
for (const c of bunny.cells) lines.push(`f ${c[0] + 1} ${c[1] + 1} ${c[2] + 1}`);
process.stdout.write(lines.join("\n") + "\n");
