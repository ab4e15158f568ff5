//! [`Canvas`]: the painting engine. Owns the mesh colors with their mip chain, the picking
//! hierarchy, the history and (optionally) the atlas, and turns brush input into edits that
//! report exactly what changed.

use std::collections::HashMap;

use glam::DVec3;

use crate::atlas::{Atlas, AtlasUpdate, LayoutOptions, TexelFormat, TexelStore};
use crate::color::{ColorStorage, LinearRgba, Rgba16};
use crate::colors::{LatticeRef, MeshColors, SampleKey};
use crate::error::PaintError;
use crate::eval::{Barycentric, Filter};
use crate::mesh::Mesh;
use crate::mip::{MipChain, faces_seeing, faces_seeing_resolution_change};
use crate::resample::ResolutionReport;
use crate::resolution::Resolution;

use super::brush::{BlendMode, Brush};
use super::bvh::{Bvh, Hit, Ray};
use super::history::{History, Snapshot};

mod optimise;
pub use optimise::OptimiseProgress;

/// Mirror planes through a centre point.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Symmetry {
    /// Mirror across the plane `x = center.x`.
    pub x: bool,
    /// Mirror across the plane `y = center.y`.
    pub y: bool,
    /// Mirror across the plane `z = center.z`.
    pub z: bool,
    /// A point on every mirror plane (world units).
    pub center: DVec3,
}

impl Symmetry {
    /// The point and its mirror images (1, 2, 4 or 8 points), with mirrored normals.
    pub fn images(&self, p: DVec3, n: DVec3) -> Vec<(DVec3, DVec3)> {
        let mut out = vec![(p, n)];
        for (axis, on) in [(0, self.x), (1, self.y), (2, self.z)] {
            if on {
                let mirrored: Vec<(DVec3, DVec3)> = out
                    .iter()
                    .map(|&(q, m)| {
                        let (mut q2, mut m2) = (q, m);
                        q2[axis] = 2.0 * self.center[axis] - q[axis];
                        m2[axis] = -m[axis];
                        (q2, m2)
                    })
                    .collect();
                out.extend(mirrored);
            }
        }
        out
    }
}

/// What a fill covers.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FillTarget {
    /// One face (with its edges and vertices).
    Face(u32),
    /// The samples connected to the point `bary` of `face` whose colors are within
    /// `tolerance` (largest channel difference, linear) of the color there: a flood over the
    /// samples across faces ([`super::fill_region`]).
    Region {
        /// The seed face.
        face: u32,
        /// The seed point in it.
        bary: Barycentric,
        /// Largest channel difference from the seed's color.
        tolerance: f64,
    },
    /// Every face.
    Mesh,
}

/// One stamp as it was applied.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StampRecord {
    /// Centre (world units).
    pub center: DVec3,
    /// The surface normal the brush compared sample normals with.
    pub normal: DVec3,
    /// Radius (world units), after pen pressure.
    pub radius: f64,
}

/// What an operation changed, for the renderer.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Edit {
    /// Faces whose colors changed (sorted), at level 0.
    pub faces: Vec<u32>,
    /// The atlas's dirty rectangles, when the atlas was updated in place.
    pub atlas: Option<AtlasUpdate>,
    /// True when the atlas was laid out again: upload it whole and rebuild the vertices.
    pub relayout: bool,
    /// Faces whose atlas coordinates changed (their vertices need rewriting); after a
    /// relayout, every face.
    pub moved: Vec<u32>,
    /// The resolution changes made, if any.
    pub resolution: Option<ResolutionReport>,
    /// The stamps applied (every mirror image), in order.
    pub stamps: Vec<StampRecord>,
    /// Something the painter should know, such as a refinement the atlas had no room for
    /// (the stamp then painted at the resolution the faces had).
    pub warning: Option<String>,
}

impl Edit {
    fn merge(&mut self, other: Self) {
        self.stamps.extend(other.stamps);
        if other.warning.is_some() {
            self.warning = other.warning;
        }
        self.faces.extend(other.faces);
        self.faces.sort_unstable();
        self.faces.dedup();
        self.relayout |= other.relayout;
        self.moved.extend(other.moved);
        self.moved.sort_unstable();
        self.moved.dedup();
        if let Some(u) = other.atlas {
            self.atlas.get_or_insert_with(AtlasUpdate::default).append(u);
        }
        if let Some(r) = other.resolution {
            // The first report is taken as it is (adding it to a copy of itself counted every
            // face twice); later ones add their counts and end at their sample count.
            match &mut self.resolution {
                None => self.resolution = Some(r),
                Some(mine) => {
                    mine.faces_changed += r.faces_changed;
                    mine.edges_changed += r.edges_changed;
                    mine.samples_after = r.samples_after;
                }
            }
        }
    }
}

/// Bytes a canvas holds, by part, as allocated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct CanvasMemory {
    /// Level 0: the document's samples, resolutions and offsets.
    pub samples: u64,
    /// Levels 1 and up of the mip chain.
    pub mip_chain: u64,
    /// The CPU atlas's texel data (all levels).
    pub atlas: u64,
    /// Undo and redo steps.
    pub history: u64,
}

