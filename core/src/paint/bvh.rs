//! A bounding volume hierarchy over a mesh's triangles, for picking (closest ray hit) and
//! for finding the faces a brush touches (sphere queries).
//!
//! Built once per mesh by median splits along the longest axis of the centroid bounds
//! (`O(n log n)`), in f64; [`Bvh::refit`] updates the bounds when positions move. The ray
//! test is the watertight one of Woop, Benthin and Wald (2013): the edge functions of a
//! shared edge are computed from the same sheared vertices by the same products, so the
//! two faces of an edge see exactly opposite values and a ray through the edge hits at least
//! one of them; zero-area faces (determinant 0) are never hit.

use glam::DVec3;

use crate::eval::Barycentric;
use crate::mesh::Mesh;

/// Triangles per leaf at most.
const LEAF_SIZE: usize = 4;

/// A ray `origin + t * direction`, `t >= 0`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ray {
    /// Start point, world units.
    pub origin: DVec3,
    /// Direction (need not be unit length; `t` is in units of it).
    pub direction: DVec3,
}

/// Where a ray hits the mesh.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hit {
    /// The face hit.
    pub face: u32,
    /// Barycentric weights of the hit point on the face.
    pub bary: Barycentric,
    /// Ray parameter of the hit.
    pub t: f64,
    /// World position of the hit.
    pub position: DVec3,
}

#[derive(Debug, Clone, Copy)]
struct Node {
    lo: DVec3,
    hi: DVec3,
    /// Leaf: first triangle in `order`; inner: index of the left child (right is left + 1).
    start: u32,
    /// Leaf: triangle count (> 0); inner: 0.
    count: u32,
}

/// The hierarchy.
#[derive(Debug, Clone)]
pub struct Bvh {
    nodes: Vec<Node>,
    order: Vec<u32>,
}

fn face_bounds(mesh: &Mesh, f: usize) -> (DVec3, DVec3) {
    let [a, b, c] = mesh.face_positions(f);
    (a.min(b).min(c), a.max(b).max(c))
}

