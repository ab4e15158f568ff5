//! A mutation fuzzer for every importer and the project reader, on stable Rust with nothing
//! else installed (the coverage-guided cargo-fuzz targets are `fuzz/`, run by
//! `scripts/cargo-fuzz.sh`).
//!
//! `cargo run --release -p meshcolors-bench --bin fuzz_io -- [SECONDS_PER_TARGET] [TARGET...]`
//! (`-- --write-seeds DIR` writes the seeds as `DIR/TARGET/seed-N`, the corpora
//! `scripts/cargo-fuzz.sh` starts libFuzzer from).
//!
//! Seeds are valid files made in-process (PLY ASCII and binary, OBJ with MTL and a texture,
//! glTF with a data-URI buffer, GLB exports, a project file); each run mutates one (bit
//! flips, interesting bytes and 32-bit values, truncation, chunk deletion, duplication and
//! insertion) and feeds it to the reader under `catch_unwind`. A panic is a bug: its input is
//! written to `io/tests/fuzz-regressions/TARGET-HASH.bin`, which `io/tests/fuzz_regressions.rs`
//! replays in the test suite. Prints executions per target.
#![expect(clippy::print_stdout, clippy::print_stderr, reason = "a fuzzer reports what it ran")]

use std::path::PathBuf;
use std::sync::Arc;
use std::time::{Duration, Instant};

use meshcolors::{LinearRgba, MeshColors, Resolution, Rgba16};
use meshcolors_bench::rng::XorShift64;
use meshcolors_io::{ExportContent, ExportOptions, Project};

