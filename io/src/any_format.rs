//! One entry point for every mesh format: detect, read, weld, clean, choose resolutions and
//! bake the file's color into mesh colors.

use std::sync::Arc;

use meshcolors::{LinearRgba, MeshColors, Resolution, Rgba16};

use crate::bake::{BakeReport, ImportedChannels, bake, bake_channels, face_texel_extent};
use crate::error::IoError;
use crate::gltf_read::{GltfOptions, read_gltf_with};
use crate::imported_mesh::ImportedMesh;
use crate::obj::read_obj_with;
use crate::ply::read_ply;

/// The mesh formats the importer reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// Stanford PLY, ASCII or binary.
    Ply,
    /// Wavefront OBJ (with MTL materials).
    Obj,
    /// glTF 2.0 JSON (`.gltf`, with external or embedded buffers).
    Gltf,
    /// Binary glTF 2.0 (`.glb`), which is also what a project file is.
    Glb,
}

impl Format {
    /// The format of a file, from its first bytes and then its name's extension.
    pub fn detect(name: &str, bytes: &[u8]) -> Option<Self> {
        if bytes.starts_with(b"glTF") {
            return Some(Self::Glb);
        }
        if bytes.starts_with(b"ply") {
            return Some(Self::Ply);
        }
        let lower = name.to_ascii_lowercase();
        let ext = lower.rsplit('.').next().unwrap_or("");
        match ext {
            "ply" => Some(Self::Ply),
            "obj" => Some(Self::Obj),
            "gltf" => Some(Self::Gltf),
            "glb" => Some(Self::Glb),
            _ => None,
        }
    }

    /// Its usual name.
    pub const fn name(self) -> &'static str {
        match self {
            Self::Ply => "PLY",
            Self::Obj => "OBJ",
            Self::Gltf => "glTF",
            Self::Glb => "GLB",
        }
    }
}

/// How the imported mesh's face resolutions are chosen.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ResolutionChoice {
    /// Textured faces get as many segments as their UV triangle spans texels (at most
    /// [`ImportOptions::max_auto_resolution`]); other faces `R = 1` (painting refines them).
    Auto,
    /// The same resolution on every face.
    Fixed(Resolution),
    /// At least this many samples per world unit along every face's longest edge.
    TexelDensity(f64),
}

/// Options of [`import_mesh`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImportOptions {
    /// How face resolutions are chosen.
    pub resolution: ResolutionChoice,
    /// For glTF: read only this mesh (`None`: merge every mesh of the scene).
    pub mesh: Option<usize>,
    /// The most segments [`ResolutionChoice::Auto`] gives a textured face.
    pub max_auto_resolution: Resolution,
    /// Most stored samples the result may have (refuses absurd resolutions before allocating).
    pub sample_limit: u64,
    /// The color of faces the file gives no color.
    pub base_color: LinearRgba,
}

impl Default for ImportOptions {
    fn default() -> Self {
        Self {
            resolution: ResolutionChoice::Auto,
            mesh: None,
            max_auto_resolution: Resolution::from_segments(64).unwrap_or(Resolution::MAX),
            sample_limit: meshcolors::DEFAULT_SAMPLE_LIMIT,
            base_color: LinearRgba::new(0.8, 0.8, 0.8, 1.0),
        }
    }
}

/// What an import did, for the user.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ImportReport {
    /// The file's format.
    pub format: Format,
    /// Vertices as read (before welding).
    pub vertices_read: usize,
    /// Vertices merged away by welding at equal positions.
    pub welded: usize,
    /// Faces dropped for repeating a vertex.
    pub dropped_faces: usize,
    /// Faces of the result.
    pub faces: usize,
    /// The bake.
    pub bake: BakeReport,
    /// Stored samples of the result.
    pub samples: u64,
    /// What the reader skipped and why (the file still loaded).
    pub warnings: Vec<String>,
}

