// The wasm half of the wasm/native comparison: loads the wasm-bindgen (nodejs target) build
// of meshcolors-bench-wasm, times every unit (median of 15 runs, performance.now) and prints
// `name,seconds` lines as CSV. Usage: node run.mjs PKG_DIR
import { createRequire } from "node:module";
import { resolve } from "node:path";
const require = createRequire(import.meta.url);
const pkg = require(resolve(process.argv[2], "meshcolors_bench_wasm.js"));
console.log("unit,wasm_s");
for (let i = 0; i < pkg.unit_count(); i++) {
  const t = [];
  for (let k = 0; k < 15; k++) {
    const start = performance.now();
    pkg.run_unit(i);
    t.push((performance.now() - start) / 1e3);
  }
  t.sort((a, b) => a - b);
  console.log(`${pkg.unit_name(i)},${t[t.length >> 1]}`);
}
