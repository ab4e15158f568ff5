//! Wavefront OBJ reading: `v` (with optional per-vertex colors `v x y z r g b`), `vt`, `vn`,
//! and `f` with any of `v`, `v/vt`, `v//vn`, `v/vt/vn` (negative indices count from the end),
//! polygons fan-triangulated. Groups, objects, materials and smoothing are read past; the
//! texture coordinates are kept per face corner for baking. With [`read_obj_with`], the
//! `mtllib` files are read too: each material's `Kd` (taken as linear) and `map_Kd` texture
//! become the faces' base color for baking (OBJ's `v = 0` is the image's bottom row).
//!
//! Files as other tools write them load, with warnings ([`ImportedMesh::warnings`]) for what
//! was skipped: a missing or unreadable material file (its faces get the default material) or
//! texture (the material's `Kd` alone); several files on one `mtllib` line; paths with
//! backslashes; texture paths relative to the MTL file's folder (then, as other readers do, the
//! file name beside the MTL and beside the OBJ); faces that reference texture coordinates or
//! normals when the file defines none of that kind (the attribute is dropped). An index beyond
//! what the file does define stays an error.

use meshcolors::{DVec3, LinearRgba, srgb_to_linear};

use crate::error::IoError;
use crate::gltf_read::decode_texture;
use crate::imported_mesh::{FaceMaterial, ImportedMesh};

const FORMAT: &str = "OBJ";

fn malformed(line: usize, detail: impl Into<String>) -> IoError {
    IoError::Malformed { format: FORMAT, detail: format!("line {line}: {}", detail.into()) }
}

fn number(line: usize, word: Option<&str>, what: &str) -> Result<f64, IoError> {
    let w = word.ok_or_else(|| malformed(line, format!("missing {what}")))?;
    w.parse::<f64>().map_err(|_| malformed(line, format!("{w:?} is not a number ({what})")))
}

/// Resolves a 1-based (or negative, from the end) OBJ index against `count` elements.
fn index(line: usize, word: &str, count: usize, what: &str) -> Result<u32, IoError> {
    let i: i64 = word.parse().map_err(|_| malformed(line, format!("{word:?} is not a {what} index")))?;
    let count_i = i64::try_from(count).unwrap_or(i64::MAX);
    let resolved = if i > 0 {
        i - 1
    } else if i < 0 {
        count_i + i
    } else {
        -1
    };
    if resolved < 0 || resolved >= count_i {
        return Err(malformed(line, format!("{what} index {i} is out of range (there are {count} so far)")));
    }
    u32::try_from(resolved).map_err(|_| malformed(line, "index too large"))
}

/// A material of an MTL file.
#[derive(Debug, Clone)]
struct Material {
    name: String,
    factor: LinearRgba,
    texture: Option<String>,
    /// The MTL file it came from (texture paths are relative to its folder).
    file: String,
}

fn read_mtl(text: &str, file: &str) -> Result<Vec<Material>, IoError> {
    let mut out: Vec<Material> = Vec::new();
    for (n, raw) in text.lines().enumerate() {
        let line = n + 1;
        let content = raw.split('#').next().unwrap_or("");
        let mut words = content.split_whitespace();
        match words.next() {
            Some("newmtl") => out.push(Material {
                name: words.collect::<Vec<_>>().join(" "),
                factor: LinearRgba::new(1.0, 1.0, 1.0, 1.0),
                texture: None,
                file: file.to_string(),
            }),
            Some("Kd") => {
                let c = [
                    number(line, words.next(), "red")?,
                    number(line, words.next(), "green")?,
                    number(line, words.next(), "blue")?,
                ];
                if let Some(m) = out.last_mut() {
                    m.factor = LinearRgba::new(c[0], c[1], c[2], m.factor.0[3]);
                }
            }
            Some("d") => {
                let d = number(line, words.next(), "dissolve")?;
                if let Some(m) = out.last_mut() {
                    m.factor.0[3] = d;
                }
            }
            Some("map_Kd") => {
                // Options (`-s 1 1 1`, ...) come first; the file name is the last word.
                if let (Some(m), Some(file)) = (out.last_mut(), words.last()) {
                    m.texture = Some(file.to_string());
                }
            }
            _ => {}
        }
    }
    Ok(out)
}

/// `path` with `/` separators, `.` segments dropped and `a/..` folded (a leading `..` stays).
fn normalize_path(path: &str) -> String {
    let mut parts: Vec<&str> = Vec::new();
    let unified = path.replace('\\', "/");
    for part in unified.split('/') {
        match part {
            "" | "." => {}
            ".." if parts.last().is_some_and(|p| *p != "..") => {
                parts.pop();
            }
            _ => parts.push(part),
        }
    }
    let joined = parts.join("/");
    if unified.starts_with('/') { format!("/{joined}") } else { joined }
}

