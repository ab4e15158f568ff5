// Validates glTF 2.0 assets (.glb or .gltf) with the Khronos glTF-Validator (npm
// gltf-validator). Prints one line per file: its name, the numbers of errors, warnings and
// infos, and the codes of the errors and warnings (each error with its message and JSON
// pointer). External resources (buffers, images) are resolved relative to the file.
//
// Usage: node gltf-validate.mjs FILE...
//   GLTF_VALIDATOR_REPORT=PATH  also write a JSON summary of all reports to PATH.
// Exit code 1 if any file has errors or cannot be read or validated; warnings do not fail.
import { readFile, writeFile } from "node:fs/promises";
import { basename, dirname, resolve, extname } from "node:path";
import * as validator from "gltf-validator";

const files = process.argv.slice(2);
if (!files.length || files.some((f) => f === "-h" || f === "--help")) {
  console.error("usage: node gltf-validate.mjs FILE.glb|FILE.gltf ...  (GLTF_VALIDATOR_REPORT=PATH for a JSON summary)");
  process.exit(2);
}

const severities = ["error", "warning", "info", "hint"];
const summary = { validator: validator.version(), files: [] };
let failed = false;

for (const file of files) {
  const fullpath = resolve(file);
  const entry = { file, numErrors: null, numWarnings: null, numInfos: null, numHints: null, truncated: false, issues: [] };
  summary.files.push(entry);
  try {
    const bytes = new Uint8Array(await readFile(fullpath));
    const ext = extname(file).toLowerCase();
    const report = await validator.validateBytes(bytes, {
      uri: basename(file),
      format: ext === ".glb" ? "glb" : ext === ".gltf" ? "gltf" : undefined,
      maxIssues: 0,
      writeTimestamp: false,
      externalResourceFunction: async (uri) => {
        const path = resolve(dirname(fullpath), decodeURIComponent(uri));
        try {
          return new Uint8Array(await readFile(path));
        } catch (e) {
          throw `cannot read external resource ${uri} (${path}): ${e.message}`;
        }
      },
    });
    const issues = report.issues;
    Object.assign(entry, {
      numErrors: issues.numErrors, numWarnings: issues.numWarnings, numInfos: issues.numInfos, numHints: issues.numHints,
      truncated: !!issues.truncated,
      issues: issues.messages.map((m) => ({ severity: severities[m.severity] ?? String(m.severity), code: m.code, message: m.message, pointer: m.pointer ?? null, offset: m.offset ?? null })),
      info: report.info ? { version: report.info.version, generator: report.info.generator, extensionsUsed: report.info.extensionsUsed, resources: report.info.resources?.length, drawCallCount: report.info.drawCallCount, totalVertexCount: report.info.totalVertexCount, totalTriangleCount: report.info.totalTriangleCount } : null,
    });
    const codes = (sev) => {
      const counts = {};
      for (const m of entry.issues) if (m.severity === sev) counts[m.code] = (counts[m.code] || 0) + 1;
      return Object.entries(counts).map(([c, n]) => (n > 1 ? `${c}x${n}` : c)).join(",");
    };
    let line = `${file}: errors=${entry.numErrors} warnings=${entry.numWarnings} infos=${entry.numInfos}`;
    if (entry.numErrors) line += ` error-codes=[${codes("error")}]`;
    if (entry.numWarnings) line += ` warning-codes=[${codes("warning")}]`;
    console.log(line);
    for (const m of entry.issues) {
      if (m.severity === "error") console.log(`  error ${m.code}: ${m.message} at ${m.pointer ?? (m.offset != null ? `byte ${m.offset}` : "?")}`);
      else if (m.severity === "warning") console.log(`  warning ${m.code}: ${m.message}${m.pointer ? ` at ${m.pointer}` : ""}`);
    }
    if (entry.numErrors > 0) failed = true;
  } catch (e) {
    failed = true;
    entry.loadError = String(e?.message ?? e);
    console.log(`${file}: FAILED to validate: ${entry.loadError}`);
  }
}

if (process.env.GLTF_VALIDATOR_REPORT) {
  await writeFile(process.env.GLTF_VALIDATOR_REPORT, JSON.stringify(summary, null, 2) + "\n");
}
process.exit(failed ? 1 : 0);