impl CanvasMemory {
    /// The sum of the parts.
    pub fn total(&self) -> u64 {
        self.samples + self.mip_chain + self.atlas + self.history
    }
}

/// Options of a canvas.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CanvasSettings {
    /// The color erasing paints back to.
    pub base_color: LinearRgba,
    /// Refine faces under the brush up to this resolution before painting; `None` keeps
    /// resolutions as they are.
    pub adaptive_cap: Option<Resolution>,
    /// Mirror painting.
    pub symmetry: Symmetry,
    /// How many times more texels than its blocks need the atlas may hold before its blocks
    /// are repacked between steps (resolution changes leave blocks free; the memory benchmark
    /// shows the effect).
    pub max_atlas_waste: f64,
}

impl Default for CanvasSettings {
    fn default() -> Self {
        Self {
            base_color: LinearRgba::new(1.0, 1.0, 1.0, 1.0),
            adaptive_cap: Some(Resolution::from_log2(6).unwrap_or(Resolution::MAX)),
            symmetry: Symmetry::default(),
            max_atlas_waste: 1.25,
        }
    }
}

/// State of the stroke in progress.
#[derive(Debug)]
struct StrokeState {
    brush: Brush,
    /// Per sample touched by this stroke: its value before the stroke and the coverage so far.
    touched: HashMap<SampleKey, (Rgba16, f64)>,
    before: Snapshot,
    last: Option<DVec3>,
    /// Distance walked since the last stamp.
    carry: f64,
    /// What the smudge brush carries, per symmetry image.
    smudge: Vec<Option<SmudgePatch>>,
    stabilized: Option<DVec3>,
    stabilizer: f64,
}

/// One sample under a stamp.
#[derive(Debug, Clone, Copy)]
struct Under {
    key: SampleKey,
    position: DVec3,
    strength: f64,
}

/// What one refining stamp changed, to take it back when the atlas has no room for it.
#[derive(Debug, Default)]
struct StampUndo {
    /// The base's elements before the stamp.
    before: Snapshot,
    /// The stroke's per-sample state before the stamp, in the order it was changed.
    touched: Vec<(SampleKey, Option<(Rgba16, f64)>)>,
    /// The faces the stamp refined.
    refined: Vec<u32>,
}

/// The painting engine.
#[derive(Debug)]
pub struct Canvas {
    chain: MipChain<Rgba16>,
    bvh: Bvh,
    normals: Vec<DVec3>,
    atlas: Option<(Atlas, LayoutOptions, TexelFormat)>,
    history: History,
    stroke: Option<StrokeState>,
    /// An optimisation under way ([`Canvas::begin_optimise`]).
    optimising: Option<Box<optimise::Optimisation>>,
    /// Options (base color, adaptive resolution, symmetry).
    pub settings: CanvasSettings,
}

impl Canvas {
    /// A canvas over `colors`; builds the mip chain and the picking hierarchy.
    pub fn new(colors: MeshColors<Rgba16>) -> Result<Self, PaintError> {
        let mesh = colors.mesh().clone();
        let bvh = Bvh::new(&mesh);
        let normals = mesh.vertex_normals();
        let settings = CanvasSettings::default();
        Ok(Self {
            chain: MipChain::new(colors)?,
            bvh,
            normals,
            atlas: None,
            history: History::default(),
            stroke: None,
            optimising: None,
            settings,
        })
    }

    /// Builds the atlas, which every later edit keeps up to date, with its texels kept on the
    /// CPU ([`TexelStore::Kept`]).
    pub fn enable_atlas(&mut self, options: LayoutOptions, format: TexelFormat) -> Result<&Atlas, PaintError> {
        self.enable_atlas_with(options, format, TexelStore::Kept)
    }

    /// Builds the atlas with its texels kept as `store` says: a renderer that holds them on
    /// the GPU wants [`TexelStore::Streamed`] (each edit then carries the texels it rewrote).
    pub fn enable_atlas_with(
        &mut self,
        options: LayoutOptions,
        format: TexelFormat,
        store: TexelStore,
    ) -> Result<&Atlas, PaintError> {
        let atlas = match store {
            TexelStore::Kept => Atlas::build(&self.chain, options, format)?,
            TexelStore::Streamed => Atlas::build_streamed(&self.chain, options, format)?,
        };
        self.atlas = Some((atlas, options, format));
        Ok(&self.atlas.as_ref().expect("just set").0)
    }

    /// The atlas, if enabled.
    pub fn atlas(&self) -> Option<&Atlas> {
        self.atlas.as_ref().map(|a| &a.0)
    }

    /// The mesh colors (level 0).
    pub fn colors(&self) -> &MeshColors<Rgba16> {
        self.chain.base()
    }

    /// The mip chain.
    pub fn chain(&self) -> &MipChain<Rgba16> {
        &self.chain
    }

    /// The mesh.
    pub fn mesh(&self) -> &std::sync::Arc<Mesh> {
        self.chain.base().mesh()
    }

