//! Opening any supported file as a document, and what saving one writes: shared by the GUI,
//! the browser build and the CLI.

use meshcolors::{LinearRgba, MeshColors, Resolution, Rgba16};
use meshcolors_io::{ImportOptions, ImportReport, Project};

/// An opened document.
#[derive(Debug, Clone)]
pub struct Document {
    /// What a project file holds: the mesh colors, the name (the file name without folder and
    /// extension, or the project's name), the base color and the adaptive-resolution cap.
    pub project: Project,
    /// How the mesh was imported (`None` for a project file, which is restored exactly).
    pub import: Option<ImportReport>,
}

/// `path/to/name.ext` → `name` (a project, `name.meshcolor.glb` → `name`).
pub fn stem(file_name: &str) -> String {
    let base = file_name.rsplit(['/', '\\']).next().unwrap_or(file_name);
    let suffix = crate::storage::PROJECT_SUFFIX;
    if base.len() > suffix.len() && base.to_ascii_lowercase().ends_with(suffix) {
        return base[..base.len() - suffix.len()].to_string();
    }
    base.rsplit_once('.').map_or(base, |(s, _)| s).to_string()
}

/// Opens `bytes` (named `file_name`): a project file is restored exactly, any other mesh
/// file is imported with `options`. `resolve` gives the files it refers to.
pub fn open(
    file_name: &str,
    bytes: &[u8],
    resolve: &dyn Fn(&str) -> Option<Vec<u8>>,
    options: &ImportOptions,
) -> Result<Document, meshcolors_io::IoError> {
    if meshcolors_io::is_project(bytes) {
        return Ok(Document { project: meshcolors_io::read_project(bytes)?, import: None });
    }
    if meshcolors_io::is_journal(bytes) {
        return Ok(Document { project: meshcolors_io::read_journal(bytes)?, import: None });
    }
    let (colors, channels, report) = meshcolors_io::import_document(file_name, bytes, resolve, options)?;
    let layers = match &channels {
        Some(channels) => Some(imported_layers(&colors, channels).map_err(|e| meshcolors_io::IoError::Malformed {
            format: "import",
            detail: format!("the material channels: {e}"),
        })?),
        None => None,
    };
    let project = Project {
        colors,
        name: stem(file_name),
        base_color: options.base_color,
        adaptive_cap: Some(Resolution::ADAPTIVE_CAP),
        layers,
    };
    Ok(Document { project, import: Some(report) })
}

/// The layer stack of an import whose materials had more than a base color: the mesh colors
/// as the bottom paint layer over a transparent base (as `Canvas::enable_layers` makes it, so
/// the composite is the mesh colors bit for bit), holding the imported roughness, metallic and
/// emission too, and the height made from a normal texture where the file has one.
pub fn imported_layers(
    colors: &MeshColors<Rgba16>,
    channels: &meshcolors_io::ImportedChannels,
) -> anyhow::Result<(meshcolors::layers::LayerStack, meshcolors::layers::LayerId)> {
    use meshcolors::layers::{Channel, LayerStack};
    let (mut stack, id) = LayerStack::with_background(colors)?;
    let layer = stack.layer_mut(id)?;
    layer.channels = layer
        .channels
        .with(Channel::Roughness, true)
        .with(Channel::Metallic, true)
        .with(Channel::Emissive, true)
        .with(Channel::Height, channels.height.is_some());
    let paint = layer.paint_mut().ok_or_else(|| anyhow::anyhow!("a paint layer has channels"))?;
    let mut keys = Vec::new();
    colors.for_each_key(|k| keys.push(k));
    for key in keys {
        let [_, rough, metal, _] = channels.metallic_roughness.get(key)?.0;
        let [r, g, b, _] = channels.emissive.get(key)?.0;
        paint.get_mut(Channel::Roughness).set(colors, key, LinearRgba::new(rough, rough, rough, 1.0))?;
        paint.get_mut(Channel::Metallic).set(colors, key, LinearRgba::new(metal, metal, metal, 1.0))?;
        paint.get_mut(Channel::Emissive).set(colors, key, LinearRgba::new(r, g, b, 1.0))?;
        if let Some((height, _)) = &channels.height {
            let h = height.get(key)?.0[0];
            paint.get_mut(Channel::Height).set(colors, key, LinearRgba::new(h, h, h, 1.0))?;
        }
    }
    Ok((stack, id))
}

impl Document {
    /// The project file's bytes.
    pub fn project_bytes(&self) -> Result<Vec<u8>, meshcolors_io::IoError> {
        meshcolors_io::write_project(&self.project, &meshcolors_io::ExportOptions::default())
    }
}

