//! Error types of the core. Every bad input (NaN, out-of-range index, absurd resolution,
//! a request beyond the memory budget) returns one of these; nothing in the core panics on
//! user data.

use thiserror::Error;

/// Why a mesh was rejected by [`crate::Mesh::new`].
#[derive(Debug, Clone, PartialEq, Error)]
pub enum MeshError {
    /// The mesh has no faces at all.
    #[error("the mesh has no faces")]
    NoFaces,
    /// A vertex position has a NaN or infinite coordinate.
    #[error("vertex {vertex} has a non-finite position {position:?}")]
    NonFinitePosition {
        /// Index of the offending vertex.
        vertex: usize,
        /// The position as given.
        position: [f64; 3],
    },
    /// A vertex normal has a NaN or infinite component.
    #[error("vertex {vertex} has a non-finite normal {normal:?}")]
    NonFiniteNormal {
        /// Index of the offending vertex.
        vertex: usize,
        /// The normal as given.
        normal: [f64; 3],
    },
    /// The normal array does not have one normal per vertex.
    #[error("{normals} normals were given for {vertices} vertices")]
    NormalCountMismatch {
        /// Number of normals given.
        normals: usize,
        /// Number of vertices.
        vertices: usize,
    },
    /// A face refers to a vertex that does not exist.
    #[error("face {face} refers to vertex {index}, but the mesh has {vertex_count} vertices")]
    IndexOutOfRange {
        /// Index of the offending face.
        face: usize,
        /// The out-of-range vertex index.
        index: u32,
        /// Number of vertices in the mesh.
        vertex_count: usize,
    },
    /// A face uses the same vertex twice, so one of its edges would join a vertex to itself.
    #[error("face {face} uses vertex {vertex} more than once")]
    RepeatedVertex {
        /// Index of the offending face.
        face: usize,
        /// The repeated vertex index.
        vertex: u32,
    },
    /// More vertices or faces than 32-bit indices can address.
    #[error("the mesh is too large: {what} count {count} exceeds {limit}")]
    TooLarge {
        /// What overflowed ("vertex", "face", "edge").
        what: &'static str,
        /// The count that was asked for.
        count: usize,
        /// The largest count supported.
        limit: usize,
    },
}

/// Why an operation on mesh colors failed. The colors are left unchanged when it does.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ColorsError {
    /// A face index beyond the mesh's face count.
    #[error("face {face} does not exist (the mesh has {face_count} faces)")]
    FaceOutOfRange {
        /// The face index given.
        face: usize,
        /// Number of faces in the mesh.
        face_count: usize,
    },
    /// A vertex index beyond the mesh's vertex count.
    #[error("vertex {vertex} does not exist (the mesh has {vertex_count} vertices)")]
    VertexOutOfRange {
        /// The vertex index given.
        vertex: usize,
        /// Number of vertices in the mesh.
        vertex_count: usize,
    },
    /// An edge index or an edge sample index that does not exist.
    #[error("edge sample {index} of edge {edge} does not exist")]
    EdgeSampleOutOfRange {
        /// The edge index given.
        edge: usize,
        /// The sample index given.
        index: usize,
    },
    /// A face sample index that does not exist at the face's resolution.
    #[error("face sample {index} of face {face} does not exist")]
    FaceSampleOutOfRange {
        /// The face index given.
        face: usize,
        /// The sample index given.
        index: usize,
    },
    /// A lattice point outside the face's lattice (`a + b > R`).
    #[error("lattice point ({a}, {b}) is outside face {face} at resolution {resolution}")]
    LatticePointOutOfRange {
        /// The face.
        face: usize,
        /// First lattice coordinate.
        a: u32,
        /// Second lattice coordinate.
        b: u32,
        /// The face's resolution.
        resolution: u32,
    },
    /// The lattice point has no stored sample of its own: it lies on an edge whose
    /// resolution is lower than the face's, so its color is interpolated from the edge.
    #[error("lattice point ({a}, {b}) of face {face} is interpolated from a coarser edge and stores no sample")]
    NotStored {
        /// The face.
        face: usize,
        /// First lattice coordinate.
        a: u32,
        /// Second lattice coordinate.
        b: u32,
    },
    /// A resolution that is not a power of two or exceeds the maximum.
    #[error("invalid resolution {requested}: it must be a power of two from 1 to {max}")]
    InvalidResolution {
        /// The resolution asked for.
        requested: u64,
        /// The largest resolution supported.
        max: u32,
    },
    /// A texel density that is not a positive finite number.
    #[error("invalid texel density {density}: it must be a positive finite number of samples per world unit")]
    InvalidDensity {
        /// The density asked for.
        density: f64,
    },
    /// A color with a NaN or infinite channel.
    #[error("color {color:?} has a non-finite channel")]
    NonFiniteColor {
        /// The color given.
        color: [f64; 4],
    },
    /// Barycentric weights that are not finite or do not have a positive sum.
    #[error("barycentric weights {weights:?} are not finite with a positive sum")]
    InvalidBarycentric {
        /// The weights given.
        weights: [f64; 3],
    },
    /// The operation would need more samples than the budget allows.
    #[error("{requested} samples would be needed, more than the budget of {limit} samples")]
    TooManySamples {
        /// Samples the operation would need.
        requested: u64,
        /// The budget.
        limit: u64,
    },
    /// Memory for the samples could not be allocated.
    #[error("could not allocate memory for {samples} samples")]
    OutOfMemory {
        /// Samples that were being allocated.
        samples: u64,
    },
    /// The colors belong to a different mesh than the one given.
    #[error("the mesh colors and the mesh do not match ({detail})")]
    MeshMismatch {
        /// What differs.
        detail: String,
    },
    /// An atlas pairing that is not valid (faces do not share a manifold edge, or differ in resolution).
    #[error("faces {face} and {partner} cannot share a diagonal: {reason}")]
    InvalidPairing {
        /// The face.
        face: usize,
        /// Its proposed partner.
        partner: usize,
        /// Why not.
        reason: &'static str,
    },
    /// A mip level that does not exist.
    #[error("mip level {level} does not exist (the chain has {level_count} levels)")]
    LevelOutOfRange {
        /// The level asked for.
        level: usize,
        /// Number of levels in the chain.
        level_count: usize,
    },
}

