//! Wavefront OBJ reading: `v` (with optional per-vertex colors `v x y z r g b`), `vt`, `vn`,
//! and `f` with any of `v`, `v/vt`, `v//vn`, `v/vt/vn` (negative indices count from the end),
//! polygons fan-triangulated. Groups, objects, materials and smoothing are read past; the
//! texture coordinates are kept per face corner for baking. With [`read_obj_with`], the
//! `mtllib` files are read too: each material's `Kd` (taken as linear) and `map_Kd` texture
//! become the faces' base color for baking (OBJ's `v = 0` is the image's bottom row).

use meshcolors::{DVec3, LinearRgba, srgb_to_linear};

use crate::error::IoError;
use crate::gltf_read::decode_texture;
use crate::imported::{FaceMaterial, ImportedMesh};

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
}

fn read_mtl(text: &str) -> Result<Vec<Material>, IoError> {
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
                    m.texture = Some(file.replace('\\', "/"));
                }
            }
            _ => {}
        }
    }
    Ok(out)
}

/// Reads an OBJ file from its text, without materials.
pub fn read_obj(text: &str) -> Result<ImportedMesh, IoError> {
    read_obj_with(text, &|_| None)
}

/// Reads an OBJ file from its text; `resolve` returns the bytes of the files it refers to
/// (`mtllib` files and their textures), by relative path.
pub fn read_obj_with(text: &str, resolve: &dyn Fn(&str) -> Option<Vec<u8>>) -> Result<ImportedMesh, IoError> {
    let mut mesh = ImportedMesh::default();
    let mut materials: Vec<Material> = Vec::new();
    let mut current: Option<usize> = None;
    let mut face_material: Vec<Option<usize>> = Vec::new();
    let mut face_has_uv: Vec<bool> = Vec::new();
    let mut colors: Vec<LinearRgba> = Vec::new();
    let mut any_color = false;
    let mut uvs: Vec<[f64; 2]> = Vec::new();
    let mut normals: Vec<DVec3> = Vec::new();
    let mut corner_uvs: Vec<[[f64; 2]; 3]> = Vec::new();
    let mut all_faces_have_uvs = true;
    let mut vertex_normals: Vec<Option<DVec3>> = Vec::new();
    for (n, raw) in text.lines().enumerate() {
        let line = n + 1;
        let content = raw.split('#').next().unwrap_or("");
        let mut words = content.split_whitespace();
        match words.next() {
            Some("v") => {
                let p = DVec3::new(
                    number(line, words.next(), "x")?,
                    number(line, words.next(), "y")?,
                    number(line, words.next(), "z")?,
                );
                mesh.positions.push(p);
                vertex_normals.push(None);
                let rest: Vec<&str> = words.collect();
                if rest.len() >= 3 {
                    let c = [
                        number(line, Some(rest[0]), "red")?,
                        number(line, Some(rest[1]), "green")?,
                        number(line, Some(rest[2]), "blue")?,
                    ];
                    colors.push(LinearRgba::new(srgb_to_linear(c[0]), srgb_to_linear(c[1]), srgb_to_linear(c[2]), 1.0));
                    any_color = true;
                } else {
                    colors.push(LinearRgba::new(1.0, 1.0, 1.0, 1.0));
                }
            }
            Some("mtllib") => {
                let file = words.collect::<Vec<_>>().join(" ");
                let bytes =
                    resolve(&file).ok_or_else(|| malformed(line, format!("the material file {file:?} is missing")))?;
                let text = String::from_utf8_lossy(&bytes);
                materials.extend(read_mtl(&text)?);
            }
            Some("usemtl") => {
                let name = words.collect::<Vec<_>>().join(" ");
                current = materials.iter().position(|m| m.name == name);
            }
            Some("vt") => uvs.push([
                number(line, words.next(), "u")?,
                words.next().map_or(Ok(0.0), |w| number(line, Some(w), "v"))?,
            ]),
            Some("vn") => normals.push(DVec3::new(
                number(line, words.next(), "x")?,
                number(line, words.next(), "y")?,
                number(line, words.next(), "z")?,
            )),
            Some("f") => {
                let mut poly: Vec<(u32, Option<u32>)> = Vec::new();
                for w in words {
                    let mut parts = w.split('/');
                    let v = index(line, parts.next().unwrap_or(""), mesh.positions.len(), "vertex")?;
                    let vt = match parts.next() {
                        Some("") | None => None,
                        Some(t) => Some(index(line, t, uvs.len(), "texture coordinate")?),
                    };
                    if let Some(vn) = parts.next().filter(|s| !s.is_empty()) {
                        let k = index(line, vn, normals.len(), "normal")?;
                        vertex_normals[v as usize].get_or_insert(normals[k as usize]);
                    }
                    poly.push((v, vt));
                }
                if poly.len() < 3 {
                    return Err(malformed(line, format!("a face needs three vertices, this one has {}", poly.len())));
                }
                for i in 1..poly.len() - 1 {
                    let corners = [poly[0], poly[i], poly[i + 1]];
                    mesh.faces.push(corners.map(|c| c.0));
                    face_material.push(current);
                    if corners.iter().all(|c| c.1.is_some()) {
                        corner_uvs.push(corners.map(|c| uvs[c.1.unwrap_or(0) as usize]));
                        face_has_uv.push(true);
                    } else {
                        face_has_uv.push(false);
                        all_faces_have_uvs = false;
                        corner_uvs.push([[0.0; 2]; 3]);
                    }
                }
            }
            _ => {}
        }
    }
    if mesh.positions.is_empty() {
        return Err(IoError::Malformed { format: FORMAT, detail: "no vertices".into() });
    }
    if any_color {
        mesh.colors = Some(colors);
    }
    if vertex_normals.iter().all(Option::is_some) && !vertex_normals.is_empty() {
        mesh.normals = Some(vertex_normals.into_iter().map(|n| n.unwrap_or(DVec3::Z)).collect());
    }
    // Materials: textures are decoded once each; faces without a material are white.
    if !materials.is_empty() {
        let mut texture_ids: Vec<Option<u32>> = Vec::with_capacity(materials.len());
        for m in &materials {
            let id = match &m.texture {
                Some(file)
                    if face_material.iter().any(|f| f.is_some_and(|i| materials[i].texture.as_ref() == Some(file))) =>
                {
                    let bytes = resolve(file).ok_or_else(|| IoError::Malformed {
                        format: FORMAT,
                        detail: format!("the texture {file:?} of material {:?} is missing", m.name),
                    })?;
                    let texture = decode_texture(&bytes)?;
                    let id = u32::try_from(mesh.textures.len()).map_err(|_| malformed(0, "too many textures"))?;
                    mesh.textures.push(texture);
                    Some(id)
                }
                _ => None,
            };
            texture_ids.push(id);
        }
        let white = FaceMaterial { factor: LinearRgba::new(1.0, 1.0, 1.0, 1.0), texture: None };
        mesh.face_materials = Some(
            face_material
                .iter()
                .zip(&face_has_uv)
                .map(|(m, &has_uv)| {
                    m.map_or(white, |i| FaceMaterial {
                        factor: materials[i].factor,
                        // A textured face without coordinates cannot be baked: it keeps the factor.
                        texture: texture_ids[i].filter(|_| has_uv),
                    })
                })
                .collect(),
        );
    }
    let textured = mesh.face_materials.as_ref().is_some_and(|m| m.iter().any(|f| f.texture.is_some()));
    if (all_faces_have_uvs || textured) && !mesh.faces.is_empty() {
        // OBJ's v runs up from the image's bottom row; the glTF convention runs down.
        for c in &mut corner_uvs {
            for uv in c.iter_mut() {
                uv[1] = 1.0 - uv[1];
            }
        }
        mesh.corner_uvs = Some(corner_uvs);
    }
    Ok(mesh)
}
