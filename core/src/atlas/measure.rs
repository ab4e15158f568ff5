//! Measurements of an atlas that tests assert on and reports print: leaks at block borders
//! and seams along shared edges.

use crate::eval::Barycentric;
use crate::mesh::Mesh;

use super::{Atlas, WeightPrecision};

/// Barycentric weights of parameter `t` along local edge `local` (from corner `local`).
fn edge_point(local: u8, t: f64) -> Barycentric {
    let mut w = [0.0; 3];
    w[local as usize] = 1.0 - t;
    w[(local as usize + 1) % 3] = t;
    Barycentric::new(w[0], w[1], w[2]).unwrap_or(Barycentric::CENTROID)
}

/// The centres of `points` equal sections of `[0, 1]`: where both measurements sample an edge.
fn section_centres(points: u32) -> impl Iterator<Item = f64> {
    (0..points).map(move |i| (f64::from(i) + 0.5) / f64::from(points))
}

/// The largest change of the exact sampler at level 0 when points on the axis-aligned edges
/// (legs) of every face are pushed `delta` texels straight out of the face, as interpolated
/// texture coordinates do at triangle borders. `points` points per leg, at the centres of
/// equal sections.
pub fn leg_leak(atlas: &Atlas, delta: f64, points: u32) -> f64 {
    let layout = atlas.layout();
    let mut worst = 0.0f64;
    for f in 0..layout.face_count() {
        let page = layout.blocks()[layout.face(f).block as usize].page;
        let corner = |i: usize| {
            let mut w = [0.0; 3];
            w[i] = 1.0;
            atlas.face_position(f, Barycentric::new(w[0], w[1], w[2]).unwrap_or(Barycentric::CENTROID), 0)
        };
        let [cx, cy] = atlas.face_position(f, Barycentric::CENTROID, 0);
        for local in 0..3u8 {
            let (p, q) = (corner(local as usize), corner((local as usize + 1) % 3));
            #[expect(clippy::float_cmp, reason = "texel coordinates of corners are integers")]
            let push = if p[0] == q[0] {
                [delta * (p[0] - cx).signum(), 0.0]
            } else if p[1] == q[1] {
                [0.0, delta * (p[1] - cy).signum()]
            } else {
                continue; // the diagonal reads only its own block's texels
            };
            for t in section_centres(points) {
                let [x, y] = atlas.face_position(f, edge_point(local, t), 0);
                let on_edge = atlas.sample_bilinear(0, page, x, y, WeightPrecision::Exact);
                let pushed = atlas.sample_bilinear(0, page, x + push[0], y + push[1], WeightPrecision::Exact);
                worst = worst.max(pushed.max_abs_diff(on_edge));
            }
        }
    }
    worst
}

/// For `points` parameters along every edge with two or more faces (the centres of equal
/// sections), the largest difference (over channels and face pairs) between the atlas samples
/// of the faces at `level`.
pub fn seam_differences(atlas: &Atlas, mesh: &Mesh, level: usize, points: u32, precision: WeightPrecision) -> Vec<f64> {
    let mut out = Vec::new();
    for e in 0..mesh.edge_count() {
        let uses = mesh.edge_uses(e);
        if uses.len() < 2 {
            continue;
        }
        for t in section_centres(points) {
            let values: Vec<_> = uses
                .iter()
                .map(|u| {
                    let f = u.face as usize;
                    let lt = if mesh.is_forward(f, u.local_edge) { t } else { 1.0 - t };
                    atlas.sample_face(f, edge_point(u.local_edge, lt), level, precision)
                })
                .collect();
            let worst = values.iter().skip(1).map(|v| v.max_abs_diff(values[0])).fold(0.0, f64::max);
            out.push(worst);
        }
    }
    out
}

/// The `p`-th percentile (0..=100) of `values` by nearest rank; 0 for no values.
pub fn percentile(values: &[f64], p: f64) -> f64 {
    if values.is_empty() {
        return 0.0;
    }
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    #[expect(
        clippy::cast_possible_truncation,
        clippy::cast_sign_loss,
        clippy::cast_precision_loss,
        reason = "an index"
    )]
    let rank = ((p / 100.0) * (v.len() - 1) as f64).round() as usize;
    v[rank.min(v.len() - 1)]
}
