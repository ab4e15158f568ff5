//! glTF 2.0 reading (`.gltf` with its buffers and images, and `.glb`): every triangle
//! primitive of the default scene, with node transforms applied, merged into one mesh; vertex
//! colors (`COLOR_0`), texture coordinates (`TEXCOORD_n` of the base color texture) and the
//! base color factor and texture of each primitive's material, for baking.

use meshcolors::{DVec3, LinearRgba, srgb_to_linear};

use gltf::accessor::{DataType, Dimensions};
use gltf::texture::WrappingMode;

use crate::error::IoError;
use crate::imported_mesh::{CornerFrame, FaceMaterial, FacePbr, ImportedMesh, Texture, Wrap};

const FORMAT: &str = "glTF";

fn malformed(detail: impl Into<String>) -> IoError {
    IoError::Malformed { format: FORMAT, detail: detail.into() }
}

/// Decodes standard base64 (for `data:` URIs).
fn base64(text: &str) -> Result<Vec<u8>, IoError> {
    let mut out = Vec::with_capacity(text.len() * 3 / 4);
    let (mut acc, mut bits) = (0u32, 0u32);
    for c in text.bytes() {
        let v = match c {
            b'A'..=b'Z' => c - b'A',
            b'a'..=b'z' => c - b'a' + 26,
            b'0'..=b'9' => c - b'0' + 52,
            b'+' | b'-' => 62,
            b'/' | b'_' => 63,
            b'=' | b'\n' | b'\r' | b' ' => continue,
            _ => return Err(malformed("a data URI is not base64")),
        };
        acc = (acc << 6) | u32::from(v);
        bits += 6;
        if bits >= 8 {
            bits -= 8;
            out.push(u8::try_from((acc >> bits) & 0xff).unwrap_or(0));
        }
    }
    Ok(out)
}

/// The bytes a URI names: a `data:` URI or a file that `resolve` provides.
fn load_uri(uri: &str, resolve: &dyn Fn(&str) -> Option<Vec<u8>>) -> Result<Vec<u8>, IoError> {
    if let Some(rest) = uri.strip_prefix("data:") {
        let (_, data) = rest.split_once(";base64,").ok_or_else(|| malformed("only base64 data URIs are supported"))?;
        return base64(data);
    }
    let decoded = crate::uri::percent_decode(uri);
    resolve(&decoded).ok_or_else(|| IoError::Malformed {
        format: FORMAT,
        detail: format!("the file {decoded:?} it refers to is missing"),
    })
}

/// Decodes a PNG or JPEG image of data (a metallic-roughness texture) into a texture, its
/// channels as they are (no sRGB decoding).
pub fn decode_data_texture(bytes: &[u8]) -> Result<Texture, IoError> {
    let image = image::load_from_memory(bytes)
        .map_err(|e| IoError::Malformed { format: "image", detail: e.to_string() })?
        .to_rgba8();
    let (width, height) = image.dimensions();
    if width == 0 || height == 0 {
        return Err(IoError::Malformed { format: "image", detail: "an empty image".into() });
    }
    let texels = image.pixels().map(|p| LinearRgba(p.0.map(|x| f64::from(x) / 255.0))).collect();
    Ok(Texture { width, height, texels, wrap: [Wrap::Repeat; 2] })
}

/// Decodes a PNG or JPEG image into a linear texture (sRGB decoded).
pub fn decode_texture(bytes: &[u8]) -> Result<Texture, IoError> {
    let image = image::load_from_memory(bytes)
        .map_err(|e| IoError::Malformed { format: "image", detail: e.to_string() })?
        .to_rgba8();
    let (width, height) = image.dimensions();
    let texels = image
        .pixels()
        .map(|p| {
            let c = |i: usize| srgb_to_linear(f64::from(p.0[i]) / 255.0);
            LinearRgba::new(c(0), c(1), c(2), f64::from(p.0[3]) / 255.0)
        })
        .collect();
    if width == 0 || height == 0 {
        return Err(IoError::Malformed { format: "image", detail: "an empty image".into() });
    }
    Ok(Texture { width, height, texels, wrap: [Wrap::Repeat; 2] })
}