    /// What the canvas holds in memory, by part.
    pub fn memory(&self) -> CanvasMemory {
        CanvasMemory {
            samples: self.chain.base().heap_bytes(),
            mip_chain: self.chain.coarse_heap_bytes(),
            atlas: self.atlas.as_ref().map_or(0, |(a, _, _)| a.allocated_bytes()),
            history: self.history.bytes(),
        }
    }

    /// The history.
    pub fn history(&self) -> &History {
        &self.history
    }

    /// Replaces the history (to set another memory cap).
    pub fn set_history(&mut self, history: History) {
        self.history = history;
    }

    /// The closest hit of a ray.
    pub fn pick(&self, ray: &Ray) -> Option<Hit> {
        self.bvh.intersect(self.mesh(), ray)
    }

    /// The smooth surface normal at a hit.
    pub fn surface_normal(&self, face: u32, bary: Barycentric) -> DVec3 {
        let w = bary.weights();
        let f = self.mesh().faces()[face as usize];
        let n = self.normals[f[0] as usize] * w[0]
            + self.normals[f[1] as usize] * w[1]
            + self.normals[f[2] as usize] * w[2];
        n.try_normalize().unwrap_or(DVec3::Z)
    }

    /// The color shown at a picked point: atlas bilinear in the atlas's frame when the atlas
    /// is enabled, else linear.
    pub fn eyedropper(&self, face: u32, bary: Barycentric) -> Result<LinearRgba, PaintError> {
        let filter = self
            .atlas
            .as_ref()
            .map_or(Filter::Linear, |(a, _, _)| Filter::AtlasBilinear(a.layout().face(face as usize).frame));
        Ok(self.chain.base().eval(face as usize, bary, filter)?)
    }

    /// Starts a stroke (ending an unfinished one first). `stabilizer` is the lazy-mouse
    /// string length in world units (0: off); a negative or non-finite one is an error.
    pub fn begin_stroke(&mut self, brush: Brush, stabilizer: f64) -> Result<Edit, PaintError> {
        self.check_not_optimising()?;
        brush.validate()?;
        if !(stabilizer.is_finite() && stabilizer >= 0.0) {
            return Err(PaintError::InvalidInput("the stabilizer must be a finite length of at least 0"));
        }
        let previous = self.end_stroke()?;
        self.stroke = Some(StrokeState {
            brush,
            touched: HashMap::new(),
            before: Snapshot::default(),
            last: None,
            carry: 0.0,
            smudge: Vec::new(),
            stabilized: None,
            stabilizer,
        });
        Ok(previous)
    }

    /// Moves the stroke to `position` on the surface (normal `normal`, pen `pressure` in
    /// [0, 1]), placing stamps every `spacing * radius` along the way.
    pub fn stroke_to(&mut self, position: DVec3, normal: DVec3, pressure: f64) -> Result<Edit, PaintError> {
        if !(position.is_finite() && normal.is_finite()) {
            return Err(PaintError::InvalidInput("a non-finite stroke position or normal"));
        }
        if !pressure.is_finite() {
            return Err(PaintError::InvalidInput("a non-finite pen pressure"));
        }
        let pressure = pressure.clamp(0.0, 1.0);
        let mut st = self.stroke.take().ok_or(PaintError::NoStroke)?;
        // Lazy mouse: the brush follows the pointer on a string of length `stabilizer`.
        let target = match st.stabilized {
            None => position,
            Some(b) => {
                let d = position.distance(b);
                if d > st.stabilizer { b + (position - b) * (1.0 - st.stabilizer / d) } else { b }
            }
        };
        st.stabilized = Some(target);
        let result = self.walk(&mut st, target, normal, pressure);
        self.stroke = Some(st);
        result
    }

    fn walk(&mut self, st: &mut StrokeState, target: DVec3, normal: DVec3, pressure: f64) -> Result<Edit, PaintError> {
        let radius = st.brush.radius * if st.brush.pressure_size { pressure.max(1e-3) } else { 1.0 };
        let step = (st.brush.spacing * radius).max(1e-12);
        let mut edit = Edit::default();
        let Some(from) = st.last else {
            st.last = Some(target);
            edit.merge(self.apply_stamp(st, target, normal, pressure)?);
            return Ok(edit);
        };
        let total = from.distance(target);
        let mut walked = 0.0;
        // Stamps at every `step` of distance since the last stamp.
        while total - walked >= step - st.carry {
            let advance = step - st.carry;
            walked += advance;
            st.carry = 0.0;
            let p = from.lerp(target, walked / total);
            edit.merge(self.apply_stamp(st, p, normal, pressure)?);
        }
        st.carry += total - walked;
        st.last = Some(target);
        Ok(edit)
    }

    /// Finishes the stroke: records it in the history. Returns what its last stamps changed
    /// (nothing new: every stamp already reported its edit).
    pub fn end_stroke(&mut self) -> Result<Edit, PaintError> {
        if let Some(st) = self.stroke.take() {
            self.history.push("stroke", st.before);
            return Ok(self.compact_atlas());
        }
        Ok(Edit::default())
    }