fn seeds() -> Vec<(&'static str, Vec<u8>)> {
    let mut out: Vec<(&'static str, Vec<u8>)> = Vec::new();
    out.push(("ply", b"ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\nproperty uchar red\nproperty uchar green\nproperty uchar blue\nelement face 2\nproperty list uchar int vertex_indices\nend_header\n0 0 0 255 0 0\n1 0 0 0 255 0\n1 1 0 0 0 255\n0 1 0 9 9 9\n3 0 1 2\n4 0 1 2 3\n".to_vec()));
    let mut bin = b"ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty double x\nproperty double y\nproperty double z\nelement face 1\nproperty list uchar uint vertex_indices\nend_header\n".to_vec();
    for c in [0.0f64, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0] {
        bin.extend_from_slice(&c.to_le_bytes());
    }
    bin.push(3);
    for i in [0u32, 1, 2] {
        bin.extend_from_slice(&i.to_le_bytes());
    }
    out.push(("ply", bin));
    out.push(("obj", b"mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0 0.5 0.5 0.5\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvn 0 0 1\nusemtl paint\nf 1/1/1 2/2/1 3/3/1 4/1/1\nf -1 -2 -3\n".to_vec()));
    let mesh = Arc::new(meshcolors::procedural::icosphere(1));
    let res = (0..mesh.face_count()).map(|f| Resolution::from_log2((f % 3) as u8).unwrap_or(Resolution::ONE)).collect();
    let mut colors = MeshColors::<Rgba16>::with_resolutions(mesh, res, LinearRgba::ZERO).expect("colors");
    colors.fill_with(|p| LinearRgba::new(p.x.abs(), p.y.abs(), p.z.abs(), 1.0)).expect("a finite field");
    for content in [ExportContent::Atlas { level: 0 }, ExportContent::VertexColors] {
        let e = meshcolors_io::export_gltf(&colors, "s", &ExportOptions { content, ..ExportOptions::default() })
            .expect("export");
        out.push(("gltf", e.files[0].bytes.clone()));
    }
    let project = Project { colors, name: "p".into(), base_color: LinearRgba::ZERO, adaptive_cap: None, layers: None };
    out.push(("project", meshcolors_io::write_project(&project, &ExportOptions::default()).expect("project")));
    let mut journal = meshcolors_io::JournalWriter::new();
    journal.record_bytes = 256;
    let records = journal.drain(project.as_ref()).expect("a journal");
    out.push(("snapshot", records.iter().flat_map(|r| r.bytes.iter().copied()).collect()));
    out.push(("gltf", br#"{"asset":{"version":"2.0"},"buffers":[{"uri":"data:application/octet-stream;base64,AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAAAAABAAIAAAA=","byteLength":44}],"bufferViews":[{"buffer":0,"byteLength":36},{"buffer":0,"byteOffset":36,"byteLength":6}],"accessors":[{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[1,1,0]},{"bufferView":1,"componentType":5123,"count":3,"type":"SCALAR"}],"meshes":[{"primitives":[{"attributes":{"POSITION":0},"indices":1}]}],"nodes":[{"mesh":0,"matrix":[1,0,0,0,0,1,0,0,0,0,1,0,0,0,0,1]}],"scenes":[{"nodes":[0]}]}"#.to_vec()));
    out
}

fn mutate(rng: &mut XorShift64, seed: &[u8]) -> Vec<u8> {
    let mut d = seed.to_vec();
    let rounds = 1 + rng.below(4);
    for _ in 0..rounds {
        let len = d.len();
        match rng.below(7) {
            0 if len > 0 => {
                let i = rng.below(len);
                d[i] ^= 1 << rng.below(8);
            }
            1 if len > 0 => {
                let i = rng.below(len);
                d[i] = [0u8, 0xff, 0x7f, 0x80, b'-', b'9', b' ', b'\n'][rng.below(8)];
            }
            2 if len >= 4 => {
                let i = rng.below(len - 3);
                let v: u32 =
                    [0, 1, u32::MAX, 0x7fff_ffff, 0x8000_0000, 65535, u32::try_from(len).unwrap_or(0)][rng.below(7)];
                d[i..i + 4].copy_from_slice(&v.to_le_bytes());
            }
            3 => d.truncate(rng.below(len + 1)),
            4 if len > 1 => {
                let a = rng.below(len);
                let b = (a + 1 + rng.below(64)).min(len);
                d.drain(a..b);
            }
            5 if len > 1 => {
                let a = rng.below(len);
                let b = (a + 1 + rng.below(64)).min(len);
                let chunk = d[a..b].to_vec();
                let at = rng.below(len);
                d.splice(at..at, chunk);
            }
            _ => {
                let at = rng.below(len + 1);
                let n = 1 + rng.below(8);
                let bytes: Vec<u8> = (0..n).map(|_| rng.next_u64() as u8).collect();
                d.splice(at..at, bytes);
            }
        }
    }
    d
}

fn main() {
    if std::env::args().nth(1).as_deref() == Some("--write-seeds") {
        let dir = PathBuf::from(std::env::args().nth(2).expect("--write-seeds DIR"));
        for (i, (target, data)) in seeds().iter().enumerate() {
            std::fs::create_dir_all(dir.join(target)).expect("corpus folder");
            std::fs::write(dir.join(target).join(format!("seed-{i}")), data).expect("seed");
        }
        return;
    }
    let mut args = std::env::args().skip(1);
    let seconds: f64 = args.next().and_then(|s| s.parse().ok()).unwrap_or(30.0);
    let mut targets: Vec<String> = args.collect();
    if targets.is_empty() {
        targets = meshcolors_io::fuzz::TARGETS.map(String::from).to_vec();
    }
    let out_dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../io/tests/fuzz-regressions");
    std::panic::set_hook(Box::new(|_| {}));
    let seeds = seeds();
    let mut rng = XorShift64(0x853c_49e6_748f_ea9b ^ u64::from(std::process::id()));
    let mut crashes = 0;
    println!("| target | seeds | executions | seconds | crashes |\n|---|---|---|---|---|");
    for target in &targets {
        let pool: Vec<&Vec<u8>> = seeds.iter().filter(|(t, _)| t == target).map(|(_, d)| d).collect();
        if pool.is_empty() {
            eprintln!("no seeds for target {target:?}");
            continue;
        }
        let start = Instant::now();
        let mut runs = 0u64;
        let mut found = 0;
        while start.elapsed() < Duration::from_secs_f64(seconds) {
            let pick = rng.below(pool.len());
            let input = mutate(&mut rng, pool[pick]);
            let t = target.clone();
            let data = input.clone();
            let ok = std::panic::catch_unwind(move || meshcolors_io::fuzz::run_target(&t, &data)).is_ok();
            runs += 1;
            if !ok {
                found += 1;
                let name = format!("{target}-{:016x}.bin", meshcolors_io::fnv1a64(&input));
                let _ = std::fs::create_dir_all(&out_dir);
                let _ = std::fs::write(out_dir.join(&name), &input);
                eprintln!("PANIC in {target}: input saved as io/tests/fuzz-regressions/{name}");
            }
        }
        crashes += found;
        println!("| {target} | {} | {runs} | {:.0} | {found} |", pool.len(), start.elapsed().as_secs_f64());
    }
    std::process::exit(i32::from(crashes > 0));
}
