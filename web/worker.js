// A Web Worker for the page's long file operations (Export glTF, Save project; see
// app/src/jobs.rs). It runs its own instance of the page's wasm module (the compiled module is
// posted with the job, so nothing is downloaded or compiled again) on a copy of the document
// (recovery journal records), posts {progress: [stage, fraction]} as it goes, and at the end
// {files: [[name, bytes], ...]} or {error: message}. The page terminates it to cancel.
import { initSync, run_job_in_worker } from "./pkg/meshcolor_studio.js";

self.onmessage = ({ data }) => {
  try {
    initSync({ module: data.module });
    const files = run_job_in_worker(data.kind, data.name, data.journal, data.options, (stage, fraction) => {
      self.postMessage({ progress: [stage, fraction] });
    });
    self.postMessage({ files }, files.map(([, bytes]) => bytes.buffer));
  } catch (e) {
    self.postMessage({ error: String((e && e.message) || e) });
  }
};