    /// Repacks the atlas's blocks ([`Atlas::compact`]) when resolution changes left it more
    /// than [`CanvasSettings::max_atlas_waste`] times larger than they need (a relayout:
    /// every face moves, keeping its partner). Called between steps, never within a stroke.
    fn compact_atlas(&mut self) -> Edit {
        let max_waste = self.settings.max_atlas_waste;
        let Some((atlas, _, _)) = &mut self.atlas else { return Edit::default() };
        match atlas.compact(&self.chain, max_waste) {
            Ok(true) => {
                #[expect(clippy::cast_possible_truncation, reason = "face count < u32::MAX")]
                let all: Vec<u32> = (0..self.chain.base().mesh().face_count() as u32).collect();
                Edit { relayout: true, moved: all, ..Edit::default() }
            }
            Ok(false) => Edit::default(),
            Err(e) => Edit { warning: Some(format!("the atlas could not be compacted ({e})")), ..Edit::default() },
        }
    }

    /// `edit` and, when the atlas was compacted after it, the relayout.
    fn with_compaction(&mut self, mut edit: Edit) -> Edit {
        let compaction = self.compact_atlas();
        if compaction.relayout || compaction.warning.is_some() {
            edit.merge(compaction);
        }
        edit
    }

    /// One stamp at `center` within the current stroke (also how a click paints).
    pub fn stamp(&mut self, center: DVec3, normal: DVec3, pressure: f64) -> Result<Edit, PaintError> {
        self.check_not_optimising()?;
        if !(center.is_finite() && normal.is_finite()) {
            return Err(PaintError::InvalidInput("a non-finite stamp position or normal"));
        }
        if !pressure.is_finite() {
            return Err(PaintError::InvalidInput("a non-finite pen pressure"));
        }
        let pressure = pressure.clamp(0.0, 1.0);
        let mut st = self.stroke.take().ok_or(PaintError::NoStroke)?;
        let result = self.apply_stamp(&mut st, center, normal, pressure);
        self.stroke = Some(st);
        result
    }

    /// The samples of `faces` within `radius` of `center` (deduplicated), with strength.
    fn samples_under(&self, faces: &[u32], center: DVec3, normal: DVec3, radius: f64, brush: &Brush) -> Vec<Under> {
        let colors = self.chain.base();
        let mesh = colors.mesh();
        let mut out: Vec<Under> = Vec::new();
        for &f in faces {
            let fu = f as usize;
            let r = colors.face_resolution(fu).segments();
            let [p0, p1, p2] = mesh.face_positions(fu);
            let fv = mesh.faces()[fu];
            let rf = f64::from(r);
            for b in 0..=r {
                for a in 0..=r - b {
                    let Ok(LatticeRef::Stored(key)) = colors.lattice_ref(fu, a, b) else { continue };
                    let (wa, wb) = (f64::from(a) / rf, f64::from(b) / rf);
                    let position = p0 + (p1 - p0) * wa + (p2 - p0) * wb;
                    let d = position.distance(center);
                    if d > radius {
                        continue;
                    }
                    if let Some(cutoff) = brush.normal_cutoff {
                        let n = self.normals[fv[0] as usize] * (1.0 - wa - wb)
                            + self.normals[fv[1] as usize] * wa
                            + self.normals[fv[2] as usize] * wb;
                        if n.try_normalize().unwrap_or(normal).dot(normal.try_normalize().unwrap_or(DVec3::Z)) < cutoff
                        {
                            continue;
                        }
                    }
                    out.push(Under { key, position, strength: brush.falloff(d, radius) });
                }
            }
        }
        out.sort_unstable_by_key(|u| u.key);
        out.dedup_by_key(|u| u.key);
        out
    }

    /// The faces with a point within `radius` of `center`, sorted.
    pub fn faces_within(&self, center: DVec3, radius: f64) -> Vec<u32> {
        self.faces_near(center, radius)
    }

    fn faces_near(&self, center: DVec3, radius: f64) -> Vec<u32> {
        let mut faces = Vec::new();
        self.bvh.faces_near(self.mesh(), center, radius, |f| faces.push(f));
        faces.sort_unstable();
        faces
    }

    /// Raises faces under a stamp whose sample spacing is coarser than the brush needs.
    fn refine_for(
        &mut self,
        st: &mut StrokeState,
        faces: &[u32],
        radius: f64,
        mut undo: Option<&mut StampUndo>,
    ) -> Result<Option<(ResolutionReport, Vec<u32>)>, PaintError> {
        let Some(cap) = self.settings.adaptive_cap else { return Ok(None) };
        let needed = st.brush.needed_spacing(radius);
        let mesh = self.mesh().clone();
        let colors = self.chain.base();
        let targets: Vec<(usize, Resolution)> = faces
            .iter()
            .filter_map(|&f| {
                let longest = mesh.longest_edge(f as usize);
                let want = Resolution::at_least(longest / needed).min(cap);
                (want > colors.face_resolution(f as usize)).then_some((f as usize, want))
            })
            .collect();
        if targets.is_empty() {
            return Ok(None);
        }
        for &(f, _) in &targets {
            #[expect(clippy::cast_possible_truncation, reason = "face index")]
            st.before.record_face_with_boundary(self.chain.base(), f as u32);
            if let Some(u) = undo.as_deref_mut() {
                #[expect(clippy::cast_possible_truncation, reason = "face index")]
                u.before.record_face_with_boundary(self.chain.base(), f as u32);
            }
        }
        let report = self.chain.base_mut().set_resolutions(&targets)?;
        #[expect(clippy::cast_possible_truncation, reason = "face index")]
        let changed = targets.iter().map(|&(f, _)| f as u32).collect();
        Ok(Some((report, changed)))
    }

