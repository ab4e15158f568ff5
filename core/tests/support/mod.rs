//! Shared helpers of the core's integration tests: test meshes, a seeded RNG, random fills.
#![allow(dead_code, reason = "each test binary uses a different subset")]

use std::sync::Arc;

use meshcolors::rng::SplitMix64;
use meshcolors::{ColorStorage, DVec3, LinearRgba, Mesh, MeshColors, Resolution, SampleKey, procedural};

/// The core's `SplitMix64` seeded from `seed` (mixed with the increment, so that nearby seeds
/// start far apart), so every failure is reproducible from its seed.
pub struct Rng(SplitMix64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Self(SplitMix64(seed ^ 0x9E37_79B9_7F4A_7C15))
    }
    pub fn next_u64(&mut self) -> u64 {
        self.0.next_u64()
    }
    /// Uniform in [0, 1).
    pub fn f64(&mut self) -> f64 {
        self.0.unit()
    }
    pub fn below(&mut self, n: u64) -> u64 {
        self.0.below(n)
    }
    pub fn color(&mut self) -> LinearRgba {
        LinearRgba::new(self.f64(), self.f64(), self.f64(), self.f64())
    }
    /// Random barycentric weights, uniform over the triangle.
    pub fn bary(&mut self) -> meshcolors::Barycentric {
        let (mut u, mut v) = (self.f64(), self.f64());
        if u + v > 1.0 {
            u = 1.0 - u;
            v = 1.0 - v;
        }
        meshcolors::Barycentric::new(1.0 - u - v, u, v).unwrap()
    }
}

/// The Stanford bunny shipped in `assets/meshes/bunny.obj` (see its header for credit).
pub fn bunny() -> Mesh {
    meshcolors::assets::stanford_bunny()
}

/// A random triangle soup over few vertices: many non-manifold and boundary edges.
pub fn soup(rng: &mut Rng, vertices: u32, faces: u32) -> Mesh {
    let positions = (0..vertices).map(|_| DVec3::new(rng.f64(), rng.f64(), rng.f64())).collect();
    let mut f = Vec::new();
    while f.len() < faces as usize {
        let t = [rng.below(u64::from(vertices)), rng.below(u64::from(vertices)), rng.below(u64::from(vertices))];
        if t[0] != t[1] && t[1] != t[2] && t[0] != t[2] {
            f.push(t.map(|x| x as u32));
        }
    }
    Mesh::new(positions, f).unwrap()
}

/// A grid with its vertices jittered in 3D and a random subset of faces removed.
pub fn holey_grid(rng: &mut Rng, n: u32) -> Mesh {
    let g = procedural::grid(n, n, 1.0);
    let positions = g.positions().iter().map(|p| *p + DVec3::new(rng.f64(), rng.f64(), rng.f64()) * 0.3).collect();
    let faces: Vec<[u32; 3]> = g.faces().iter().copied().filter(|_| rng.below(5) != 0).collect();
    let faces = if faces.is_empty() { g.faces().to_vec() } else { faces };
    Mesh::new(positions, faces).unwrap()
}

/// One of several test meshes, chosen by `kind`.
pub fn test_mesh(kind: u32, rng: &mut Rng) -> Mesh {
    match kind % 5 {
        0 => holey_grid(rng, 4),
        1 => procedural::icosphere(1),
        2 => procedural::torus(8, 5, 1.0, 0.4),
        3 => soup(rng, 9, 16),
        _ => bunny(),
    }
}

/// Random per-face resolutions `2^k`, `k <= max_log2`.
pub fn random_resolutions(rng: &mut Rng, mesh: &Mesh, max_log2: u8) -> Vec<Resolution> {
    (0..mesh.face_count()).map(|_| Resolution::from_log2(rng.below(u64::from(max_log2) + 1) as u8).unwrap()).collect()
}

/// Mesh colors with random resolutions and a random color in every stored sample.
pub fn random_colors<S: ColorStorage>(rng: &mut Rng, mesh: Mesh, max_log2: u8) -> MeshColors<S> {
    let res = random_resolutions(rng, &mesh, max_log2);
    let mut colors = MeshColors::<S>::with_resolutions(Arc::new(mesh), res, LinearRgba::ZERO).unwrap();
    let mut keys = Vec::new();
    colors.for_each_key(|k| keys.push(k));
    for k in keys {
        colors.set(k, rng.color()).unwrap();
    }
    colors
}