/// Of files chosen or dropped together (a mesh with its `.mtl`, textures or `.bin`), the
/// index of the one to open: the first mesh or project by its extension, else the first.
pub fn main_file(names: &[String]) -> usize {
    const OPENABLE: [&str; 5] = [".ply", ".obj", ".gltf", ".glb", ".mcsnap"];
    names
        .iter()
        .position(|n| {
            let n = n.to_ascii_lowercase();
            OPENABLE.iter().any(|e| n.ends_with(e))
        })
        .unwrap_or(0)
}

/// Resolves the files a mesh refers to among files chosen with it, by their file name (the
/// last component of the reference, `\` or `/` separated, as the importer decoded it;
/// case-insensitive, as Windows and macOS file systems compare names): a browser gives files,
/// not folders.
pub fn companion_resolver(companions: Vec<(String, Vec<u8>)>) -> impl Fn(&str) -> Option<Vec<u8>> {
    move |reference: &str| {
        let reference = reference.replace('\\', "/");
        let name = reference.rsplit('/').next().unwrap_or(&reference);
        companions.iter().find(|(n, _)| n.eq_ignore_ascii_case(name)).map(|(_, b)| b.clone())
    }
}

/// Reads files beside `path` (for glTF buffers, images and OBJ materials); native only.
#[cfg(not(target_arch = "wasm32"))]
pub fn resolver(path: &std::path::Path) -> impl Fn(&str) -> Option<Vec<u8>> + use<> {
    let dir = path.parent().map(std::path::Path::to_path_buf).unwrap_or_default();
    move |rel: &str| std::fs::read(dir.join(rel.replace('\\', "/"))).ok()
}

/// The Stanford bunny at R = 4 with the default scene's glaze: the `builtin:bunny` document
/// and the start of the default scene.
pub fn glazed_bunny() -> Result<MeshColors<Rgba16>, meshcolors::ColorsError> {
    let mesh = std::sync::Arc::new(meshcolors::assets::stanford_bunny());
    let mut colors = MeshColors::<Rgba16>::new(mesh, Resolution::from_segments(4)?, LinearRgba::ZERO)?;
    colors.fill_with(glaze)?;
    Ok(colors)
}

/// The built-in sample documents (`builtin:NAME` on the command line): `bunny` (the
/// Stanford bunny at R = 4 with the default scene's glaze), `torus` (faces at
/// R = 1, 2, 4, 8 in turn, with smooth color waves) and `material` (the bunny at R = 8 with
/// every material channel painted on a layer: [`material_bunny`]).
pub fn builtin(name: &str) -> Option<Document> {
    use std::sync::Arc;
    if name == "material" {
        return material_bunny().ok();
    }
    let colors = match name {
        "bunny" => glazed_bunny().ok()?,
        "torus" => {
            let mesh = Arc::new(meshcolors::procedural::torus(48, 24, 1.0, 0.35));
            #[expect(clippy::cast_possible_truncation, reason = "f % 4 < 4")]
            let res =
                (0..mesh.face_count()).map(|f| Resolution::from_log2((f % 4) as u8)).collect::<Result<_, _>>().ok()?;
            let mut c = MeshColors::<Rgba16>::with_resolutions(mesh, res, LinearRgba::ZERO).ok()?;
            c.fill_with(|p| {
                LinearRgba::new(
                    0.5 + 0.45 * (5.0 * p.x).sin(),
                    0.5 + 0.45 * (4.0 * p.y + 2.0 * p.z).cos(),
                    0.5 + 0.45 * (3.0 * p.z - p.x).sin(),
                    1.0,
                )
            })
            .ok()?;
            c
        }
        _ => return None,
    };
    Some(Document {
        project: Project {
            colors,
            name: name.to_string(),
            base_color: LinearRgba::new(0.8, 0.8, 0.8, 1.0),
            adaptive_cap: Some(Resolution::ADAPTIVE_CAP),
            layers: None,
        },
        import: None,
    })
}

/// The `builtin:material` document: the Stanford bunny at R = 8 whose one paint layer holds
/// every channel ([`material_at`]): the glaze as base color, bands of roughness from glossy to
/// rough, a metal cap with a sharp edge, glowing spots, and a raised pattern of height.
pub fn material_bunny() -> anyhow::Result<Document> {
    use meshcolors::layers::{Channel, LayerStack, Material};
    let mesh = std::sync::Arc::new(meshcolors::assets::stanford_bunny());
    let mut colors = MeshColors::<Rgba16>::new(mesh, Resolution::from_segments(8)?, LinearRgba::ZERO)?;
    let mut stack = LayerStack::new(Material::default())?;
    let id = stack.add_paint("material", None)?;
    meshcolors::layers::paint_layer_from_field(&mut stack, id, &colors, material_at)?;
    stack.composite_all(Channel::BaseColor, &mut colors)?;
    Ok(Document {
        project: Project {
            colors,
            name: "material".to_string(),
            base_color: LinearRgba::new(0.8, 0.8, 0.8, 1.0),
            adaptive_cap: Some(Resolution::ADAPTIVE_CAP),
            layers: Some((stack, id)),
        },
        import: None,
    })
}