    /// One stamp. A stamp that refines faces records what it changes: when the atlas has no
    /// room for the refined faces (its texture limits), the stamp is taken back and painted
    /// again at the resolution the faces had, with a warning, so that painting goes on and
    /// the atlas always matches the samples.
    fn apply_stamp(
        &mut self,
        st: &mut StrokeState,
        center: DVec3,
        normal: DVec3,
        pressure: f64,
    ) -> Result<Edit, PaintError> {
        let refining = self.settings.adaptive_cap.is_some();
        let mut undo = refining.then(StampUndo::default);
        let smudge_before = st.smudge.clone();
        match self.paint_stamp(st, center, normal, pressure, refining, undo.as_mut()) {
            Err(PaintError::Atlas(e)) if undo.as_ref().is_some_and(|u| !u.refined.is_empty()) => {
                let undo = undo.expect("checked");
                for (key, entry) in undo.touched.into_iter().rev() {
                    match entry {
                        Some(e) => st.touched.insert(key, e),
                        None => st.touched.remove(&key),
                    };
                }
                st.smudge = smudge_before;
                let (_, mut faces) = undo.before.restore(self.chain.base_mut())?;
                faces.extend(&undo.refined);
                faces.sort_unstable();
                faces.dedup();
                // What went back to the GPU too, then the stamp painted at the resolution it has.
                let mut edit = self.refresh(faces, Some(ResolutionReport::default()), &undo.refined)?;
                edit.resolution = None;
                edit.merge(self.paint_stamp(st, center, normal, pressure, false, None)?);
                edit.warning =
                    Some(format!("no room in the atlas to refine here ({e}): painted at the current resolution"));
                Ok(edit)
            }
            result => result,
        }
    }

    fn paint_stamp(
        &mut self,
        st: &mut StrokeState,
        center: DVec3,
        normal: DVec3,
        pressure: f64,
        refining: bool,
        mut undo: Option<&mut StampUndo>,
    ) -> Result<Edit, PaintError> {
        let brush = st.brush;
        let radius = brush.radius * if brush.pressure_size { pressure.max(1e-3) } else { 1.0 };
        let alpha = if brush.pressure_opacity { pressure } else { 1.0 };
        let mut changed: Vec<SampleKey> = Vec::new();
        let mut structure = None::<ResolutionReport>;
        let mut refined: Vec<u32> = Vec::new();
        for (image, (c, n)) in self.settings.symmetry.images(center, normal).into_iter().enumerate() {
            let faces = self.faces_near(c, radius);
            if refining && let Some((report, faces)) = self.refine_for(st, &faces, radius, undo.as_deref_mut())? {
                structure = Some(match structure {
                    None => report,
                    Some(mut total) => {
                        total.faces_changed += report.faces_changed;
                        total.edges_changed += report.edges_changed;
                        total.samples_after = report.samples_after;
                        total
                    }
                });
                refined.extend(faces);
            }
            let under = self.samples_under(&faces, c, n, radius, &brush);
            let updates = match brush.mode {
                BlendMode::Normal | BlendMode::Multiply | BlendMode::Erase => {
                    self.blend_updates(st, &under, alpha, undo.as_deref_mut())?
                }
                BlendMode::Blur => self.blur_updates(&brush, &under, c, n, radius, alpha)?,
                BlendMode::Smudge => self.smudge_updates(st, image, &under, c, radius, alpha)?,
            };
            for (key, value) in updates {
                st.before.record_key(self.chain.base(), key);
                if let Some(u) = undo.as_deref_mut() {
                    u.before.record_key(self.chain.base(), key);
                }
                self.chain.base_mut().set(key, value)?;
                changed.push(key);
            }
        }
        if let Some(u) = undo {
            u.refined.clone_from(&refined);
        }
        let mut edit = self.finish(&changed, structure, &refined)?;
        edit.stamps = self
            .settings
            .symmetry
            .images(center, normal)
            .into_iter()
            .map(|(center, normal)| StampRecord { center, normal, radius })
            .collect();
        Ok(edit)
    }

