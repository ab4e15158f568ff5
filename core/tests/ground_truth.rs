//! The ground-truth image against what the geometry says: a tilted square whose colors are a
//! linear function of position (so the linear filter is that function everywhere on it),
//! integrated over each pixel's footprint by an independent dense grid of ray–plane
//! intersections; coverage along a silhouette; occlusion and near-plane clipping.

use std::sync::Arc;

use meshcolors::ground_truth::{GroundTruth, PinholeCamera, SurfaceFilter};
use meshcolors::paint::Bvh;
use meshcolors::{AtlasFrame, DVec3, LinearRgba, Mesh, MeshColors, Resolution, Rgba64F, SampleKey};

/// A square of side `2 s` centred at `centre`, spanned by `u` and `v` (unit, orthogonal), as
/// two faces; returns positions and faces appended to the given lists.
fn square(positions: &mut Vec<DVec3>, faces: &mut Vec<[u32; 3]>, centre: DVec3, u: DVec3, v: DVec3, s: f64) {
    let base = u32::try_from(positions.len()).unwrap();
    positions.extend([centre - u * s - v * s, centre + u * s - v * s, centre + u * s + v * s, centre - u * s + v * s]);
    faces.extend([[base, base + 1, base + 2], [base, base + 2, base + 3]]);
}

/// The color field: linear in position, within [0, 1] on the squares used here.
fn field(p: DVec3) -> [f64; 3] {
    [0.5 + 0.3 * p.x, 0.5 - 0.2 * p.y + 0.1 * p.z, 0.25 + 0.1 * p.x + 0.15 * p.y]
}

fn colors_of(mesh: Mesh) -> MeshColors<Rgba64F> {
    let mesh = Arc::new(mesh);
    let r = Resolution::from_log2(2).unwrap();
    let mut colors = MeshColors::<Rgba64F>::new(mesh.clone(), r, LinearRgba::ZERO).unwrap();
    for f in 0..mesh.face_count() {
        let [p0, p1, p2] = mesh.face_positions(f);
        for b in 0..=4u32 {
            for a in 0..=4 - b {
                let p = p0 + (p1 - p0) * (f64::from(a) / 4.0) + (p2 - p0) * (f64::from(b) / 4.0);
                let [r, g, bl] = field(p);
                // Shared edge and vertex samples are set from both faces with the same value.
                let _ = colors.set_lattice(f, a, b, LinearRgba::new(r, g, bl, 1.0));
            }
        }
    }
    colors
}

#[test]
fn a_tilted_linear_square_matches_a_dense_footprint_integral() {
    // The square tilted 50 degrees about the vertical axis: perspective makes the color
    // non-affine in image space, so the pixel mean differs from the centre value.
    let (c, s) = (50f64.to_radians().cos(), 50f64.to_radians().sin());
    let (u, v, normal) = (DVec3::new(c, 0.0, -s), DVec3::Y, DVec3::new(s, 0.0, c));
    let (mut positions, mut faces) = (Vec::new(), Vec::new());
    square(&mut positions, &mut faces, DVec3::ZERO, u, v, 1.0);
    let colors = colors_of(Mesh::new(positions, faces).unwrap());
    let bvh = Bvh::new(colors.mesh());
    let camera = PinholeCamera::new(DVec3::new(0.0, 0.0, 2.0), DVec3::ZERO, DVec3::Y, 60.0, 0.1, [16, 12]).unwrap();
    let background = [0.0, 0.0, 1.0];
    let truth = GroundTruth::new(&colors, &bvh, camera, 16, SurfaceFilter::Linear, background).unwrap();
    let mut interior = 0;
    for y in 0..12 {
        for x in 0..16 {
            let got = truth.pixel(x, y);
            // The reference: a 64 x 64 grid over the pixel, each point's ray met with the
            // square's plane analytically.
            let (mut sum, mut hits) = ([0.0; 3], 0u32);
            for j in 0..64 {
                for i in 0..64 {
                    let ray = camera
                        .ray(f64::from(x) + (f64::from(i) + 0.5) / 64.0, f64::from(y) + (f64::from(j) + 0.5) / 64.0);
                    let t = -ray.origin.dot(normal) / ray.direction.dot(normal);
                    let p = ray.origin + ray.direction * t;
                    let inside = p.dot(u).abs() <= 1.0 && p.dot(v).abs() <= 1.0;
                    let col = if inside {
                        hits += 1;
                        field(p)
                    } else {
                        background
                    };
                    for (s, c) in sum.iter_mut().zip(col) {
                        *s += c / 4096.0;
                    }
                }
            }
            let coverage = f64::from(hits) / 4096.0;
            if coverage == 1.0 {
                interior += 1;
                // Both are quadratures of a smooth function over the pixel (16 x 16 strata
                // against 64 x 64): they agree far below an 8-bit step.
                for (k, (g, w)) in got.rgb.iter().zip(sum).enumerate() {
                    assert!((g - w).abs() < 1e-4, "pixel ({x}, {y}) channel {k}: {g} vs {w}");
                }
                assert_eq!(got.coverage, 1.0);
            } else {
                // On the silhouette: the two coverage estimates differ by at most the strata
                // the edge crosses (16 of 256 per edge, two edges at a corner).
                assert!(
                    (got.coverage - coverage).abs() <= 2.0 * 16.0 / 256.0,
                    "pixel ({x}, {y}): {} vs {coverage}",
                    got.coverage
                );
            }
        }
    }
    assert!(interior > 40, "only {interior} interior pixels");
}