/// Why the atlas could not be laid out, built or updated.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum AtlasError {
    /// The inputs disagree (colors, mip chain and layout from different meshes or resolutions).
    #[error("the atlas inputs do not match: {detail}")]
    Mismatch {
        /// What differs.
        detail: String,
    },
    /// Limits that cannot hold anything.
    #[error("invalid atlas limits: {detail}")]
    InvalidLimits {
        /// What is wrong.
        detail: &'static str,
    },
    /// One block does not fit a page.
    #[error("a {block_size}-texel block does not fit a page of at most {max_page_size} texels")]
    BlockTooLarge {
        /// The block's side in texels.
        block_size: u32,
        /// The page size limit.
        max_page_size: u32,
    },
    /// The blocks need more pages than the limit.
    #[error("the atlas needs more than {max_pages} pages (array layers)")]
    TooManyPages {
        /// The page limit.
        max_pages: u32,
    },
    /// More blocks than 32-bit indices can address.
    #[error("the atlas has more blocks than 32-bit indices can address")]
    TooManyBlocks,
    /// The caller's progress callback asked to stop.
    #[error("cancelled")]
    Cancelled,
    /// A thread writing the atlas's texels stopped without finishing (a bug).
    #[error("a worker thread failed while writing the atlas's texels")]
    WorkerFailed,
    /// A class has too few free blocks for an incremental change: lay the atlas out again.
    #[error("resolution class {class} needs {needed} free blocks and has {free}")]
    NoRoom {
        /// The class `k` (`R = 2^k`).
        class: u8,
        /// Blocks needed.
        needed: u32,
        /// Blocks free.
        free: u32,
    },
    /// The texel data would exceed the memory budget.
    #[error("the atlas needs {bytes} bytes of texel data, more than the budget of {max_bytes}")]
    TooLarge {
        /// Bytes needed.
        bytes: u64,
        /// The budget.
        max_bytes: u64,
    },
    /// The texel data could not be allocated.
    #[error("could not allocate {bytes} bytes for the atlas")]
    OutOfMemory {
        /// Bytes that were being allocated.
        bytes: u64,
    },
    /// An error of the mesh colors.
    #[error(transparent)]
    Colors(#[from] ColorsError),
}

/// Why a painting operation failed. The canvas is left as it was before the operation.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum PaintError {
    /// A brush with an out-of-range setting.
    #[error("invalid brush: {0}")]
    InvalidBrush(&'static str),
    /// A position, normal or value that is not usable.
    #[error("invalid input: {0}")]
    InvalidInput(&'static str),
    /// A stroke operation without a stroke in progress.
    #[error("no stroke is in progress (call begin_stroke first)")]
    NoStroke,
    /// An error of the mesh colors.
    #[error(transparent)]
    Colors(#[from] ColorsError),
    /// An error of the atlas.
    #[error(transparent)]
    Atlas(#[from] AtlasError),
    /// An error of the layer stack.
    #[error(transparent)]
    Layer(#[from] LayerError),
    /// A layer operation on a canvas without layers, or painting on a layer that is not a
    /// paint layer.
    #[error("{0}")]
    Layers(&'static str),
}

/// Why an operation on the layer stack failed. The stack is left as it was.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum LayerError {
    /// No layer has this id.
    #[error("there is no layer {id}")]
    UnknownLayer {
        /// The id asked for.
        id: u32,
    },
    /// An opacity or a mask value outside [0, 1], or not a number.
    #[error("{what} must be in [0, 1], not {value}")]
    OutOfRange {
        /// What the value was for.
        what: &'static str,
        /// The value given.
        value: f64,
    },
    /// A material value outside [0, 1] or not finite.
    #[error("a material value is outside [0, 1] or not a number")]
    InvalidMaterial,
    /// Merge down on the lowest layer of its group.
    #[error("layer {id} is the lowest of its group: there is nothing to merge it into")]
    NothingBelow {
        /// The layer.
        id: u32,
    },
    /// Merge down with a hidden layer (it would merge what is not shown).
    #[error("layer {id} is hidden: show it before merging")]
    Hidden {
        /// The hidden layer.
        id: u32,
    },
    /// A move into a layer that is not a group, or into the moved group itself.
    #[error("layer {id} cannot hold the moved layer")]
    NotAGroup {
        /// The layer named as the new parent.
        id: u32,
    },
    /// Paint written into a layer that is not a paint layer.
    #[error("layer {id} is not a paint layer")]
    NotAPaintLayer {
        /// The layer.
        id: u32,
    },
    /// One value per vertex given for a different number of vertices.
    #[error("{given} vertex values for a mesh of {vertices} vertices")]
    VertexValues {
        /// Values given.
        given: usize,
        /// The mesh's vertices.
        vertices: usize,
    },
    /// An error of the mesh colors.
    #[error(transparent)]
    Colors(#[from] ColorsError),
}
