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

/** Launches headless Chromium with `args` (and playwright launch `options`). */
export const launch = (args, options = {}) => chromium.launch({ executablePath: CHROMIUM_PATH, headless: true, args, ...options });

const TYPES = { ".html": "text/html", ".js": "text/javascript", ".mjs": "text/javascript", ".wasm": "application/wasm", ".css": "text/css", ".png": "image/png", ".json": "application/json" };

/**
 * Serves the files under `root` on 127.0.0.1 at a free port (`/` is `index.html`), and the
 * in-memory `pages` (path → HTML) before them; uncached. Resolves to the listening server.
 */
export async function serve(root, pages = {}) {
  const server = createServer(async (req, res) => {
    const path = normalize(decodeURIComponent(new URL(req.url, "http://x").pathname)).replace(/^(\.\.[/\\])+/, "");
    const send = (status, type, body) => { res.writeHead(status, { "content-type": type, "cache-control": "no-store" }); res.end(body); };
    if (pages[path] !== undefined) return send(200, "text/html", pages[path]);
    const file = join(root, path === "/" ? "index.html" : path);
    try {
      send(200, TYPES[extname(file)] || "application/octet-stream", await readFile(file));
    } catch {
      send(404, "text/plain", "not found");
    }
  });
  await new Promise((ok, fail) => { server.once("error", fail); server.listen(0, "127.0.0.1", ok); });
  return server;
}