    /// New values of the samples `under` a normal, multiply or erase stamp: each keeps its
    /// value from before the stroke and a coverage that the stamp raises by its flow.
    fn blend_updates(
        &self,
        st: &mut StrokeState,
        under: &[Under],
        alpha: f64,
        mut undo: Option<&mut StampUndo>,
    ) -> Result<Vec<(SampleKey, LinearRgba)>, PaintError> {
        let brush = st.brush;
        let mut out = Vec::with_capacity(under.len());
        for u in under {
            let a = brush.flow * u.strength * alpha;
            if a <= 0.0 {
                continue;
            }
            if let Some(undo) = undo.as_deref_mut() {
                undo.touched.push((u.key, st.touched.get(&u.key).copied()));
            }
            let current = self.chain.base().get(u.key)?;
            let entry = st.touched.entry(u.key).or_insert((Rgba16::from_linear(current), 0.0));
            entry.1 += (1.0 - entry.1) * a;
            let (orig, coverage) = (entry.0.to_linear(), entry.1);
            let k = brush.opacity * coverage;
            let value = match brush.mode {
                BlendMode::Normal => orig.lerp(brush.color, k),
                BlendMode::Multiply => {
                    let m = LinearRgba::new(1.0, 1.0, 1.0, 1.0).lerp(brush.color, k);
                    LinearRgba([orig.0[0] * m.0[0], orig.0[1] * m.0[1], orig.0[2] * m.0[2], orig.0[3] * m.0[3]])
                }
                _ => orig.lerp(self.settings.base_color, k),
            };
            out.push((u.key, value));
        }
        Ok(out)
    }

    /// New values of the samples `under` a blur stamp at `c`: each moves towards the mean of
    /// the samples within a quarter of the radius.
    fn blur_updates(
        &self,
        brush: &Brush,
        under: &[Under],
        c: DVec3,
        n: DVec3,
        radius: f64,
        alpha: f64,
    ) -> Result<Vec<(SampleKey, LinearRgba)>, PaintError> {
        let wide = self.samples_under(
            &self.faces_near(c, radius * 1.25),
            c,
            n,
            radius * 1.25,
            &Brush { normal_cutoff: brush.normal_cutoff, ..*brush },
        );
        let reach = radius / 4.0;
        let grid = SpatialHash::new(&wide, reach);
        let colors = self.chain.base();
        let mut updates = Vec::with_capacity(under.len());
        for u in under {
            let a = brush.flow * u.strength * alpha;
            if a <= 0.0 {
                continue;
            }
            let (mut sum, mut count) = (LinearRgba::ZERO, 0.0);
            grid.for_each_near(u.position, reach, |i| {
                sum += colors.get(wide[i].key).unwrap_or(LinearRgba::ZERO);
                count += 1.0;
            });
            if count > 1.0 {
                let current = colors.get(u.key)?;
                updates.push((u.key, current.lerp(sum * (1.0 / count), a)));
            }
        }
        Ok(updates)
    }

    /// New values of the samples `under` a smudge stamp at `c`: the brush carries a picture
    /// of the surface (the samples under the last stamp, at their offsets from its centre),
    /// and each sample moves towards the carried color at its own offset from this centre:
    /// the surface is dragged along the stroke, an edge stays an edge. The carried picture
    /// then picks up [`SMUDGE_PICKUP`] of what is under the brush now. (It used to carry one
    /// color, the mean under the brush, which every sample moved towards: a smudge along an
    /// edge washed both sides out to their mean.)
    fn smudge_updates(
        &self,
        st: &mut StrokeState,
        image: usize,
        under: &[Under],
        c: DVec3,
        radius: f64,
        alpha: f64,
    ) -> Result<Vec<(SampleKey, LinearRgba)>, PaintError> {
        let brush = st.brush;
        let colors = self.chain.base();
        if st.smudge.len() <= image {
            st.smudge.resize(image + 1, None);
        }
        let carried = st.smudge[image].take();
        let mut updates = Vec::new();
        let mut picture = Vec::with_capacity(under.len());
        for u in under {
            let current = colors.get(u.key)?;
            let offset = u.position - c;
            let Some(from) = carried.as_ref().and_then(|p| p.at(offset)) else {
                picture.push((offset, current));
                continue;
            };
            let a = brush.flow * u.strength * alpha;
            let after = if a > 0.0 {
                let v = current.lerp(from, a.min(1.0));
                updates.push((u.key, v));
                v
            } else {
                current
            };
            picture.push((offset, from.lerp(after, SMUDGE_PICKUP)));
        }
        st.smudge[image] = (!picture.is_empty()).then(|| SmudgePatch::new(picture, radius));
        Ok(updates)
    }

    /// Refreshes the mip chain and the atlas after base samples `changed` (and possibly the
    /// resolutions of `refined` faces) changed.
    fn finish(
        &mut self,
        changed: &[SampleKey],
        resolution: Option<ResolutionReport>,
        refined: &[u32],
    ) -> Result<Edit, PaintError> {
        let (mut vs, mut es, mut fs) = (Vec::new(), Vec::new(), Vec::new());
        for &k in changed {
            match k {
                SampleKey::Vertex(v) => vs.push(v),
                SampleKey::Edge { edge, .. } => es.push(edge),
                SampleKey::Face { face, .. } => fs.push(face),
            }
        }
        vs.sort_unstable();
        vs.dedup();
        es.sort_unstable();
        es.dedup();
        fs.extend(refined);
        fs.sort_unstable();
        fs.dedup();
        let mesh = self.mesh().clone();
        es.extend(refined.iter().flat_map(|&f| mesh.face_edges(f as usize)));
        es.sort_unstable();
        es.dedup();
        let faces = faces_seeing(&mesh, &vs, &es, &fs);
        self.refresh(faces, resolution, refined)
    }

