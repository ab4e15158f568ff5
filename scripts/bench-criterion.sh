#!/usr/bin/env bash
# The criterion micro-benchmarks of the core (bench/benches/core_criterion.rs), then their
# medians and 95 % intervals as docs/bench/criterion.md and criterion.csv (criterion's own
# reports and history stay in $CARGO_TARGET_DIR/criterion/).
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/lib/env.sh
start=$(date +%s)
cargo bench --locked -p meshcolors-bench --bench core_criterion
node - "$CARGO_TARGET_DIR/criterion" "$start" "$(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //'), $(nproc) cores" <<'JS'
const fs = require("fs"), path = require("path");
const [dir, start, machine] = process.argv.slice(2);
const found = [];
const walk = (d) => {
  for (const e of fs.readdirSync(d, { withFileTypes: true })) {
    const p = path.join(d, e.name);
    // Only this run's results: criterion keeps benchmarks that no longer exist.
    if (e.isDirectory() && e.name === "new") { if (fs.statSync(path.join(p, "estimates.json")).mtimeMs >= start * 1000) found.push(p); }
    else if (e.isDirectory() && e.name !== "base" && e.name !== "report") walk(p);
  }
};
walk(dir);
const rows = found.map((d) => {
  const b = JSON.parse(fs.readFileSync(path.join(d, "benchmark.json")));
  const m = JSON.parse(fs.readFileSync(path.join(d, "estimates.json"))).median;
  const n = b.throughput ? Object.values(b.throughput)[0] : 1;
  return { group: b.group_id, name: b.function_id, ns: m.point_estimate, lo: m.confidence_interval.lower_bound, hi: m.confidence_interval.upper_bound, n };
}).sort((a, b) => (a.group + a.name).localeCompare(b.group + b.name));
const time = (ns) => ns >= 1e6 ? `${(ns / 1e6).toFixed(2)} ms` : ns >= 1e3 ? `${(ns / 1e3).toFixed(1)} µs` : `${ns.toFixed(0)} ns`;
const per = (r) => r.n > 1 ? `${(r.n / (r.ns * 1e-9) / 1e6).toFixed(2)} M/s (${time(r.ns / r.n)} each)` : "";
let md = `# Criterion micro-benchmarks of the core\n\nMachine: ${machine}. Command: \`bash scripts/bench-criterion.sh\` (criterion 0.8, release; median of criterion's samples with its 95 % interval).\n\n| group | benchmark | median | 95 % interval | throughput |\n|---|---|---|---|---|\n`;
let csv = "group,benchmark,median_ns,lower_ns,upper_ns,elements\n";
for (const r of rows) {
  md += `| ${r.group} | ${r.name} | ${time(r.ns)} | ${time(r.lo)} – ${time(r.hi)} | ${per(r)} |\n`;
  csv += `"${r.group}","${r.name}",${r.ns},${r.lo},${r.hi},${r.n}\n`;
}
fs.writeFileSync("docs/bench/criterion.md", md);
fs.writeFileSync("docs/bench/criterion.csv", csv);
process.stdout.write(md);
JS