/// The `builtin:material` layer's value of `channel` at world position `p` (scalars as gray,
/// everything opaque).
pub fn material_at(channel: meshcolors::layers::Channel, p: meshcolors::DVec3) -> LinearRgba {
    use meshcolors::layers::Channel;
    let gray = |x: f64| LinearRgba::new(x, x, x, 1.0);
    // The bunny spans about ±5 units across and 9.7 up: patterns in a fifth of that.
    let q = p * 0.2;
    match channel {
        Channel::BaseColor => glaze(p),
        Channel::Roughness => gray(0.12 + 0.8 * (0.5 + 0.5 * (7.0 * q.x + 3.0 * q.z).sin())),
        Channel::Metallic => gray(if p.y > 6.0 { 1.0 } else { 0.0 }),
        Channel::Emissive => {
            let spot = ((11.0 * q.x).sin() * (11.0 * q.z).sin() * (9.0 * q.y).cos()).max(0.0).powi(6);
            LinearRgba::new(spot, 0.45 * spot, 0.1 * spot, 1.0)
        }
        Channel::Height => gray(0.5 + 0.4 * (60.0 * q.x).sin() * (60.0 * q.y + 25.0 * q.z).sin()),
    }
}

/// A material painted over a whole document from the command line (`--paint-material`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PaintedMaterial {
    /// `builtin:material`'s fields ([`material_at`]), the mesh's bounding box scaled onto the
    /// bunny's (its largest side onto the bunny's largest side, centre on centre).
    Demo,
    /// An independent random value of every channel per vertex, linear over each face
    /// ([`meshcolors::layers::random_vertex_values`]): the highest contrast a mesh can carry.
    Random {
        /// The random generator's seed.
        seed: u64,
    },
}

impl PaintedMaterial {
    /// Reads `demo`, `random` (seed 1) or `random:SEED`.
    pub fn parse(text: &str) -> anyhow::Result<Self> {
        match text.split_once(':') {
            None if text == "demo" => Ok(Self::Demo),
            None if text == "random" => Ok(Self::Random { seed: 1 }),
            Some(("random", seed)) => seed
                .parse()
                .map(|seed| Self::Random { seed })
                .map_err(|_| anyhow::anyhow!("the seed in {text:?} is not a whole number")),
            _ => anyhow::bail!("no material {text:?} (try demo, random or random:SEED)"),
        }
    }
}

/// Paints `material` over the whole of `project` in a new paint layer, "material", on top of
/// its stack, every channel on. A document without layers first gets them (its colors as the
/// Background layer, so nothing of them is lost); the colors become the new composite and
/// the new layer the active one. On an error, `project` is unchanged.
pub fn paint_material(project: &mut Project, material: PaintedMaterial) -> anyhow::Result<()> {
    use meshcolors::layers::{Channel, LayerStack, paint_layer_from_field, paint_layer_from_vertices};
    // Built on copies: on an error the project is left as it was.
    let mut stack = match &project.layers {
        Some((stack, _)) => stack.clone(),
        None => LayerStack::with_background(&project.colors)?.0,
    };
    let id = stack.add_paint("material", None)?;
    let mesh = project.colors.mesh().clone();
    match material {
        PaintedMaterial::Demo => {
            // Centre and largest side of a mesh's bounding box.
            let frame = |m: &meshcolors::Mesh| {
                let (lo, hi) = m.bounding_box();
                ((lo + hi) * 0.5, (hi - lo).max_element())
            };
            let (center, extent) = frame(&mesh);
            let (bunny_center, bunny_extent) = frame(&meshcolors::assets::stanford_bunny());
            let scale = if extent > 0.0 { bunny_extent / extent } else { 1.0 };
            paint_layer_from_field(&mut stack, id, &project.colors, |channel, p| {
                material_at(channel, bunny_center + (p - center) * scale)
            })?;
        }
        PaintedMaterial::Random { seed } => {
            let values = meshcolors::layers::random_vertex_values(mesh.vertex_count(), seed);
            paint_layer_from_vertices(&mut stack, id, &project.colors, &values)?;
        }
    }
    let mut colors = project.colors.clone();
    stack.composite_all(Channel::BaseColor, &mut colors)?;
    project.colors = colors;
    project.layers = Some((stack, id));
    Ok(())
}

