// Shared by the headless-Chromium scripts (the e2e test, the three.js render, the wasm
// benchmark): Chromium's flags for WebGL2 (SwiftShader) and WebGPU, its launch, and a static
// file server on 127.0.0.1.
import { createServer } from "node:http";
import { readFile } from "node:fs/promises";
import { extname, join, normalize } from "node:path";
import { chromium } from "playwright-core";

const common = ["--no-sandbox", "--disable-quic", "--no-first-run", "--disable-background-networking", "--disable-component-update", "--disable-sync"];

/** Chromium's command-line flags per graphics mode. */
export const FLAGS = {
  webgl2: [...common, "--disable-gpu"],
  webgpu: [...common, "--enable-unsafe-webgpu", "--enable-features=Vulkan", "--use-vulkan=swiftshader", "--use-angle=swiftshader"],
};

/** The Chromium binary: $CHROMIUM, else Debian's. */
export const CHROMIUM_PATH = process.env.CHROMIUM || "/usr/bin/chromium";

/**
 * Resident memory (bytes) of all descendants of process `pid` (not `pid` itself), from /proc
 * (Linux): called with this script's pid, the Chromium it launched, every process of it.
 * `rss` sums each process's resident set (pages shared between processes count in each);
 * `pss` sums the proportional set sizes (a shared page counts once, split among its
 * sharers): what the processes hold together. `detail`, when given, gets both per process type.
 */
export async function treeMemory(pid, detail = null) {
  const { readdir, readFile: read } = await import("node:fs/promises");
  const parent = new Map(), mem = new Map(), kind = new Map();
  for (const entry of await readdir("/proc")) {
    if (!/^\d+$/.test(entry)) continue;
    try {
      const stat = await read(`/proc/${entry}/stat`, "utf8");
      const fields = stat.slice(stat.lastIndexOf(")") + 2).split(" ");
      parent.set(Number(entry), Number(fields[1]));
      const rollup = await read(`/proc/${entry}/smaps_rollup`, "utf8");
      const kb = (key) => Number((rollup.match(new RegExp(`^${key}:\\s+(\\d+) kB`, "m")) || [, 0])[1]) * 1024;
      mem.set(Number(entry), { rss: kb("Rss"), pss: kb("Pss") });
      const cmd = await read(`/proc/${entry}/cmdline`, "utf8");
      kind.set(Number(entry), (cmd.match(/--type=([a-z-]+)/) || [, "browser"])[1]);
    } catch { /* the process ended, or is not ours to read */ }
  }
  const total = { rss: 0, pss: 0 };
  for (const [p, m] of mem) {
    let q = parent.get(p);
    while (q && q !== pid) q = parent.get(q);
    if (q !== pid || p === pid) continue;
    total.rss += m.rss;
    total.pss += m.pss;
    if (detail) {
      const d = (detail[kind.get(p)] ??= { rss: 0, pss: 0 });
      d.rss += m.rss;
      d.pss += m.pss;
    }
  }
  return total;
}

/** Launches headless Chromium with `args` (and playwright launch `options`). */
export const launch = (args, options = {}) => chromium.launch({ executablePath: CHROMIUM_PATH, headless: true, args, ...options });

const TYPES = { ".html": "text/html", ".js": "text/javascript", ".mjs": "text/javascript", ".wasm": "application/wasm", ".css": "text/css", ".png": "image/png", ".json": "application/json" };

/**
 * Serves the files under `root` on 127.0.0.1 at a free port (`/` is `index.html`), and the
 * in-memory `pages` (path → HTML) and the `files` (path → a file anywhere) before them;
 * uncached. Resolves to the listening server.
 */
export async function serve(root, pages = {}, files = {}) {
  const server = createServer(async (req, res) => {
    const path = normalize(decodeURIComponent(new URL(req.url, "http://x").pathname)).replace(/^(\.\.[/\\])+/, "");
    const send = (status, type, body) => { res.writeHead(status, { "content-type": type, "cache-control": "no-store" }); res.end(body); };
    if (pages[path] !== undefined) return send(200, "text/html", pages[path]);
    const file = files[path] ?? join(root, path === "/" ? "index.html" : path);
    try {
      send(200, TYPES[extname(file)] || "application/octet-stream", await readFile(file));
    } catch {
      send(404, "text/plain", "not found");
    }
  });
  await new Promise((ok, fail) => { server.once("error", fail); server.listen(0, "127.0.0.1", ok); });
  return server;
}
