//! A scripted painting session: a deterministic sequence of strokes of varied radius, color,
//! hardness and blend mode across a mesh's surface, with undo, redo, optimise and resolution
//! changes between them, reproducible from a seed. The long painting tests, the memory and
//! stamp benchmarks and the wasm units run the same session.
//!
//! Stroke paths are surface points found by casting rays from random directions across the
//! mesh's bounding box (the way a painter sweeps across what the view shows); consecutive
//! points are close enough that the straight path between them stays near the surface.

use glam::DVec3;

use crate::color::LinearRgba;
use crate::error::PaintError;
use crate::resolution::Resolution;
use crate::rng::SplitMix64;

use super::brush::{BlendMode, Brush};
use super::bvh::Ray;
use super::canvas::{Canvas, Edit};

/// One step of a session.
#[derive(Debug, Clone, PartialEq)]
pub enum ScriptStep {
    /// A stroke through surface points `(position, normal)`, with pen pressure 1.
    Stroke {
        /// The brush (radius in world units).
        brush: Brush,
        /// The points the stroke passes through.
        points: Vec<(DVec3, DVec3)>,
    },
    /// Undo the last step.
    Undo,
    /// Redo the last undone step.
    Redo,
    /// Coarsen what a lower resolution reproduces within `max_error`.
    Optimise {
        /// The error bound.
        max_error: f64,
    },
    /// Raise the faces within `radius` of `center` to `resolution` (a resolution change
    /// outside a stroke).
    Refine {
        /// A surface point.
        center: DVec3,
        /// World units.
        radius: f64,
        /// The new resolution.
        resolution: Resolution,
    },
}

/// What a session is made of.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScriptOptions {
    /// Number of strokes.
    pub strokes: usize,
    /// Seed of the generator.
    pub seed: u64,
    /// Smallest and largest brush radius, as fractions of the bounding-box diagonal.
    pub radius: [f64; 2],
    /// Rays cast per stroke path (the points that hit become the stroke's points).
    pub rays_per_stroke: usize,
    /// One stroke in this many is followed by an undo (and, half the time, a redo); 0: never.
    pub undo_every: usize,
    /// One stroke in this many is followed by an optimise; 0: never.
    pub optimise_every: usize,
    /// One stroke in this many is followed by a resolution change; 0: never.
    pub refine_every: usize,
}

impl Default for ScriptOptions {
    fn default() -> Self {
        Self {
            strokes: 100,
            seed: 1,
            radius: [0.004, 0.04],
            rays_per_stroke: 24,
            undo_every: 7,
            optimise_every: 40,
            refine_every: 25,
        }
    }
}