/// The folder part of a normalised relative path (`""` for none).
fn folder(path: &str) -> &str {
    path.rsplit_once('/').map_or("", |(dir, _)| dir)
}

/// The last segment of a path.
fn file_name(path: &str) -> &str {
    path.rsplit('/').next().unwrap_or(path)
}

/// Where a texture named `written` in the MTL file `mtl` may be, in the order tried: beside
/// the MTL (the rule), as written (relative to the OBJ), its file name beside the MTL and
/// beside the OBJ (for absolute paths from another machine).
fn texture_candidates(mtl: &str, written: &str) -> Vec<String> {
    let written = normalize_path(written);
    let dir = folder(mtl);
    let beside_mtl =
        |name: &str| if dir.is_empty() { name.to_string() } else { normalize_path(&format!("{dir}/{name}")) };
    let absolute = written.starts_with('/') || written.as_bytes().get(1) == Some(&b':');
    let mut out = Vec::new();
    if !absolute {
        out.push(beside_mtl(&written));
        out.push(written.clone());
    }
    out.push(beside_mtl(file_name(&written)));
    out.push(file_name(&written).to_string());
    let mut unique: Vec<String> = Vec::with_capacity(out.len());
    for c in out {
        if !unique.contains(&c) {
            unique.push(c);
        }
    }
    unique
}

/// The files a `mtllib` line names: the whole rest of the line when that file exists (a
/// name with spaces), else each word.
fn mtllib_files(words: &[&str], resolve: &dyn Fn(&str) -> Option<Vec<u8>>) -> Vec<(String, Option<Vec<u8>>)> {
    let whole = normalize_path(&words.join(" "));
    if words.len() > 1
        && let Some(bytes) = resolve(&whole)
    {
        return vec![(whole, Some(bytes))];
    }
    words
        .iter()
        .map(|w| {
            let name = normalize_path(w);
            let bytes = resolve(&name);
            (name, bytes)
        })
        .collect()
}

/// Reads an OBJ file from its text, without materials.
pub fn read_obj(text: &str) -> Result<ImportedMesh, IoError> {
    read_obj_with(text, &|_| None)
}

/// Reads an OBJ file from its text; `resolve` returns the bytes of the files it refers to
/// (`mtllib` files and their textures), by relative path with `/` separators. What cannot be
/// found or read is skipped with a warning in [`ImportedMesh::warnings`]; a malformed line
/// or an index beyond what the file defines is an error.
pub fn read_obj_with(text: &str, resolve: &dyn Fn(&str) -> Option<Vec<u8>>) -> Result<ImportedMesh, IoError> {
    let mut obj = ObjState::new();
    for (n, raw) in text.lines().enumerate() {
        let line = n + 1;
        let content = raw.split('#').next().unwrap_or("");
        let mut words = content.split_whitespace();
        match words.next() {
            Some("v") => obj.vertex(line, words)?,
            Some("mtllib") => obj.mtllib(line, &words.collect::<Vec<_>>(), resolve),
            Some("usemtl") => obj.usemtl(line, words.collect::<Vec<_>>().join(" ")),
            Some("vt") => obj.uvs.push([
                number(line, words.next(), "u")?,
                words.next().map_or(Ok(0.0), |w| number(line, Some(w), "v"))?,
            ]),
            Some("vn") => obj.normals.push(DVec3::new(
                number(line, words.next(), "x")?,
                number(line, words.next(), "y")?,
                number(line, words.next(), "z")?,
            )),
            Some("f") => obj.face(line, words)?,
            _ => {}
        }
    }
    obj.finish(resolve)
}

/// What an OBJ file has said so far, line by line.
struct ObjState {
    mesh: ImportedMesh,
    materials: Vec<Material>,
    /// The material `usemtl` chose (`None`: undefined or none yet).
    current: Option<usize>,
    /// Per face.
    face_material: Vec<Option<usize>>,
    /// Per face: whether all its corners have texture coordinates.
    face_has_uv: Vec<bool>,
    /// Per vertex (white where a `v` line has none).
    colors: Vec<LinearRgba>,
    any_color: bool,
    /// `vt` and `vn` lines.
    uvs: Vec<[f64; 2]>,
    normals: Vec<DVec3>,
    /// Per face, its corners' texture coordinates (zero where it has none).
    corner_uvs: Vec<[[f64; 2]; 3]>,
    all_faces_have_uvs: bool,
    /// Per vertex: the first normal a face gave it.
    vertex_normals: Vec<Option<DVec3>>,
    /// `usemtl` names not defined (warned about once each).
    unknown_materials: Vec<String>,
    /// Faces whose texture coordinates / normals were dropped (the file defines none), with
    /// the first line.
    dropped_uvs: (usize, usize),
    dropped_normals: (usize, usize),
}