impl Bvh {
    /// Builds the hierarchy of `mesh`'s faces.
    pub fn new(mesh: &Mesh) -> Self {
        #[expect(clippy::cast_possible_truncation, reason = "face count < u32::MAX")]
        let mut order: Vec<u32> = (0..mesh.face_count() as u32).collect();
        let centroids: Vec<DVec3> = (0..mesh.face_count())
            .map(|f| {
                let [a, b, c] = mesh.face_positions(f);
                (a + b + c) / 3.0
            })
            .collect();
        let mut nodes = Vec::with_capacity(2 * mesh.face_count() / LEAF_SIZE + 1);
        nodes.push(Node { lo: DVec3::ZERO, hi: DVec3::ZERO, start: 0, count: 0 });
        // Explicit stack of (node, range) to build without recursion.
        let mut stack = vec![(0usize, 0usize, order.len())];
        while let Some((node, start, end)) = stack.pop() {
            let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
            let (mut clo, mut chi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
            for &f in &order[start..end] {
                let (a, b) = face_bounds(mesh, f as usize);
                lo = lo.min(a);
                hi = hi.max(b);
                clo = clo.min(centroids[f as usize]);
                chi = chi.max(centroids[f as usize]);
            }
            nodes[node].lo = lo;
            nodes[node].hi = hi;
            let extent = chi - clo;
            if end - start <= LEAF_SIZE || extent.max_element() <= 0.0 {
                #[expect(clippy::cast_possible_truncation, reason = "face count < u32::MAX")]
                {
                    nodes[node].start = start as u32;
                    nodes[node].count = (end - start) as u32;
                }
                continue;
            }
            let axis = if extent.x >= extent.y && extent.x >= extent.z {
                0
            } else if extent.y >= extent.z {
                1
            } else {
                2
            };
            let mid = start + (end - start) / 2;
            order[start..end].select_nth_unstable_by(mid - start, |&a, &b| {
                centroids[a as usize][axis].total_cmp(&centroids[b as usize][axis])
            });
            let left = nodes.len();
            nodes.push(Node { lo, hi, start: 0, count: 0 });
            nodes.push(Node { lo, hi, start: 0, count: 0 });
            #[expect(clippy::cast_possible_truncation, reason = "node count < 2 * face count")]
            {
                nodes[node].start = left as u32;
            }
            nodes[node].count = 0;
            stack.push((left, start, mid));
            stack.push((left + 1, mid, end));
        }
        Self { nodes, order }
    }

    /// Recomputes the bounds after the mesh's positions changed (same faces).
    pub fn refit(&mut self, mesh: &Mesh) {
        // Children always come after their parent, so a reverse sweep sees children first.
        for i in (0..self.nodes.len()).rev() {
            let n = self.nodes[i];
            let (lo, hi) = if n.count > 0 {
                self.order[n.start as usize..(n.start + n.count) as usize].iter().fold(
                    (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
                    |(lo, hi), &f| {
                        let (a, b) = face_bounds(mesh, f as usize);
                        (lo.min(a), hi.max(b))
                    },
                )
            } else {
                let (l, r) = (self.nodes[n.start as usize], self.nodes[n.start as usize + 1]);
                (l.lo.min(r.lo), l.hi.max(r.hi))
            };
            self.nodes[i].lo = lo;
            self.nodes[i].hi = hi;
        }
    }

    /// The closest hit of `ray` on `mesh` (which the hierarchy was built for), if any.
    pub fn intersect(&self, mesh: &Mesh, ray: &Ray) -> Option<Hit> {
        if !(ray.origin.is_finite() && ray.direction.is_finite()) || ray.direction == DVec3::ZERO {
            return None;
        }
        let inv = DVec3::ONE / ray.direction;
        let prep = RayPrep::new(ray);
        let mut best: Option<Hit> = None;
        let mut t_max = f64::INFINITY;
        let mut stack = vec![0u32];
        while let Some(i) = stack.pop() {
            let n = self.nodes[i as usize];
            if !slab(n.lo, n.hi, ray.origin, inv, t_max) {
                continue;
            }
            if n.count > 0 {
                for &f in &self.order[n.start as usize..(n.start + n.count) as usize] {
                    if let Some((t, w)) = prep.triangle(mesh.face_positions(f as usize))
                        && (t < t_max || (t == t_max && best.is_some_and(|b| f < b.face)))
                    {
                        t_max = t;
                        let bary = Barycentric::new(w[0], w[1], w[2]).unwrap_or(Barycentric::CENTROID);
                        best = Some(Hit { face: f, bary, t, position: ray.origin + ray.direction * t });
                    }
                }
            } else {
                stack.push(n.start);
                stack.push(n.start + 1);
            }
        }
        best
    }

    /// The closest hit by testing every face (the reference the hierarchy is checked against).
    pub fn intersect_brute_force(mesh: &Mesh, ray: &Ray) -> Option<Hit> {
        if !(ray.origin.is_finite() && ray.direction.is_finite()) || ray.direction == DVec3::ZERO {
            return None;
        }
        let prep = RayPrep::new(ray);
        let mut best: Option<Hit> = None;
        for f in 0..mesh.face_count() {
            if let Some((t, w)) = prep.triangle(mesh.face_positions(f))
                && best.is_none_or(|b| t < b.t)
            {
                let bary = Barycentric::new(w[0], w[1], w[2]).unwrap_or(Barycentric::CENTROID);
                #[expect(clippy::cast_possible_truncation, reason = "face count < u32::MAX")]
                let face = f as u32;
                best = Some(Hit { face, bary, t, position: ray.origin + ray.direction * t });
            }
        }
        best
    }

    /// Calls `visit` with every face of `mesh` whose triangle comes within `radius` of `center`.
    pub fn faces_near(&self, mesh: &Mesh, center: DVec3, radius: f64, mut visit: impl FnMut(u32)) {
        if !(center.is_finite() && radius.is_finite() && radius >= 0.0) {
            return;
        }
        let mut stack = vec![0u32];
        while let Some(i) = stack.pop() {
            let n = self.nodes[i as usize];
            let nearest = center.clamp(n.lo, n.hi);
            if nearest.distance_squared(center) > radius * radius {
                continue;
            }
            if n.count > 0 {
                for &f in &self.order[n.start as usize..(n.start + n.count) as usize] {
                    let [a, b, c] = mesh.face_positions(f as usize);
                    if closest_point_on_triangle(center, a, b, c).distance_squared(center) <= radius * radius {
                        visit(f);
                    }
                }
            } else {
                stack.push(n.start);
                stack.push(n.start + 1);
            }
        }
    }
}

/// Robust slab test (Ize 2013): NaN-free for zero direction components, `t_max` widened by 4ε.
fn slab(lo: DVec3, hi: DVec3, origin: DVec3, inv: DVec3, t_max: f64) -> bool {
    let widen = 1.0 + 4.0 * f64::EPSILON;
    let mut t0 = 0.0f64;
    // Widened so that a box touched at exactly the best hit so far (a tie) is not culled.
    let mut t1 = t_max * widen;
    for axis in 0..3 {
        let (a, b) = ((lo[axis] - origin[axis]) * inv[axis], (hi[axis] - origin[axis]) * inv[axis]);
        // 0 * inf is NaN when the origin lies on a slab plane of a zero direction: then the
        // interval is unbounded along this axis if the origin is inside the slab.
        let (near, far) = if a.is_nan() || b.is_nan() {
            if origin[axis] < lo[axis] || origin[axis] > hi[axis] {
                return false;
            }
            (f64::NEG_INFINITY, f64::INFINITY)
        } else {
            (a.min(b), a.max(b))
        };
        t0 = t0.max(near);
        t1 = t1.min(far * widen);
    }
    t0 <= t1
}

/// The per-ray constants of the watertight test.
struct RayPrep {
    origin: DVec3,
    kx: usize,
    ky: usize,
    kz: usize,
    sx: f64,
    sy: f64,
    sz: f64,
}

impl RayPrep {
    fn new(ray: &Ray) -> Self {
        let d = ray.direction;
        let a = d.abs();
        let kz = if a.x >= a.y && a.x >= a.z {
            0
        } else if a.y >= a.z {
            1
        } else {
            2
        };
        let (mut kx, mut ky) = ((kz + 1) % 3, (kz + 2) % 3);
        if d[kz] < 0.0 {
            std::mem::swap(&mut kx, &mut ky);
        }
        Self { origin: ray.origin, kx, ky, kz, sx: d[kx] / d[kz], sy: d[ky] / d[kz], sz: 1.0 / d[kz] }
    }

    /// `(t, barycentric weights)` of a hit on triangle `p`, both sides, `t >= 0`.
    fn triangle(&self, p: [DVec3; 3]) -> Option<(f64, [f64; 3])> {
        let [a, b, c] = p.map(|v| v - self.origin);
        let (ax, ay) = (a[self.kx] - self.sx * a[self.kz], a[self.ky] - self.sy * a[self.kz]);
        let (bx, by) = (b[self.kx] - self.sx * b[self.kz], b[self.ky] - self.sy * b[self.kz]);
        let (cx, cy) = (c[self.kx] - self.sx * c[self.kz], c[self.ky] - self.sy * c[self.kz]);
        let u = cx * by - cy * bx;
        let v = ax * cy - ay * cx;
        let w = bx * ay - by * ax;
        if (u < 0.0 || v < 0.0 || w < 0.0) && (u > 0.0 || v > 0.0 || w > 0.0) {
            return None;
        }
        let det = u + v + w;
        if det == 0.0 || !det.is_finite() {
            return None;
        }
        let (az, bz, cz) = (self.sz * a[self.kz], self.sz * b[self.kz], self.sz * c[self.kz]);
        let t = (u * az + v * bz + w * cz) / det;
        if t.is_nan() || t < 0.0 || !t.is_finite() {
            return None;
        }
        Some((t, [u / det, v / det, w / det]))
    }
}

/// The point of triangle `abc` closest to `p` (Ericson, Real-Time Collision Detection 5.1.5);
/// degenerate triangles fall back to their closest edge point.
pub fn closest_point_on_triangle(p: DVec3, a: DVec3, b: DVec3, c: DVec3) -> DVec3 {
    let (ab, ac, ap) = (b - a, c - a, p - a);
    let (d1, d2) = (ab.dot(ap), ac.dot(ap));
    if d1 <= 0.0 && d2 <= 0.0 {
        return a;
    }
    let bp = p - b;
    let (d3, d4) = (ab.dot(bp), ac.dot(bp));
    if d3 >= 0.0 && d4 <= d3 {
        return b;
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        let v = d1 / (d1 - d3);
        return a + ab * v;
    }
    let cp = p - c;
    let (d5, d6) = (ab.dot(cp), ac.dot(cp));
    if d6 >= 0.0 && d5 <= d6 {
        return c;
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        let w = d2 / (d2 - d6);
        return a + ac * w;
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return b + (c - b) * w;
    }
    let denom = va + vb + vc;
    if denom == 0.0 || !denom.is_finite() {
        // Degenerate: the closest of the three edges.
        let seg = |p0: DVec3, p1: DVec3| {
            let d = p1 - p0;
            let len2 = d.length_squared();
            let t = if len2 > 0.0 { ((p - p0).dot(d) / len2).clamp(0.0, 1.0) } else { 0.0 };
            p0 + d * t
        };
        let candidates = [seg(a, b), seg(b, c), seg(c, a)];
        return candidates
            .into_iter()
            .min_by(|x, y| x.distance_squared(p).total_cmp(&y.distance_squared(p)))
            .unwrap_or(a);
    }
    let (v, w) = (vb / denom, vc / denom);
    a + ab * v + ac * w
}