    /// Brings the mip chain and the atlas up to date: `faces` see changed samples (and
    /// include every face of `changed`, whose resolution changed).
    fn refresh(
        &mut self,
        faces: Vec<u32>,
        resolution: Option<ResolutionReport>,
        changed: &[u32],
    ) -> Result<Edit, PaintError> {
        if faces.is_empty() {
            return Ok(Edit::default());
        }
        let levels_before = self.chain.level_count();
        let per_level = self.chain.update(&faces)?;
        let mut edit = Edit { faces, resolution, ..Edit::default() };
        if let Some((atlas, _, _)) = &mut self.atlas {
            if resolution.is_some() || levels_before != self.chain.level_count() {
                let s = atlas.update_structure(&self.chain, changed, &per_level)?;
                edit.relayout = s.relayout;
                edit.moved = s.moved;
                edit.atlas = (!s.relayout).then_some(s.update);
            } else {
                edit.atlas = Some(atlas.update(&self.chain, &per_level)?);
            }
        }
        Ok(edit)
    }

    /// Fills a face, a region or the whole mesh with `color` at `opacity` (one undo step).
    pub fn fill(&mut self, target: FillTarget, color: LinearRgba, opacity: f64) -> Result<Edit, PaintError> {
        self.check_not_optimising()?;
        if !(color.is_finite() && opacity.is_finite() && (0.0..=1.0).contains(&opacity)) {
            return Err(PaintError::InvalidInput("fill color must be finite and opacity within [0, 1]"));
        }
        let mesh = self.mesh().clone();
        let faces: Vec<u32> = match target {
            FillTarget::Face(f) => {
                self.chain.base().check_face(f as usize)?;
                vec![f]
            }
            FillTarget::Region { face, .. } => {
                self.chain.base().check_face(face as usize)?;
                Vec::new()
            }
            #[expect(clippy::cast_possible_truncation, reason = "face count < u32::MAX")]
            FillTarget::Mesh => (0..mesh.face_count() as u32).collect(),
        };
        let mut keys = match target {
            FillTarget::Region { face, bary, tolerance } => {
                if !tolerance.is_finite() {
                    return Err(PaintError::InvalidInput("the fill tolerance must be a finite number"));
                }
                super::fill_region(self.chain.base(), face, bary, tolerance)
            }
            _ => Vec::new(),
        };
        for &f in &faces {
            let r = self.chain.base().face_resolution(f as usize).segments();
            for b in 0..=r {
                for a in 0..=r - b {
                    if let Ok(LatticeRef::Stored(k)) = self.chain.base().lattice_ref(f as usize, a, b) {
                        keys.push(k);
                    }
                }
            }
        }
        keys.sort_unstable();
        keys.dedup();
        let _ = self.end_stroke()?;
        let mut before = Snapshot::default();
        for &k in &keys {
            before.record_key(self.chain.base(), k);
            let current = self.chain.base().get(k)?;
            self.chain.base_mut().set(k, current.lerp(color, opacity))?;
        }
        self.history.push("fill", before);
        self.finish(&keys, None, &[])
    }

    /// Sets face resolutions (one undo step).
    pub fn set_resolutions(&mut self, targets: &[(usize, Resolution)]) -> Result<Edit, PaintError> {
        self.check_not_optimising()?;
        let _ = self.end_stroke()?;
        let mut before = Snapshot::default();
        for &(f, _) in targets {
            self.chain.base().check_face(f)?;
            #[expect(clippy::cast_possible_truncation, reason = "face index")]
            before.record_face_with_boundary(self.chain.base(), f as u32);
        }
        let report = self.chain.base_mut().set_resolutions(targets)?;
        if report.faces_changed == 0 {
            return Ok(Edit::default());
        }
        #[expect(clippy::cast_possible_truncation, reason = "face index")]
        let faces: Vec<u32> = targets.iter().map(|&(f, _)| f as u32).collect();
        let edit = self.refresh_structure(&faces, report, &before)?;
        self.history.push("resolution", before);
        Ok(self.with_compaction(edit))
    }

    /// Brings the chain and the atlas up to date after the resolutions of `faces` changed;
    /// when the atlas cannot take the change, restores `before` (the state before it), brings
    /// them back to it and returns the error: the document is then as it was.
    fn refresh_structure(
        &mut self,
        faces: &[u32],
        report: ResolutionReport,
        before: &Snapshot,
    ) -> Result<Edit, PaintError> {
        let mesh = self.mesh().clone();
        let seeing = faces_seeing_resolution_change(&mesh, faces);
        match self.refresh(seeing, Some(report), faces) {
            Err(PaintError::Atlas(e)) => {
                let (_, mut back) = before.restore(self.chain.base_mut())?;
                back.extend(faces);
                back.sort_unstable();
                back.dedup();
                self.refresh(back, Some(ResolutionReport::default()), faces)?;
                Err(PaintError::Atlas(e))
            }
            result => result,
        }
    }