impl ObjState {
    fn new() -> Self {
        Self {
            mesh: ImportedMesh::default(),
            materials: Vec::new(),
            current: None,
            face_material: Vec::new(),
            face_has_uv: Vec::new(),
            colors: Vec::new(),
            any_color: false,
            uvs: Vec::new(),
            normals: Vec::new(),
            corner_uvs: Vec::new(),
            all_faces_have_uvs: true,
            vertex_normals: Vec::new(),
            unknown_materials: Vec::new(),
            dropped_uvs: (0, 0),
            dropped_normals: (0, 0),
        }
    }

    /// A `v` line: a position, and an sRGB color when three more numbers follow.
    fn vertex(&mut self, line: usize, mut words: std::str::SplitWhitespace<'_>) -> Result<(), IoError> {
        let p = DVec3::new(
            number(line, words.next(), "x")?,
            number(line, words.next(), "y")?,
            number(line, words.next(), "z")?,
        );
        self.mesh.positions.push(p);
        self.vertex_normals.push(None);
        let rest: Vec<&str> = words.collect();
        if rest.len() >= 3 {
            let c = [
                number(line, Some(rest[0]), "red")?,
                number(line, Some(rest[1]), "green")?,
                number(line, Some(rest[2]), "blue")?,
            ];
            self.colors.push(LinearRgba::new(srgb_to_linear(c[0]), srgb_to_linear(c[1]), srgb_to_linear(c[2]), 1.0));
            self.any_color = true;
        } else {
            self.colors.push(LinearRgba::new(1.0, 1.0, 1.0, 1.0));
        }
        Ok(())
    }

    /// A `mtllib` line: the materials of the files it names (a missing or unreadable file is
    /// a warning, its materials the default).
    fn mtllib(&mut self, line: usize, names: &[&str], resolve: &dyn Fn(&str) -> Option<Vec<u8>>) {
        for (file, bytes) in mtllib_files(names, resolve) {
            let Some(bytes) = bytes else {
                self.mesh
                    .warnings
                    .push(format!("line {line}: the material file {file:?} is missing; its materials are the default"));
                continue;
            };
            match read_mtl(&String::from_utf8_lossy(&bytes), &file) {
                Ok(list) => self.materials.extend(list),
                Err(e) => self.mesh.warnings.push(format!(
                    "line {line}: the material file {file:?} could not be read ({e}); its materials are the default"
                )),
            }
        }
    }

    /// A `usemtl` line: the material of the faces that follow.
    fn usemtl(&mut self, line: usize, name: String) {
        self.current = self.materials.iter().position(|m| m.name == name);
        if self.current.is_none() && !self.unknown_materials.contains(&name) {
            self.mesh.warnings.push(format!("line {line}: material {name:?} is not defined; the default is used"));
            self.unknown_materials.push(name);
        }
    }

    /// An `f` line: a polygon of `v`, `v/vt`, `v//vn` or `v/vt/vn` corners, fan-triangulated.
    fn face(&mut self, line: usize, words: std::str::SplitWhitespace<'_>) -> Result<(), IoError> {
        let mut poly: Vec<(u32, Option<u32>)> = Vec::new();
        let (mut uv_dropped, mut normal_dropped) = (false, false);
        for w in words {
            let mut parts = w.split('/');
            let v = index(line, parts.next().unwrap_or(""), self.mesh.positions.len(), "vertex")?;
            let vt = match parts.next() {
                Some("") | None => None,
                // None defined at all: drop the attribute (a writer's habit), with a warning.
                Some(_) if self.uvs.is_empty() => {
                    uv_dropped = true;
                    None
                }
                Some(t) => Some(index(line, t, self.uvs.len(), "texture coordinate")?),
            };
            if let Some(vn) = parts.next().filter(|s| !s.is_empty()) {
                if self.normals.is_empty() {
                    normal_dropped = true;
                } else {
                    let k = index(line, vn, self.normals.len(), "normal")?;
                    self.vertex_normals[v as usize].get_or_insert(self.normals[k as usize]);
                }
            }
            poly.push((v, vt));
        }
        for (dropped, happened) in [(&mut self.dropped_uvs, uv_dropped), (&mut self.dropped_normals, normal_dropped)] {
            if happened {
                if dropped.0 == 0 {
                    dropped.1 = line;
                }
                dropped.0 += 1;
            }
        }
        if poly.len() < 3 {
            return Err(malformed(line, format!("a face needs three vertices, this one has {}", poly.len())));
        }
        for i in 1..poly.len() - 1 {
            let corners = [poly[0], poly[i], poly[i + 1]];
            self.mesh.faces.push(corners.map(|c| c.0));
            self.face_material.push(self.current);
            if corners.iter().all(|c| c.1.is_some()) {
                self.corner_uvs.push(corners.map(|c| self.uvs[c.1.unwrap_or(0) as usize]));
                self.face_has_uv.push(true);
            } else {
                self.face_has_uv.push(false);
                self.all_faces_have_uvs = false;
                self.corner_uvs.push([[0.0; 2]; 3]);
            }
        }
        Ok(())
    }

