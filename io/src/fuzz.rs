//! The fuzzing harness's targets, shared by the fuzzer (`bench/src/bin/fuzz_io.rs`), the
//! regression test that replays saved crash inputs and the `replay` example, so that a saved
//! input is replayed exactly as it was found.

use crate::any_format::{ImportOptions, import_mesh};

/// The fuzz targets: each reader that takes untrusted bytes.
pub const TARGETS: [&str; 5] = ["ply", "obj", "gltf", "project", "snapshot"];

/// A 2 × 2 PNG, the texture the OBJ target's material refers to.
fn texture_png() -> Vec<u8> {
    let mut png = Vec::new();
    let img = image::RgbaImage::from_fn(2, 2, |x, y| {
        image::Rgba([if x == 0 { 0 } else { 200 }, if y == 0 { 0 } else { 200 }, 90, 255])
    });
    let _ = img.write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png);
    png
}

/// Runs `data` through `target`'s reader (its result, error or not, is dropped); the OBJ
/// target resolves `m.mtl` and the texture `t.png` it names. Errs only on an unknown target.
pub fn run_target(target: &str, data: &[u8]) -> Result<(), String> {
    let mtl = b"newmtl paint\nKd 0.5 0.5 0.5\nmap_Kd t.png\n".to_vec();
    let texture = texture_png();
    let resolve = move |name: &str| match name {
        "m.mtl" => Some(mtl.clone()),
        "t.png" => Some(texture.clone()),
        _ => None,
    };
    let small = ImportOptions { sample_limit: 1 << 20, ..ImportOptions::default() };
    let file = match target {
        "ply" => "f.ply",
        "obj" => "f.obj",
        "gltf" => "f.glb",
        "project" => {
            drop(crate::read_project(data));
            return Ok(());
        }
        "snapshot" => {
            // Checksums sealed again, so that mutations reach the payloads' parser.
            drop(crate::snapshot::read_journal(&crate::snapshot::reseal(data)));
            return Ok(());
        }
        other => return Err(format!("unknown fuzz target {other:?} (targets: {})", TARGETS.join(", "))),
    };
    drop(import_mesh(file, data, &resolve, &small));
    Ok(())
}