/// The world position of a stored sample.
pub fn sample_position<S: ColorStorage>(colors: &MeshColors<S>, key: SampleKey) -> DVec3 {
    let mesh = colors.mesh();
    match key {
        SampleKey::Vertex(v) => mesh.positions()[v as usize],
        SampleKey::Edge { edge, index } => {
            let [lo, hi] = mesh.edges()[edge as usize];
            let re = colors.edge_resolution(edge as usize).segments();
            mesh.positions()[lo as usize].lerp(mesh.positions()[hi as usize], f64::from(index) / f64::from(re))
        }
        SampleKey::Face { face, index } => {
            let r = colors.face_resolution(face as usize).segments();
            let mut found = None;
            meshcolors::lattice::for_each_interior(r, |a, b, i| {
                if i == index {
                    found = Some((a, b));
                }
            });
            let (a, b) = found.unwrap();
            let [p0, p1, p2] = mesh.face_positions(face as usize);
            p0 + (p1 - p0) * (f64::from(a) / f64::from(r)) + (p2 - p0) * (f64::from(b) / f64::from(r))
        }
    }
}

/// The barycentric weights of parameter `t` along local edge `local` of a face.
pub fn edge_bary(local: u8, t: f64) -> meshcolors::Barycentric {
    let mut w = [0.0; 3];
    w[local as usize] = 1.0 - t;
    w[(local as usize + 1) % 3] = t;
    meshcolors::Barycentric::new(w[0], w[1], w[2]).unwrap()
}

/// The world position at barycentric weights in a face.
pub fn bary_position(mesh: &Mesh, face: usize, bary: meshcolors::Barycentric) -> DVec3 {
    let [p0, p1, p2] = mesh.face_positions(face);
    let w = bary.weights();
    p0 * w[0] + p1 * w[1] + p2 * w[2]
}

/// Test mesh `kind` with random resolutions and random colors.
pub fn random_test_colors<S: ColorStorage>(rng: &mut Rng, kind: u32, max_log2: u8) -> MeshColors<S> {
    let mesh = test_mesh(kind, rng);
    random_colors(rng, mesh, max_log2)
}

/// The integral of the colors over the surface (area-weighted, f64), taken from the
/// geometry: each face's piecewise-linear field on its lattice, every sub-triangle's area
/// times the mean of its three corners.
pub fn surface_integral<S: ColorStorage>(colors: &MeshColors<S>) -> LinearRgba {
    let mesh = colors.mesh();
    let mut total = LinearRgba::ZERO;
    for f in 0..mesh.face_count() {
        let [p0, p1, p2] = mesh.face_positions(f);
        let r = colors.face_resolution(f).segments();
        let cell = 0.5 * (p1 - p0).cross(p2 - p0).length() / f64::from(r * r);
        let at = |a: u32, b: u32| colors.lattice_value(f, a, b);
        for b in 0..r {
            for a in 0..r - b {
                // The upward cell (a, b), (a+1, b), (a, b+1) and, where it exists, the downward one.
                total += (at(a, b) + at(a + 1, b) + at(a, b + 1)) * (cell / 3.0);
                if a + b + 2 <= r {
                    total += (at(a + 1, b) + at(a + 1, b + 1) + at(a, b + 1)) * (cell / 3.0);
                }
            }
        }
    }
    total
}

/// The surface's area.
pub fn surface_area(mesh: &Mesh) -> f64 {
    (0..mesh.face_count())
        .map(|f| {
            let [p0, p1, p2] = mesh.face_positions(f);
            0.5 * (p1 - p0).cross(p2 - p0).length()
        })
        .sum()
}

/// A high-contrast random color: every channel 0 or 1, alpha 1.
pub fn contrast_color(rng: &mut Rng) -> LinearRgba {
    let mut bit = || if rng.below(2) == 0 { 0.0 } else { 1.0 };
    LinearRgba::new(bit(), bit(), bit(), 1.0)
}

/// One triangle at R = 8, gray 0.5 everywhere but a ridge across the middle of the edge from
/// corner 1 to corner 2: 1 at that edge's midpoint, 0 at the two lattice points just inside
/// it. With the right angle at corner 0 the two extrapolated texels beyond that edge's middle
/// are 1.5 (out of range) while those at its ends are 0.5; with it at corner 1 or 2 every
/// extrapolated texel is 0.5.
pub fn ridge_triangle() -> MeshColors<meshcolors::Rgba16> {
    let mesh = Mesh::new(vec![DVec3::ZERO, DVec3::X, DVec3::Y], vec![[0, 1, 2]]).unwrap();
    let r = Resolution::from_segments(8).unwrap();
    let mut c = MeshColors::<meshcolors::Rgba16>::new(Arc::new(mesh), r, LinearRgba::new(0.5, 0.5, 0.5, 1.0)).unwrap();
    c.set_lattice(0, 4, 4, LinearRgba::new(1.0, 1.0, 1.0, 1.0)).unwrap();
    for (a, b) in [(3, 4), (4, 3)] {
        c.set_lattice(0, a, b, LinearRgba::new(0.0, 0.0, 0.0, 1.0)).unwrap();
    }
    c
}