    /// The mesh: warnings for what was dropped, colors and normals where every vertex has
    /// them, the materials' textures decoded, texture coordinates flipped to glTF's origin.
    fn finish(mut self, resolve: &dyn Fn(&str) -> Option<Vec<u8>>) -> Result<ImportedMesh, IoError> {
        if self.mesh.positions.is_empty() {
            return Err(IoError::Malformed { format: FORMAT, detail: "no vertices".into() });
        }
        for ((count, first), what) in [(self.dropped_uvs, "texture coordinates"), (self.dropped_normals, "normals")] {
            if count > 0 {
                self.mesh.warnings.push(format!(
                    "{count} faces (the first on line {first}) reference {what}, and the file defines none: dropped"
                ));
            }
        }
        if self.any_color {
            self.mesh.colors = Some(std::mem::take(&mut self.colors));
        }
        if self.vertex_normals.iter().all(Option::is_some) && !self.vertex_normals.is_empty() {
            self.mesh.normals = Some(self.vertex_normals.iter().map(|n| n.unwrap_or(DVec3::Z)).collect());
        }
        // Materials: textures are decoded once each; faces without a material are white.
        if !self.materials.is_empty() {
            let texture_ids = self.material_textures(resolve)?;
            let white = FaceMaterial { factor: LinearRgba::new(1.0, 1.0, 1.0, 1.0), texture: None, pbr: None };
            let materials = &self.materials;
            self.mesh.face_materials = Some(
                self.face_material
                    .iter()
                    .zip(&self.face_has_uv)
                    .map(|(m, &has_uv)| {
                        m.map_or(white, |i| FaceMaterial {
                            factor: materials[i].factor,
                            // A textured face without coordinates cannot be baked: it keeps the factor.
                            texture: texture_ids[i].filter(|_| has_uv),
                            pbr: None,
                        })
                    })
                    .collect(),
            );
        }
        let textured = self.mesh.face_materials.as_ref().is_some_and(|m| m.iter().any(|f| f.texture.is_some()));
        if (self.all_faces_have_uvs || textured) && !self.mesh.faces.is_empty() {
            // OBJ's v runs up from the image's bottom row; the glTF convention runs down.
            for c in &mut self.corner_uvs {
                for uv in c.iter_mut() {
                    uv[1] = 1.0 - uv[1];
                }
            }
            self.mesh.corner_uvs = Some(self.corner_uvs);
        }
        Ok(self.mesh)
    }

    /// Per material, its texture's index in `mesh.textures`: decoded where a face uses the
    /// material and the file is found and readable (a warning otherwise, the material's `Kd`
    /// used instead).
    fn material_textures(&mut self, resolve: &dyn Fn(&str) -> Option<Vec<u8>>) -> Result<Vec<Option<u32>>, IoError> {
        let mut texture_ids: Vec<Option<u32>> = Vec::with_capacity(self.materials.len());
        for (i, m) in self.materials.iter().enumerate() {
            let id = match &m.texture {
                Some(written) if self.face_material.contains(&Some(i)) => {
                    let candidates = texture_candidates(&m.file, written);
                    let found = candidates.iter().find_map(|c| resolve(c).map(|b| (c.clone(), b)));
                    match found.map(|(c, bytes)| (c, decode_texture(&bytes))) {
                        Some((_, Ok(texture))) => {
                            let id = u32::try_from(self.mesh.textures.len())
                                .map_err(|_| malformed(0, "too many textures"))?;
                            self.mesh.textures.push(texture);
                            Some(id)
                        }
                        Some((c, Err(e))) => {
                            self.mesh.warnings.push(format!(
                                "the texture {c:?} of material {:?} could not be read ({e}); its Kd is used",
                                m.name
                            ));
                            None
                        }
                        None => {
                            self.mesh.warnings.push(format!(
                                "the texture {written:?} of material {:?} is missing (looked for {}); its Kd is used",
                                m.name,
                                candidates.join(", ")
                            ));
                            None
                        }
                    }
                }
                _ => None,
            };
            texture_ids.push(id);
        }
        Ok(texture_ids)
    }
}