/// Checks that an accessor can be read without going outside its buffer, and has one of the
/// layouts the reader expects (the `gltf` crate's readers assume both).
fn check_accessor(
    accessor: &gltf::Accessor<'_>,
    buffers: &[Vec<u8>],
    what: &str,
    dimensions: &[Dimensions],
    types: &[DataType],
) -> Result<(), IoError> {
    let index = accessor.index();
    if accessor.sparse().is_some() {
        return Err(IoError::Unsupported { format: FORMAT, detail: format!("sparse accessor {index} ({what})") });
    }
    if !dimensions.contains(&accessor.dimensions()) || !types.contains(&accessor.data_type()) {
        return Err(malformed(format!(
            "accessor {index} ({what}) is {:?} of {:?}, which is not allowed there",
            accessor.dimensions(),
            accessor.data_type()
        )));
    }
    let count = accessor.count();
    if count == 0 {
        return Err(malformed(format!("accessor {index} ({what}) is empty")));
    }
    let view = accessor.view().ok_or_else(|| IoError::Unsupported {
        format: FORMAT,
        detail: format!("accessor {index} ({what}) without a buffer view"),
    })?;
    let size = accessor.size();
    let stride = view.stride().unwrap_or(size);
    if stride < size {
        return Err(malformed(format!(
            "buffer view {} has a stride of {stride} bytes for {size}-byte elements",
            view.index()
        )));
    }
    let buffer_len = buffers.get(view.buffer().index()).map_or(0, Vec::len);
    let view_end = view.offset().checked_add(view.length());
    if view_end.is_none_or(|end| end > buffer_len) {
        return Err(IoError::Truncated {
            format: FORMAT,
            detail: format!("buffer view {} reaches beyond its buffer's {buffer_len} bytes", view.index()),
        });
    }
    let end =
        stride.checked_mul(count - 1).and_then(|x| x.checked_add(size)).and_then(|x| x.checked_add(accessor.offset()));
    if end.is_none_or(|end| end > view.length()) {
        return Err(IoError::Truncated {
            format: FORMAT,
            detail: format!("accessor {index} ({what}) needs more bytes than its buffer view's {}", view.length()),
        });
    }
    Ok(())
}

/// Checks that every index the document uses points at an object that exists (the `gltf`
/// crate's own validation indexes without checking in places), and that images stored in
/// buffer views name their MIME type.
fn check_references(json: &serde_json::Value) -> Result<(), IoError> {
    use serde_json::Value;
    let len = |key: &str| json[key].as_array().map_or(0, Vec::len);
    let counts: Vec<(&str, usize)> = [
        "accessors",
        "bufferViews",
        "buffers",
        "materials",
        "meshes",
        "nodes",
        "images",
        "samplers",
        "textures",
        "scenes",
        "skins",
        "cameras",
    ]
    .iter()
    .map(|k| (*k, len(k)))
    .collect();
    let count = |key: &str| counts.iter().find(|(k, _)| *k == key).map_or(0, |(_, n)| *n);
    let check = |v: &Value, target: &str, what: &str| -> Result<(), IoError> {
        match v {
            Value::Null => Ok(()),
            Value::Number(n) if n.as_u64().is_some_and(|i| i < count(target) as u64) => Ok(()),
            other => Err(malformed(format!("{what} refers to {target}[{other}], but there are {}", count(target)))),
        }
    };
    let items = |key: &str| json[key].as_array().cloned().unwrap_or_default();
    for (i, m) in items("meshes").iter().enumerate() {
        for (j, p) in m["primitives"].as_array().into_iter().flatten().enumerate() {
            let what = format!("mesh {i} primitive {j}");
            for (_, a) in p["attributes"].as_object().into_iter().flatten() {
                check(a, "accessors", &what)?;
            }
            check(&p["indices"], "accessors", &what)?;
            check(&p["material"], "materials", &what)?;
            for t in p["targets"].as_array().into_iter().flatten() {
                for (_, a) in t.as_object().into_iter().flatten() {
                    check(a, "accessors", &what)?;
                }
            }
        }
    }
    for (i, a) in items("accessors").iter().enumerate() {
        check(&a["bufferView"], "bufferViews", &format!("accessor {i}"))?;
        check(&a["sparse"]["indices"]["bufferView"], "bufferViews", &format!("accessor {i}"))?;
        check(&a["sparse"]["values"]["bufferView"], "bufferViews", &format!("accessor {i}"))?;
    }
    for (i, v) in items("bufferViews").iter().enumerate() {
        check(&v["buffer"], "buffers", &format!("buffer view {i}"))?;
    }
    for (i, n) in items("nodes").iter().enumerate() {
        let what = format!("node {i}");
        check(&n["mesh"], "meshes", &what)?;
        check(&n["skin"], "skins", &what)?;
        check(&n["camera"], "cameras", &what)?;
        for c in n["children"].as_array().into_iter().flatten() {
            check(c, "nodes", &what)?;
        }
    }
    for (i, sc) in items("scenes").iter().enumerate() {
        for n in sc["nodes"].as_array().into_iter().flatten() {
            check(n, "nodes", &format!("scene {i}"))?;
        }
    }
    check(&json["scene"], "scenes", "the default scene")?;
    for (i, im) in items("images").iter().enumerate() {
        check(&im["bufferView"], "bufferViews", &format!("image {i}"))?;
        if !im["bufferView"].is_null() && !im["mimeType"].is_string() {
            return Err(malformed(format!("image {i} is in a buffer view but has no mimeType")));
        }
        if im["bufferView"].is_null() && !im["uri"].is_string() {
            return Err(malformed(format!("image {i} has neither a uri nor a buffer view")));
        }
    }
    for (i, t) in items("textures").iter().enumerate() {
        check(&t["source"], "images", &format!("texture {i}"))?;
        check(&t["sampler"], "samplers", &format!("texture {i}"))?;
    }
    for (i, m) in items("materials").iter().enumerate() {
        let what = format!("material {i}");
        let pbr = &m["pbrMetallicRoughness"];
        for t in [
            &pbr["baseColorTexture"],
            &pbr["metallicRoughnessTexture"],
            &m["normalTexture"],
            &m["occlusionTexture"],
            &m["emissiveTexture"],
        ] {
            check(&t["index"], "textures", &what)?;
        }
    }
    Ok(())
}