/// The default scene's two-tone glaze with fine stripes (world position → linear color).
pub fn glaze(p: meshcolors::DVec3) -> LinearRgba {
    let band = 0.5 + 0.5 * (3.0 * p.y).sin();
    let stripe = ((9.0 * (p.x + 0.6 * p.z)).sin() * 0.5 + 0.5).powi(8);
    let base = LinearRgba::new(0.80, 0.62, 0.40, 1.0).lerp(LinearRgba::new(0.35, 0.55, 0.75, 1.0), band);
    base.lerp(LinearRgba::new(0.95, 0.95, 0.92, 1.0), 0.6 * stripe)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_painted_material_covers_the_mesh_in_a_new_top_layer_over_the_colors_it_had() {
        use meshcolors::SampleKey;
        use meshcolors::layers::{Channel, random_vertex_values};
        let mut doc = builtin("bunny").unwrap();
        let original = doc.project.colors.clone();
        paint_material(&mut doc.project, PaintedMaterial::Random { seed: 3 }).unwrap();
        let colors = &doc.project.colors;
        let (stack, active) = doc.project.layers.as_ref().expect("layers");
        let names: Vec<&str> = stack.layers().iter().map(|l| l.name.as_str()).collect();
        assert_eq!(names, ["Background", "material"]);
        assert_eq!(stack.layers()[1].id(), *active);
        // At each vertex, every channel of the composite is that vertex's random value.
        let mesh = colors.mesh();
        let values = random_vertex_values(mesh.vertex_count(), 3);
        for v in (0..mesh.vertex_count()).step_by(7) {
            let key = SampleKey::Vertex(u32::try_from(v).unwrap());
            for channel in Channel::ALL {
                let got = stack.value_at(colors, channel, key);
                let want = values[v][channel.index()];
                let off = (0..4).map(|c| (got.0[c] - want.0[c]).abs()).fold(0.0, f64::max);
                assert!(off <= 0.5 / 65535.0 + 1e-12, "{channel:?} at vertex {v}: {got:?} against {want:?}");
            }
            assert_eq!(colors.get(key).unwrap(), stack.value_at(colors, Channel::BaseColor, key));
        }
        // Hiding the material gives back the colors the document had, bit for bit.
        let mut hidden = stack.clone();
        hidden.layer_mut(*active).unwrap().visible = false;
        let mut under = colors.clone();
        hidden.composite_all(Channel::BaseColor, &mut under).unwrap();
        let mut keys = Vec::new();
        original.for_each_key(|k| keys.push(k));
        for &k in &keys {
            assert_eq!(under.get(k).unwrap(), original.get(k).unwrap(), "{k:?}");
        }
        // On a layered document it is one more layer on top.
        let mut layered = builtin("material").unwrap();
        paint_material(&mut layered.project, PaintedMaterial::Demo).unwrap();
        assert_eq!(layered.project.layers.as_ref().unwrap().0.layers().len(), 2);
    }

    #[test]
    fn the_demo_material_on_the_bunny_is_builtin_materials_own_field() {
        use meshcolors::SampleKey;
        use meshcolors::layers::Channel;
        let mut doc = builtin("bunny").unwrap();
        paint_material(&mut doc.project, PaintedMaterial::Demo).unwrap();
        let colors = &doc.project.colors;
        let (stack, _) = doc.project.layers.as_ref().unwrap();
        for (v, &p) in colors.mesh().positions().iter().enumerate().step_by(11) {
            let key = SampleKey::Vertex(u32::try_from(v).unwrap());
            for channel in Channel::ALL {
                let (got, want) = (stack.value_at(colors, channel, key), material_at(channel, p));
                let off = (0..4).map(|c| (got.0[c] - want.0[c]).abs()).fold(0.0, f64::max);
                assert!(off <= 0.5 / 65535.0 + 1e-9, "{channel:?} at {p}: {got:?} against {want:?}");
            }
        }
        // A bunny three times as large and moved away gets the same material at each vertex:
        // its bounding box is scaled back onto the bunny's.
        let bunny = meshcolors::assets::stanford_bunny();
        let offset = meshcolors::DVec3::new(40.0, -7.0, 3.5);
        let moved = bunny.positions().iter().map(|&p| p * 3.0 + offset).collect();
        let mesh = std::sync::Arc::new(meshcolors::Mesh::new(moved, bunny.faces().to_vec()).unwrap());
        let mut project = Project {
            colors: MeshColors::<Rgba16>::new(mesh, Resolution::ONE, LinearRgba::ZERO).unwrap(),
            name: "moved".into(),
            base_color: LinearRgba::ZERO,
            adaptive_cap: None,
            layers: None,
        };
        paint_material(&mut project, PaintedMaterial::Demo).unwrap();
        let (moved_stack, _) = project.layers.as_ref().unwrap();
        for (v, &p) in bunny.positions().iter().enumerate().step_by(11) {
            let key = SampleKey::Vertex(u32::try_from(v).unwrap());
            for channel in Channel::ALL {
                let (got, want) = (moved_stack.value_at(&project.colors, channel, key), material_at(channel, p));
                let off = (0..4).map(|c| (got.0[c] - want.0[c]).abs()).fold(0.0, f64::max);
                assert!(off <= 0.5 / 65535.0 + 1e-9, "moved: {channel:?} at {p}: {got:?} against {want:?}");
            }
        }
    }

    #[test]
    fn painted_material_names_parse_and_bad_ones_say_what_exists() {
        assert_eq!(PaintedMaterial::parse("demo").unwrap(), PaintedMaterial::Demo);
        assert_eq!(PaintedMaterial::parse("random").unwrap(), PaintedMaterial::Random { seed: 1 });
        assert_eq!(PaintedMaterial::parse("random:42").unwrap(), PaintedMaterial::Random { seed: 42 });
        let e = PaintedMaterial::parse("metal").unwrap_err().to_string();
        assert!(e.contains("try demo, random or random:SEED"), "{e}");
        let e = PaintedMaterial::parse("random:x").unwrap_err().to_string();
        assert!(e.contains("not a whole number"), "{e}");
        assert!(PaintedMaterial::parse("demo:3").is_err());
    }

    #[test]
    fn a_pbr_gltf_opens_as_a_layered_document_whose_channels_hold_its_material() {
        use meshcolors::layers::Channel;
        // builtin:material exported as glTF PBR, then opened as a file from elsewhere.
        let doc = builtin("material").unwrap();
        let export = crate::jobs::export(
            doc.project.as_ref(),
            &meshcolors_io::ExportOptions::default(),
            &mut meshcolors_io::Progress::none(),
        )
        .unwrap();
        // At R = 4 per face: the automatic resolution (470k samples) makes the height's solve
        // a matter of many seconds in a test build.
        let options = ImportOptions {
            resolution: meshcolors_io::ResolutionChoice::Fixed(Resolution::from_segments(4).unwrap()),
            ..ImportOptions::default()
        };
        let opened = open("material.glb", &export.files[0].bytes, &|_| None, &options).unwrap();
        let (stack, active) = opened.project.layers.as_ref().expect("layers for a PBR material");
        let layer = stack.layer(*active).unwrap();
        for channel in Channel::ALL {
            assert!(layer.channels.contains(channel), "{channel:?}");
        }
        if let Some(report) = &opened.import {
            eprintln!("builtin:material reopened: {} samples; {:?}", report.samples, report.warnings);
        }
        // The composite's base color is the imported colors, and the metal cap is metal.
        let colors = &opened.project.colors;
        let mut keys = Vec::new();
        colors.for_each_key(|k| keys.push(k));
        let (mut metal, mut dielectric) = (0, 0);
        for &k in keys.iter().step_by(97) {
            assert_eq!(stack.value_at(colors, Channel::BaseColor, k), colors.get(k).unwrap());
            let m = stack.value_at(colors, Channel::Metallic, k).0[0];
            if m > 0.99 {
                metal += 1;
            } else if m < 0.01 {
                dielectric += 1;
            }
        }
        assert!(metal > 0 && dielectric > 0, "{metal} metal, {dielectric} dielectric samples");
        // The bumps come back from the normal texture as height (painted 0.5 ± 0.4).
        let heights: Vec<f64> = keys.iter().map(|&k| stack.value_at(colors, Channel::Height, k).0[0]).collect();
        let (lo, hi) = heights.iter().fold((1.0f64, 0.0f64), |(lo, hi), &h| (lo.min(h), hi.max(h)));
        assert!(hi - lo > 0.3, "heights span {lo}..{hi}");
        // A plain mesh stays without layers.
        let plain = builtin("bunny").unwrap();
        let export =
            meshcolors_io::export_gltf(&plain.project.colors, "b", &meshcolors_io::ExportOptions::default()).unwrap();
        let opened = open("b.glb", &export.files[0].bytes, &|_| None, &ImportOptions::default()).unwrap();
        assert!(opened.project.layers.is_none());
    }
}