#[test]
fn the_nearest_surface_wins_and_the_near_plane_clips() {
    // A back square at z = 0 and a small front one at z = 1, both facing the camera at z = 3.
    let (mut positions, mut faces) = (Vec::new(), Vec::new());
    square(&mut positions, &mut faces, DVec3::ZERO, DVec3::X, DVec3::Y, 1.0);
    square(&mut positions, &mut faces, DVec3::new(0.0, 0.0, 1.0), DVec3::X, DVec3::Y, 0.2);
    let colors = colors_of(Mesh::new(positions, faces).unwrap());
    let bvh = Bvh::new(colors.mesh());
    for (near, expect_z) in [(0.5, 1.0), (2.5, 0.0)] {
        let camera = PinholeCamera::new(DVec3::new(0.0, 0.0, 3.0), DVec3::ZERO, DVec3::Y, 40.0, near, [9, 9]).unwrap();
        let truth = GroundTruth::new(&colors, &bvh, camera, 4, SurfaceFilter::Linear, [0.0; 3]).unwrap();
        let got = truth.pixel(4, 4);
        // The centre pixel sees the point on the view axis; the field there is linear, so
        // its mean over the (symmetric, small) footprint is within 1e-3 of the centre value.
        let want = field(DVec3::new(0.0, 0.0, expect_z));
        for (k, (g, w)) in got.rgb.iter().zip(want).enumerate() {
            assert!((g - w).abs() < 1e-3, "near {near}: channel {k} {g} vs {w}");
        }
        assert_eq!(got.coverage, 1.0);
    }
}

#[test]
fn out_of_range_rays_are_errors() {
    let (mut positions, mut faces) = (Vec::new(), Vec::new());
    square(&mut positions, &mut faces, DVec3::ZERO, DVec3::X, DVec3::Y, 1.0);
    let colors = colors_of(Mesh::new(positions, faces).unwrap());
    let bvh = Bvh::new(colors.mesh());
    let camera = PinholeCamera::new(DVec3::new(0.0, 0.0, 3.0), DVec3::ZERO, DVec3::Y, 40.0, 0.1, [4, 4]).unwrap();
    assert!(GroundTruth::new(&colors, &bvh, camera, 0, SurfaceFilter::Linear, [0.0; 3]).is_err());
    assert!(GroundTruth::new(&colors, &bvh, camera, 65, SurfaceFilter::Linear, [0.0; 3]).is_err());
    assert!(GroundTruth::new(&colors, &bvh, camera, 4, SurfaceFilter::Linear, [f64::NAN, 0.0, 0.0]).is_err());
    // Frames: one per face, and valid ones.
    let one = [AtlasFrame::default()];
    assert!(GroundTruth::new(&colors, &bvh, camera, 4, SurfaceFilter::AtlasBilinear(&one), [0.0; 3]).is_err());
    let bad = [AtlasFrame { corner: 3, partner: None }; 2];
    assert!(GroundTruth::new(&colors, &bvh, camera, 4, SurfaceFilter::AtlasBilinear(&bad), [0.0; 3]).is_err());
}

#[test]
fn atlas_bilinear_differs_from_linear_by_the_pairs_bilinear_term() {
    // One square of two faces at R = 1, paired along their shared diagonal (0-2): bilinear on
    // the quad's four vertex colors, against linear on each triangle. Colors 1 at vertex 0
    // and 2, 0 at 1 and 3: D = C00 + C11 - C10 - C01 = 2 at the square's centre, where linear
    // gives 1 (on the diagonal) and bilinear 0.5; at a vertex both give the vertex's color.
    let (mut positions, mut faces) = (Vec::new(), Vec::new());
    square(&mut positions, &mut faces, DVec3::ZERO, DVec3::X, DVec3::Y, 1.0);
    let mesh = Arc::new(Mesh::new(positions, faces).unwrap());
    let mut colors = MeshColors::<Rgba64F>::new(mesh, Resolution::ONE, LinearRgba::ZERO).unwrap();
    for (v, c) in [(0u32, 1.0), (1, 0.0), (2, 1.0), (3, 0.0)] {
        colors.set(SampleKey::Vertex(v), LinearRgba::new(c, c, c, 1.0)).unwrap();
    }
    let bvh = Bvh::new(colors.mesh());
    // Face 0 = (0, 1, 2): the diagonal 2-0 is its local edge 2, opposite corner 1; face 1 =
    // (0, 2, 3): the diagonal 0-2 is its local edge 0, opposite corner 2.
    let frames = [AtlasFrame { corner: 1, partner: Some(1) }, AtlasFrame { corner: 2, partner: Some(0) }];
    let camera = PinholeCamera::new(DVec3::new(0.0, 0.0, 3.0), DVec3::ZERO, DVec3::Y, 60.0, 0.1, [33, 33]).unwrap();
    let linear = GroundTruth::new(&colors, &bvh, camera, 8, SurfaceFilter::Linear, [0.0; 3]).unwrap();
    let bilinear = GroundTruth::new(&colors, &bvh, camera, 8, SurfaceFilter::AtlasBilinear(&frames), [0.0; 3]).unwrap();
    let (l, b) = (linear.pixel(16, 16).rgb[0], bilinear.pixel(16, 16).rgb[0]);
    // The centre pixel's footprint is 0.07 world units wide: both fields vary by < 0.07 there.
    assert!((l - 1.0).abs() < 0.05, "linear {l}");
    assert!((b - 0.5).abs() < 0.05, "bilinear {b}");
}