/// Reads a mesh file of any supported format; `resolve` gives the bytes of files it refers
/// to (glTF buffers and images, OBJ materials and textures) by relative path.
pub fn read_any(
    name: &str,
    bytes: &[u8],
    resolve: &dyn Fn(&str) -> Option<Vec<u8>>,
    mesh: Option<usize>,
) -> Result<(ImportedMesh, Format), IoError> {
    let format = Format::detect(name, bytes).ok_or_else(|| IoError::Unsupported {
        format: "import",
        detail: format!("file type of {name:?} (expected .ply, .obj, .gltf or .glb)"),
    })?;
    let imported = match format {
        Format::Ply => read_ply(bytes)?,
        Format::Obj => {
            let text = std::str::from_utf8(bytes)
                .map_err(|e| IoError::Malformed { format: "OBJ", detail: format!("not UTF-8 text: {e}") })?;
            read_obj_with(text, resolve)?
        }
        Format::Gltf | Format::Glb => read_gltf_with(bytes, resolve, GltfOptions { mesh })?,
    };
    Ok((imported, format))
}

/// Imports a mesh file as mesh colors: reads it, welds vertices by position, drops faces
/// that repeat a vertex, chooses resolutions and bakes the file's color.
pub fn import_mesh(
    name: &str,
    bytes: &[u8],
    resolve: &dyn Fn(&str) -> Option<Vec<u8>>,
    options: &ImportOptions,
) -> Result<(MeshColors<Rgba16>, ImportReport), IoError> {
    let (colors, _, report) = import_with_channels(name, bytes, resolve, options, false)?;
    Ok((colors, report))
}

/// [`import_mesh`], and the glTF metallic-roughness channels baked with the same resolutions
/// when the file's materials have more than a base color ([`ImportedChannels`]).
pub fn import_document(
    name: &str,
    bytes: &[u8],
    resolve: &dyn Fn(&str) -> Option<Vec<u8>>,
    options: &ImportOptions,
) -> Result<(MeshColors<Rgba16>, Option<ImportedChannels>, ImportReport), IoError> {
    import_with_channels(name, bytes, resolve, options, true)
}

fn import_with_channels(
    name: &str,
    bytes: &[u8],
    resolve: &dyn Fn(&str) -> Option<Vec<u8>>,
    options: &ImportOptions,
    channels: bool,
) -> Result<(MeshColors<Rgba16>, Option<ImportedChannels>, ImportReport), IoError> {
    let (mut imported, format) = read_any(name, bytes, resolve, options.mesh)?;
    let vertices_read = imported.positions.len();
    imported.check_indices()?;
    let welded = imported.weld();
    let dropped_faces = imported.drop_repeated_vertex_faces();
    let (colors, mut bake_report) = colors_from_imported(&imported, options)?;
    let mut baked = None;
    if channels && let Some((c, more)) = bake_channels(&imported, &colors)? {
        bake_report.texture_lookups += more.texture_lookups;
        if let Some((_, h)) = &c.height {
            if h.clamped > 0 {
                imported.warnings.push(format!(
                    "the normal texture's height left [0, 1] at {} of {} samples, which were clamped (their bumps are flatter)",
                    h.clamped, h.samples
                ));
            }
            if h.relative_residual > 1e-6 {
                imported.warnings.push(format!(
                    "the height from the normal texture stopped after {} iterations at a relative residual of {:.1e}",
                    h.iterations, h.relative_residual
                ));
            }
        }
        baked = Some(c);
    }
    let report = ImportReport {
        format,
        vertices_read,
        welded,
        dropped_faces,
        faces: imported.faces.len(),
        bake: bake_report,
        samples: colors.sample_count(),
        warnings: std::mem::take(&mut imported.warnings),
    };
    Ok((colors, baked, report))
}

/// Mesh colors for an already welded and cleaned [`ImportedMesh`].
pub fn colors_from_imported(
    imported: &ImportedMesh,
    options: &ImportOptions,
) -> Result<(MeshColors<Rgba16>, BakeReport), IoError> {
    let mesh = Arc::new(imported.to_mesh()?);
    let res: Vec<Resolution> = match options.resolution {
        ResolutionChoice::Fixed(r) => vec![r; mesh.face_count()],
        ResolutionChoice::TexelDensity(d) => meshcolors::resolutions_for_density(&mesh, d)?,
        ResolutionChoice::Auto => (0..mesh.face_count())
            .map(|f| {
                face_texel_extent(imported, f).map_or(Resolution::ONE, |texels| {
                    let r = Resolution::at_least(texels);
                    if r > options.max_auto_resolution { options.max_auto_resolution } else { r }
                })
            })
            .collect(),
    };
    let mut colors = MeshColors::with_resolutions_and_limit(mesh, res, options.base_color, options.sample_limit)?;
    let report = bake(imported, &mut colors, options.base_color)?;
    Ok((colors, report))
}