/// The session of `options` on `canvas`'s mesh (picking only: the colors do not matter).
pub fn painting_script(canvas: &Canvas, options: &ScriptOptions) -> Vec<ScriptStep> {
    let mut rng = SplitMix64(options.seed);
    let (lo, hi) = canvas.mesh().bounding_box();
    let center = (lo + hi) * 0.5;
    let diag = lo.distance(hi).max(1e-12);
    let mut steps = Vec::new();
    let every = |n: usize, i: usize| n > 0 && i % n == n - 1;
    for i in 0..options.strokes {
        let [r0, r1] = options.radius;
        // Log-uniform radii: as many small brushes as large ones.
        let radius = diag * r0 * (r1 / r0).powf(rng.unit());
        // A sweep of 10 to 60 radii across what a random view direction sees, one ray about
        // every radius; a few tries until it hits the surface.
        let mut points = Vec::new();
        let mut view = DVec3::Z;
        for _ in 0..8 {
            view = rng.direction();
            let side = view.any_orthonormal_vector();
            let up = view.cross(side);
            let start = center + (side * rng.range(-0.35, 0.35) + up * rng.range(-0.35, 0.35)) * diag;
            let heading = rng.range(0.0, std::f64::consts::TAU);
            let along = (side * heading.cos() + up * heading.sin()) * radius * rng.range(10.0, 60.0);
            let n = options.rays_per_stroke.max(2);
            points = stroke_points(canvas, start, start + along, view, diag, radius, n);
            if !points.is_empty() {
                break;
            }
        }
        let mode = match rng.next_u64() % 10 {
            0 => BlendMode::Erase,
            1 => BlendMode::Multiply,
            2 => BlendMode::Blur,
            3 => BlendMode::Smudge,
            _ => BlendMode::Normal,
        };
        // A third of the normal strokes are opaque (opacity and flow 1): what they cover within
        // their hard core is exactly their color, which tests check.
        let opaque = mode == BlendMode::Normal && rng.unit() < 0.35;
        let brush = Brush {
            radius,
            hardness: rng.range(if opaque { 0.6 } else { 0.3 }, 0.95),
            opacity: if opaque { 1.0 } else { rng.range(0.6, 1.0) },
            flow: if opaque { 1.0 } else { rng.range(0.5, 1.0) },
            color: LinearRgba::new(rng.unit(), rng.unit(), rng.unit(), 1.0),
            mode,
            spacing: rng.range(0.15, 0.35),
            normal_cutoff: Some(0.0),
            pressure_size: false,
            pressure_opacity: false,
        };
        if !points.is_empty() {
            steps.push(ScriptStep::Stroke { brush, points });
        }
        if every(options.undo_every, i) {
            steps.push(ScriptStep::Undo);
            if rng.unit() < 0.5 {
                steps.push(ScriptStep::Redo);
            }
        }
        if every(options.refine_every, i)
            && let Some(hit) = canvas.pick(&Ray { origin: center - rng.direction() * diag * 2.0, direction: view })
        {
            let resolution =
                Resolution::from_log2(u8::try_from(rng.next_u64() % 5).unwrap_or(0) + 1).unwrap_or(Resolution::ONE);
            steps.push(ScriptStep::Refine { center: hit.position, radius: radius * 3.0, resolution });
        }
        if every(options.optimise_every, i) {
            steps.push(ScriptStep::Optimise { max_error: 0.02 });
        }
    }
    steps
}

/// The surface points hit by `n` rays along `view` through the segment `from`–`to`, as one
/// continuous stretch (a painter's pointer moves continuously: a jump of more than four
/// radii, across a silhouette, ends the stroke or starts it again).
fn stroke_points(
    canvas: &Canvas,
    from: DVec3,
    to: DVec3,
    view: DVec3,
    diag: f64,
    radius: f64,
    n: usize,
) -> Vec<(DVec3, DVec3)> {
    let mut points: Vec<(DVec3, DVec3)> = Vec::new();
    for j in 0..n {
        #[expect(clippy::cast_precision_loss, reason = "small counts")]
        let t = j as f64 / (n - 1) as f64;
        let origin = from.lerp(to, t) - view * diag * 2.0;
        let Some(hit) = canvas.pick(&Ray { origin, direction: view }) else { continue };
        if let Some(&(last, _)) = points.last()
            && hit.position.distance(last) > radius * 4.0
        {
            if points.len() >= 2 {
                break;
            }
            points.clear();
        }
        points.push((hit.position, canvas.surface_normal(hit.face, hit.bary)));
    }
    points
}

/// Runs one step on `canvas`; returns the edits it made, in order.
pub fn run_step(canvas: &mut Canvas, step: &ScriptStep) -> Result<Vec<Edit>, PaintError> {
    let mut edits = Vec::new();
    match step {
        ScriptStep::Stroke { brush, points } => {
            edits.push(canvas.begin_stroke(*brush, 0.0)?);
            for &(p, n) in points {
                edits.push(canvas.stroke_to(p, n, 1.0)?);
            }
            edits.push(canvas.end_stroke()?);
        }
        ScriptStep::Undo => edits.extend(canvas.undo()?),
        ScriptStep::Redo => edits.extend(canvas.redo()?),
        ScriptStep::Optimise { max_error } => edits.push(canvas.optimise(*max_error)?),
        ScriptStep::Refine { center, radius, resolution } => {
            let faces = canvas.faces_within(*center, *radius);
            let targets: Vec<(usize, Resolution)> = faces
                .into_iter()
                .map(|f| f as usize)
                .filter(|&f| canvas.colors().face_resolution(f) < *resolution)
                .map(|f| (f, *resolution))
                .collect();
            if !targets.is_empty() {
                edits.push(canvas.set_resolutions(&targets)?);
            }
        }
    }
    Ok(edits)
}