/// What to read from a glTF file.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct GltfOptions {
    /// Read only the glTF mesh with this index (all nodes that use it); `None` merges every
    /// mesh of the default scene.
    pub mesh: Option<usize>,
}

/// Reads a glTF or GLB file, merging every mesh of its default scene; `resolve` returns the
/// bytes of a file it refers to by relative URI.
pub fn read_gltf(bytes: &[u8], resolve: &dyn Fn(&str) -> Option<Vec<u8>>) -> Result<ImportedMesh, IoError> {
    read_gltf_with(bytes, resolve, GltfOptions::default())
}

/// Reads a glTF or GLB file with options.
pub fn read_gltf_with(
    bytes: &[u8],
    resolve: &dyn Fn(&str) -> Option<Vec<u8>>,
    options: GltfOptions,
) -> Result<ImportedMesh, IoError> {
    // The container's own checks give a clearer message than the parser's, and the index
    // checks keep the `gltf` crate's validation from panicking on out-of-range references.
    let json = if bytes.starts_with(b"glTF") {
        crate::glb::read_glb(bytes)?.json
    } else {
        serde_json::from_slice(bytes).map_err(|e| malformed(format!("not glTF JSON: {e}")))?
    };
    check_references(&json)?;
    let gltf = gltf::Gltf::from_slice(bytes).map_err(|e| malformed(e.to_string()))?;
    let buffers = load_buffers(&gltf, resolve)?;
    let scene =
        gltf.document.default_scene().or_else(|| gltf.document.scenes().next()).ok_or_else(|| malformed("no scene"))?;
    let mut merged = Merged::default();
    let mut stack: Vec<(gltf::Node<'_>, glam::DMat4)> = scene.nodes().map(|n| (n, glam::DMat4::IDENTITY)).collect();
    let mut visited = 0usize;
    while let Some((node, parent)) = stack.pop() {
        visited += 1;
        if visited > 100_000 {
            return Err(malformed("the node hierarchy is too deep or cyclic"));
        }
        let local = glam::DMat4::from_cols_array_2d(&node.transform().matrix().map(|c| c.map(f64::from)));
        let world = parent * local;
        for child in node.children() {
            stack.push((child, world));
        }
        let Some(gmesh) = node.mesh() else { continue };
        if options.mesh.is_some_and(|m| m != gmesh.index()) {
            continue;
        }
        for primitive in gmesh.primitives() {
            if primitive.mode() != gltf::mesh::Mode::Triangles {
                continue;
            }
            check_primitive_accessors(&primitive, &buffers)?;
            merged.add_primitive(&primitive, world, &buffers, resolve)?;
        }
    }
    merged.finish()
}

/// Every buffer's bytes: the GLB's binary chunk or the file its URI names, at least as long
/// as the buffer says.
fn load_buffers(gltf: &gltf::Gltf, resolve: &dyn Fn(&str) -> Option<Vec<u8>>) -> Result<Vec<Vec<u8>>, IoError> {
    let mut buffers: Vec<Vec<u8>> = Vec::new();
    for buffer in gltf.document.buffers() {
        let data = match buffer.source() {
            gltf::buffer::Source::Bin => {
                gltf.blob.clone().ok_or_else(|| malformed("a GLB buffer without its binary chunk"))?
            }
            gltf::buffer::Source::Uri(uri) => load_uri(uri, resolve)?,
        };
        if data.len() < buffer.length() {
            return Err(IoError::Truncated {
                format: FORMAT,
                detail: format!("buffer {} has {} of its {} bytes", buffer.index(), data.len(), buffer.length()),
            });
        }
        buffers.push(data);
    }
    Ok(buffers)
}

/// The accessors a triangle primitive is read from have the types glTF allows and lie inside
/// their buffers (the reader would panic or read garbage otherwise).
fn check_primitive_accessors(primitive: &gltf::Primitive<'_>, buffers: &[Vec<u8>]) -> Result<(), IoError> {
    let check = |semantic: &gltf::Semantic, what: &str, dims: &[Dimensions], types: &[DataType]| {
        primitive.get(semantic).map_or(Ok(()), |a| check_accessor(&a, buffers, what, dims, types))
    };
    check(&gltf::Semantic::Positions, "POSITION", &[Dimensions::Vec3], &[DataType::F32])?;
    check(&gltf::Semantic::Normals, "NORMAL", &[Dimensions::Vec3], &[DataType::F32])?;
    check(
        &gltf::Semantic::Colors(0),
        "COLOR_0",
        &[Dimensions::Vec3, Dimensions::Vec4],
        &[DataType::U8, DataType::U16, DataType::F32],
    )?;
    if let Some(a) = primitive.indices() {
        check_accessor(&a, buffers, "indices", &[Dimensions::Scalar], &[DataType::U8, DataType::U16, DataType::U32])?;
    }
    let material = primitive.material();
    let pbr = material.pbr_metallic_roughness();
    for info in
        [pbr.base_color_texture(), pbr.metallic_roughness_texture(), material.emissive_texture()].iter().flatten()
    {
        check(
            &gltf::Semantic::TexCoords(info.tex_coord()),
            "TEXCOORD",
            &[Dimensions::Vec2],
            &[DataType::F32, DataType::U8, DataType::U16],
        )?;
    }
    Ok(())
}

/// The primitives read so far, merged into one mesh in world space.
#[derive(Default)]
struct Merged {
    mesh: ImportedMesh,
    /// Per vertex (white where a primitive has none).
    colors: Vec<LinearRgba>,
    /// Whether any primitive had `COLOR_0`.
    any_color: bool,
    /// Per face, its corners' base-color texture coordinates.
    uvs: Vec<[[f64; 2]; 3]>,
    /// Per face.
    materials: Vec<FaceMaterial>,
    /// (glTF image index, decoded as data) → index in `mesh.textures` (each decoded once).
    texture_of_image: std::collections::HashMap<(usize, bool), u32>,
    /// Per face, its corners' tangent frames (zeros without a normal texture).
    frames: Vec<[CornerFrame; 3]>,
    /// Whether any face has a normal texture.
    any_frames: bool,
}

impl Merged {
    /// Adds a triangle primitive (its accessors checked) placed by `world`.
    fn add_primitive(
        &mut self,
        primitive: &gltf::Primitive<'_>,
        world: glam::DMat4,
        buffers: &[Vec<u8>],
        resolve: &dyn Fn(&str) -> Option<Vec<u8>>,
    ) -> Result<(), IoError> {
        let normal_matrix = glam::DMat3::from_mat4(world).inverse().transpose();
        let reader = primitive.reader(|b| buffers.get(b.index()).map(Vec::as_slice));
        let positions: Vec<[f32; 3]> =
            reader.read_positions().ok_or_else(|| malformed("a primitive without positions"))?.collect();
        let base = u32::try_from(self.mesh.positions.len()).map_err(|_| malformed("too many vertices"))?;
        for p in &positions {
            self.mesh.positions.push(world.transform_point3(DVec3::new(
                f64::from(p[0]),
                f64::from(p[1]),
                f64::from(p[2]),
            )));
        }
        let prim_colors: Option<Vec<[f32; 4]>> = reader.read_colors(0).map(|c| c.into_rgba_f32().collect());
        match &prim_colors {
            Some(c) if c.len() == positions.len() => {
                self.any_color = true;
                self.colors.extend(
                    c.iter()
                        .map(|c| LinearRgba::new(f64::from(c[0]), f64::from(c[1]), f64::from(c[2]), f64::from(c[3]))),
                );
            }
            _ => self.colors.extend(std::iter::repeat_n(LinearRgba::new(1.0, 1.0, 1.0, 1.0), positions.len())),
        }
        // Normals are kept only while every primitive has them.
        let to_world = |n: &[f32; 3]| {
            (normal_matrix * DVec3::new(f64::from(n[0]), f64::from(n[1]), f64::from(n[2]))).normalize_or(DVec3::Z)
        };
        let normals: Option<Vec<[f32; 3]>> = reader.read_normals().map(Iterator::collect);
        let prim_normals: Option<Vec<DVec3>> =
            normals.as_ref().filter(|n| n.len() == positions.len()).map(|n| n.iter().map(to_world).collect());
        match (&mut self.mesh.normals, normals) {
            (Some(all), Some(n)) if n.len() == positions.len() => all.extend(n.iter().map(to_world)),
            (None, Some(n)) if base == 0 && n.len() == positions.len() => {
                self.mesh.normals = Some(n.iter().map(to_world).collect());
            }
            _ => self.mesh.normals = None,
        }
        let count = u32::try_from(positions.len()).map_err(|_| malformed("too many vertices"))?;
        let indices: Vec<u32> = match reader.read_indices() {
            Some(i) => i.into_u32().collect(),
            None => (0..count).collect(),
        };
        if !indices.len().is_multiple_of(3) {
            return Err(malformed(format!("a triangle primitive has {} indices", indices.len())));
        }
        if let Some(&bad) = indices.iter().find(|&&i| i >= count) {
            return Err(malformed(format!("index {bad} is beyond the primitive's {count} vertices")));
        }
        // Material: base color factor and texture (with its texture coordinate set).
        let pbr = primitive.material().pbr_metallic_roughness();
        let f = pbr.base_color_factor();
        let factor = LinearRgba::new(f64::from(f[0]), f64::from(f[1]), f64::from(f[2]), f64::from(f[3]));
        let mut texture = None;
        let mut prim_uvs: Option<Vec<[f32; 2]>> = None;
        let mut uv_set = None;
        if let Some(info) = pbr.base_color_texture() {
            prim_uvs = reader.read_tex_coords(info.tex_coord()).map(|t| t.into_f32().collect());
            uv_set = Some(info.tex_coord());
            let id = self.texture_of(&info.texture(), buffers, resolve, false)?;
            texture = prim_uvs.as_ref().filter(|t| t.len() == positions.len()).map(|_| id);
        }
        // The metallic-roughness channels: factors, and textures through the base color's
        // texture coordinates (without a base-color texture, through their own).
        let material = primitive.material();
        let mut face_pbr = FacePbr {
            factors: [f64::from(pbr.roughness_factor()), f64::from(pbr.metallic_factor())],
            metallic_roughness: None,
            emissive: material.emissive_factor().map(f64::from),
            emissive_texture: None,
            normal_texture: None,
            normal_scale: 1.0,
        };
        for (info, data) in [(pbr.metallic_roughness_texture(), true), (material.emissive_texture(), false)] {
            let Some(info) = info else { continue };
            if uv_set.is_none() {
                prim_uvs = reader.read_tex_coords(info.tex_coord()).map(|t| t.into_f32().collect());
                uv_set = Some(info.tex_coord());
            }
            if uv_set != Some(info.tex_coord()) {
                self.mesh.warnings.push(format!(
                    "a {} texture on TEXCOORD_{} beside a base color on TEXCOORD_{} was not baked (one set of texture coordinates per material)",
                    if data { "metallic-roughness" } else { "emissive" },
                    info.tex_coord(),
                    uv_set.unwrap_or(0)
                ));
                continue;
            }
            let id = self.texture_of(&info.texture(), buffers, resolve, data)?;
            let id = prim_uvs.as_ref().filter(|t| t.len() == positions.len()).map(|_| id);
            if data {
                face_pbr.metallic_roughness = id;
            } else {
                face_pbr.emissive_texture = id;
            }
        }
        let mut vertex_frames = None;
        if let Some(info) = material.normal_texture() {
            if uv_set.is_none() {
                prim_uvs = reader.read_tex_coords(info.tex_coord()).map(|t| t.into_f32().collect());
                uv_set = Some(info.tex_coord());
            }
            match prim_uvs.as_ref().filter(|t| t.len() == positions.len()) {
                Some(uvs) if uv_set == Some(info.tex_coord()) => {
                    face_pbr.normal_texture = Some(self.texture_of(&info.texture(), buffers, resolve, true)?);
                    face_pbr.normal_scale = f64::from(info.scale());
                    let world_positions = &self.mesh.positions[base as usize..];
                    let tangents: Option<Vec<[f32; 4]>> =
                        reader.read_tangents().map(Iterator::collect).filter(|t: &Vec<_>| t.len() == positions.len());
                    vertex_frames = Some(vertex_frames_of(
                        world_positions,
                        prim_normals.as_deref(),
                        tangents.as_deref(),
                        uvs,
                        &indices,
                        glam::DMat3::from_mat4(world),
                    ));
                    self.any_frames = true;
                }
                _ => self.mesh.warnings.push(format!(
                    "a normal texture on TEXCOORD_{} beside other textures on TEXCOORD_{} (or without coordinates) was not baked",
                    info.tex_coord(),
                    uv_set.unwrap_or(0)
                )),
            }
        }
        for tri in indices.chunks_exact(3) {
            self.mesh.faces.push([base + tri[0], base + tri[1], base + tri[2]]);
            let uv = |i: u32| {
                prim_uvs
                    .as_ref()
                    .and_then(|t| t.get(i as usize))
                    .map_or([0.0, 0.0], |t| [f64::from(t[0]), f64::from(t[1])])
            };
            self.uvs.push([uv(tri[0]), uv(tri[1]), uv(tri[2])]);
            self.materials.push(FaceMaterial { factor, texture, pbr: Some(face_pbr) });
            self.frames.push(vertex_frames.as_ref().map_or([CornerFrame::default(); 3], |f: &Vec<CornerFrame>| {
                [f[tri[0] as usize], f[tri[1] as usize], f[tri[2] as usize]]
            }));
        }
        Ok(())
    }

    /// The index in `mesh.textures` of `texture`'s image, decoded (with the sampler's wrap
    /// modes; sRGB colors, or linear `data`) the first time it is met.
    fn texture_of(
        &mut self,
        texture: &gltf::Texture<'_>,
        buffers: &[Vec<u8>],
        resolve: &dyn Fn(&str) -> Option<Vec<u8>>,
        data_texture: bool,
    ) -> Result<u32, IoError> {
        let image = texture.source();
        if let Some(&id) = self.texture_of_image.get(&(image.index(), data_texture)) {
            return Ok(id);
        }
        let bytes = match image.source() {
            gltf::image::Source::View { view, .. } => {
                let b = buffers.get(view.buffer().index()).ok_or_else(|| malformed("an image in a missing buffer"))?;
                b.get(view.offset()..view.offset() + view.length())
                    .ok_or_else(|| malformed("an image outside its buffer"))?
                    .to_vec()
            }
            gltf::image::Source::Uri { uri, .. } => load_uri(uri, resolve)?,
        };
        let id = u32::try_from(self.mesh.textures.len()).map_err(|_| malformed("too many textures"))?;
        let mut decoded = if data_texture { decode_data_texture(&bytes)? } else { decode_texture(&bytes)? };
        let sampler = texture.sampler();
        decoded.wrap = [sampler.wrap_s(), sampler.wrap_t()].map(|w| match w {
            WrappingMode::ClampToEdge => Wrap::Clamp,
            WrappingMode::MirroredRepeat => Wrap::Mirror,
            WrappingMode::Repeat => Wrap::Repeat,
        });
        self.mesh.textures.push(decoded);
        self.texture_of_image.insert((image.index(), data_texture), id);
        Ok(id)
    }

    /// The merged mesh (an error when no triangle was read).
    fn finish(mut self) -> Result<ImportedMesh, IoError> {
        if self.mesh.faces.is_empty() {
            return Err(malformed("no triangles in the default scene"));
        }
        if self.any_color {
            self.mesh.colors = Some(self.colors);
        }
        let textured = |m: &FaceMaterial| {
            m.texture.is_some()
                || m.pbr.is_some_and(|p| {
                    p.metallic_roughness.is_some() || p.emissive_texture.is_some() || p.normal_texture.is_some()
                })
        };
        if self.any_frames {
            self.mesh.corner_frames = Some(self.frames);
        }
        if self.materials.iter().any(textured) {
            self.mesh.corner_uvs = Some(self.uvs);
        }
        self.mesh.face_materials = Some(self.materials);
        Ok(self.mesh)
    }
}

/// Each vertex's tangent frame in world space (`linear`: the node's transform without its
/// translation): the file's `NORMAL` (else the mean of its faces' normals) and `TANGENT`
/// (carried by `linear`, its sign flipped by a mirroring one), or where the file has no
/// tangents, ones made from the texture coordinates as glTF asks: the sum of the vertex's
/// triangles' dP/du made perpendicular to the normal, the sign from whether their −dP/dv (up
/// the image) lies along N × T. (A per-vertex approximation of `MikkTSpace`, which splits
/// vertices further where triangles' frames disagree.)
fn vertex_frames_of(
    positions: &[DVec3],
    normals: Option<&[DVec3]>,
    tangents: Option<&[[f32; 4]]>,
    uvs: &[[f32; 2]],
    indices: &[u32],
    linear: glam::DMat3,
) -> Vec<CornerFrame> {
    let n = uvs.len();
    let mut face_normals = vec![DVec3::ZERO; n];
    let (mut du, mut dv) = (vec![DVec3::ZERO; n], vec![DVec3::ZERO; n]);
    for tri in indices.chunks_exact(3) {
        let [a, b, c] = [tri[0], tri[1], tri[2]].map(|i| i as usize);
        let (e1, e2) = (positions[b] - positions[a], positions[c] - positions[a]);
        let uv = |i: usize| [f64::from(uvs[i][0]), f64::from(uvs[i][1])];
        let (ua, ub, uc) = (uv(a), uv(b), uv(c));
        let (du1, dv1, du2, dv2) = (ub[0] - ua[0], ub[1] - ua[1], uc[0] - ua[0], uc[1] - ua[1]);
        let det = du1 * dv2 - du2 * dv1;
        let area_normal = e1.cross(e2);
        for v in [a, b, c] {
            face_normals[v] += area_normal;
        }
        if det.abs() > 1e-20 && det.is_finite() {
            let (t, s) = ((e1 * dv2 - e2 * dv1) / det, (e2 * du1 - e1 * du2) / det);
            for v in [a, b, c] {
                du[v] += t;
                dv[v] += s;
            }
        }
    }
    let mirror = if linear.determinant() < 0.0 { -1.0 } else { 1.0 };
    (0..n)
        .map(|v| {
            let normal = normals.map_or(face_normals[v], |n| n[v]).normalize_or(DVec3::Z);
            let (tangent, sign) = match tangents {
                Some(t) => {
                    let t = t[v];
                    let dir = linear * DVec3::new(f64::from(t[0]), f64::from(t[1]), f64::from(t[2]));
                    (dir, if t[3] < 0.0 { -mirror } else { mirror })
                }
                None => (du[v], if normal.cross(du[v]).dot(-dv[v]) < 0.0 { -1.0 } else { 1.0 }),
            };
            let tangent = (tangent - normal * normal.dot(tangent)).normalize_or(normal.any_orthonormal_vector());
            CornerFrame { normal, tangent, sign }
        })
        .collect()
}
