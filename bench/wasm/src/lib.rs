//! The core benchmark's units of work, the same code natively and in wasm32: each function
//! does one piece of work on the bundled bunny and returns a checksum (so that nothing is
//! optimised away). `scripts/bench-wasm.sh` times them in Node (wasm) and natively
//! (`cargo run --release -p meshcolors-bench --bin wasm_native`) and reports wasm / native.

use std::sync::Arc;

use meshcolors::atlas::{Atlas, LayoutOptions, TexelFormat, TexelStore};
use meshcolors::paint::{Brush, Canvas, Ray};
use meshcolors::{DVec3, LinearRgba, Mesh, MeshColors, MipChain, Resolution, Rgba16};
use wasm_bindgen::prelude::wasm_bindgen;

fn bunny() -> Arc<Mesh> {
    Arc::new(meshcolors::assets::stanford_bunny())
}

fn painted(r: u64) -> MeshColors<Rgba16> {
    painted_on(bunny(), r)
}

/// Uniform resolution `r` (R = 1 if `r` is not a power of two) on `mesh`, filled with the
/// units' smooth pattern (also the criterion benchmarks' colors).
pub fn painted_on(mesh: Arc<Mesh>, r: u64) -> MeshColors<Rgba16> {
    let res = Resolution::from_segments(r).unwrap_or(Resolution::ONE);
    let mut c = MeshColors::<Rgba16>::new(mesh, res, LinearRgba::ZERO).unwrap_or_else(|_| unreachable!());
    c.fill_with(|p| LinearRgba::new(0.5 + 0.5 * (9.0 * p.x).sin(), 0.5 + 0.5 * (7.0 * p.y).cos(), 0.5, 1.0))
        .expect("a finite field");
    c
}

/// The names of the units, in order.
pub const UNITS: [&str; 6] = [
    "parse the bunny (OBJ)",
    "mesh colors R = 16 + fill",
    "mip chain",
    "atlas build RGBA16F",
    "1000 picks",
    "200 stamps (R = 4 to 32; streamed atlas)",
];

/// Runs unit `i` of [`UNITS`] once; returns a checksum.
#[wasm_bindgen]
pub fn run_unit(i: u32) -> f64 {
    match i {
        0 => bunny().face_count() as f64,
        1 => painted(16).sample_count() as f64,
        2 => {
            let c = painted(16);
            MipChain::new(c).map_or(0.0, |m| m.level_count() as f64)
        }
        3 => {
            let chain = MipChain::new(painted(16)).unwrap_or_else(|_| unreachable!());
            Atlas::build(&chain, LayoutOptions::default(), TexelFormat::Rgba16Float)
                .map_or(0.0, |a| a.byte_size() as f64)
        }
        4 => {
            let canvas = Canvas::new(painted(4)).unwrap_or_else(|_| unreachable!());
            grid_rays(canvas.mesh()).iter().filter_map(|r| canvas.pick(r)).map(|hit| hit.t).sum()
        }
        _ => stamps(200),
    }
}

/// `n` stamps of a stroke across the bunny as the app paints (an R = 4 canvas refined up to
/// R = 32, a streamed RGBA16F atlas: the texels of every rewritten block made for the GPU);
/// returns the bytes those updates carried.
pub fn stamps(n: u32) -> f64 {
    let mut canvas = Canvas::new(painted(4)).unwrap_or_else(|_| unreachable!());
    canvas.settings.adaptive_cap = Resolution::from_segments(32).ok();
    if canvas.enable_atlas_with(LayoutOptions::for_painting(), TexelFormat::Rgba16Float, TexelStore::Streamed).is_err()
    {
        return 0.0;
    }
    let (lo, hi) = canvas.mesh().bounding_box();
    let diag = lo.distance(hi);
    let brush = Brush { radius: 0.02 * diag, hardness: 0.6, flow: 0.6, spacing: 0.25, ..Brush::default() };
    if canvas.begin_stroke(brush, 0.0).is_err() {
        return 0.0;
    }
    let mut bytes = 0.0;
    for i in 0..n {
        let t = f64::from(i) / f64::from(n.max(2) - 1);
        // A sweep across the front, seen along -Z.
        let (u, v) = (0.2 + 0.6 * t, 0.4 + 0.2 * (6.0 * t).sin());
        let origin = DVec3::new(lo.x + u * (hi.x - lo.x), lo.y + v * (hi.y - lo.y), hi.z + diag);
        let Some(hit) = canvas.pick(&Ray { origin, direction: DVec3::NEG_Z }) else { continue };
        let normal = canvas.surface_normal(hit.face, hit.bary);
        if let Ok(edit) = canvas.stamp(hit.position, normal, 1.0) {
            #[expect(clippy::cast_precision_loss, reason = "a checksum")]
            let b = edit.atlas.update.map_or(0, |u| u.data.len()) as f64;
            bytes += b;
        }
    }
    bytes
}

/// 1000 rays along -Z through a 40 × 25 grid over `mesh`'s bounding box (the picking unit's,
/// also timed by the criterion benchmarks).
pub fn grid_rays(mesh: &Mesh) -> Vec<Ray> {
    let (lo, hi) = mesh.bounding_box();
    (0..1000u32)
        .map(|k| {
            let (u, v) = (f64::from(k % 40) / 40.0, f64::from(k / 40) / 25.0);
            let origin = DVec3::new(lo.x + u * (hi.x - lo.x), lo.y + v * (hi.y - lo.y), hi.z + 1.0);
            Ray { origin, direction: DVec3::NEG_Z }
        })
        .collect()
}

/// How many units there are.
#[wasm_bindgen]
pub fn unit_count() -> u32 {
    UNITS.len() as u32
}

/// The name of unit `i`.
#[wasm_bindgen]
pub fn unit_name(i: u32) -> String {
    UNITS.get(i as usize).copied().unwrap_or("").to_string()
}