    /// Undoes the last step (ending a stroke in progress first). When the atlas has no room
    /// for the state it goes back to, the step stays done and the error is returned.
    pub fn undo(&mut self) -> Result<Option<Edit>, PaintError> {
        self.step_history(true)
    }

    /// Redoes the last undone step (as [`Canvas::undo`] when the atlas has no room).
    pub fn redo(&mut self) -> Result<Option<Edit>, PaintError> {
        self.step_history(false)
    }

    fn step_history(&mut self, undo: bool) -> Result<Option<Edit>, PaintError> {
        self.check_not_optimising()?;
        let _ = self.end_stroke()?;
        let step = |h: &mut History, colors: &mut MeshColors<Rgba16>, back: bool| {
            if back { h.undo(colors) } else { h.redo(colors) }
        };
        let Some((res, faces)) = step(&mut self.history, self.chain.base_mut(), undo)? else { return Ok(None) };
        match self.refresh(faces.clone(), res.then(ResolutionReport::default), &faces) {
            Err(PaintError::Atlas(e)) => {
                if let Some((res, back)) = step(&mut self.history, self.chain.base_mut(), !undo)? {
                    self.refresh(back.clone(), res.then(ResolutionReport::default), &back)?;
                }
                Err(PaintError::Atlas(e))
            }
            result => result.map(|edit| Some(self.with_compaction(edit))),
        }
    }
}

/// How much of what is under the smudge brush its carried picture takes on at each stamp.
const SMUDGE_PICKUP: f64 = 0.3;

/// The picture a smudge brush carries: colors at offsets from the centre of the stamp
/// that picked them up.
#[derive(Debug, Clone)]
struct SmudgePatch {
    colors: Vec<LinearRgba>,
    grid: SpatialHash,
    reach: f64,
}

impl SmudgePatch {
    fn new(picture: Vec<(DVec3, LinearRgba)>, radius: f64) -> Self {
        let reach = radius / 4.0;
        let (offsets, colors): (Vec<DVec3>, Vec<LinearRgba>) = picture.into_iter().unzip();
        Self { colors, grid: SpatialHash::over(offsets, reach), reach }
    }

    /// The carried color nearest `offset` (within a quarter of the radius), if any.
    fn at(&self, offset: DVec3) -> Option<LinearRgba> {
        let mut best: Option<(f64, usize)> = None;
        self.grid.for_each_near(offset, self.reach, |i| {
            let d = self.grid.positions[i].distance_squared(offset);
            if best.is_none_or(|(bd, _)| d < bd) {
                best = Some((d, i));
            }
        });
        best.map(|(_, i)| self.colors[i])
    }
}

/// A uniform grid over sample positions for radius queries.
#[derive(Debug, Clone)]
struct SpatialHash {
    cell: f64,
    cells: HashMap<(i64, i64, i64), Vec<usize>>,
    positions: Vec<DVec3>,
}

impl SpatialHash {
    fn new(samples: &[Under], cell: f64) -> Self {
        Self::over(samples.iter().map(|s| s.position).collect(), cell)
    }

    fn over(positions: Vec<DVec3>, cell: f64) -> Self {
        let cell = cell.max(1e-12);
        let mut cells: HashMap<(i64, i64, i64), Vec<usize>> = HashMap::new();
        for (i, p) in positions.iter().enumerate() {
            cells.entry(Self::key(*p, cell)).or_default().push(i);
        }
        Self { cell, cells, positions }
    }

    #[expect(clippy::cast_possible_truncation, reason = "grid cell indices")]
    fn key(p: DVec3, cell: f64) -> (i64, i64, i64) {
        ((p.x / cell).floor() as i64, (p.y / cell).floor() as i64, (p.z / cell).floor() as i64)
    }

    fn for_each_near(&self, p: DVec3, r: f64, mut visit: impl FnMut(usize)) {
        let (x, y, z) = Self::key(p, self.cell);
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    if let Some(list) = self.cells.get(&(x + dx, y + dy, z + dz)) {
                        for &i in list {
                            if self.positions[i].distance(p) <= r {
                                visit(i);
                            }
                        }
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn merged_edits_count_each_resolution_change_once() {
        let report = |faces, before, after| ResolutionReport {
            faces_changed: faces,
            edges_changed: 1,
            samples_before: before,
            samples_after: after,
        };
        let mut edit = Edit::default();
        edit.merge(Edit { resolution: Some(report(3, 10, 20)), ..Edit::default() });
        assert_eq!(edit.resolution, Some(report(3, 10, 20)));
        edit.merge(Edit { resolution: Some(report(4, 20, 30)), ..Edit::default() });
        let total = edit.resolution.expect("merged");
        assert_eq!((total.faces_changed, total.edges_changed), (7, 2));
        assert_eq!((total.samples_before, total.samples_after), (10, 30));
        edit.merge(Edit::default());
        assert_eq!(edit.resolution, Some(total));
    }
}
