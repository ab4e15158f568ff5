// A Web Worker for the page's long file operations (see app/src/jobs.rs and
// app/src/opening.rs). It runs its own instance of the page's wasm module (the compiled module
// is posted with the work, so nothing is downloaded or compiled again) and posts
// {progress: [stage, fraction]} as it goes. The page terminates it to cancel.
// - A job (Export glTF, Save project) on a copy of the document (recovery journal records):
//   at the end {files: [[name, bytes], ...]} or {error: message}.
// - An open ({open: name, bytes, companions}): the file read and imported, handed back as
//   {parts: {positions, normals, faces, resolutions, samples, baseColor, ...}} (typed arrays,
//   transferred) or {error: message}; the page builds the canvas from them.
import { initSync, open_in_worker, run_job_in_worker } from "./pkg/meshcolor_studio.js";

const progress = (stage, fraction) => self.postMessage({ progress: [stage, fraction] });

self.onmessage = ({ data }) => {
  try {
    initSync({ module: data.module });
    if (data.open !== undefined) {
      const parts = open_in_worker(data.open, data.bytes, data.companions, progress);
      const arrays = ["positions", "normals", "faces", "resolutions", "samples"].map((k) => parts[k]).filter((a) => a);
      self.postMessage({ parts }, arrays.map((a) => a.buffer));
      return;
    }
    const files = run_job_in_worker(data.kind, data.name, data.journal, data.options, progress);
    self.postMessage({ files }, files.map(([, bytes]) => bytes.buffer));
  } catch (e) {
    self.postMessage({ error: String((e && e.message) || e) });
  }
};
