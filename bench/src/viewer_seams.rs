//! Seams of an exported glTF as a standard viewer shows them, measured without the
//! exporter's code: the GLB is read here (JSON, buffers, accessors), its PNG decoded, the
//! viewer's mipmaps made as WebGL's `generateMipmap` makes them for an sRGB texture (2×2 box
//! averages in linear light), and along every edge that two triangles share (matched by
//! their vertex positions) points are looked up bilinearly (clamp to edge) at viewer mip `m`
//! with each triangle's own texture coordinates. A seam is where the two lookups of one point
//! differ; the figures are in 8-bit sRGB steps (the largest RGB channel difference).

use serde_json::Value;

use meshcolors::linear_to_srgb;

/// A texture and its box mips, linear RGBA per texel.
#[derive(Debug, Clone)]
pub struct MipPyramid {
    /// Per level: width, height, texels.
    pub levels: Vec<(usize, usize, Vec<[f32; 4]>)>,
}

impl MipPyramid {
    /// The pyramid of 8-bit sRGB RGBA texels (`width * height * 4` bytes; alpha linear).
    pub fn new(width: usize, height: usize, rgba: &[u8], levels: u32) -> Self {
        #[expect(clippy::cast_possible_truncation, reason = "f32 texels, as a GPU keeps them")]
        let decode = |b: u8| meshcolors::srgb_to_linear(f64::from(b) / 255.0) as f32;
        let base: Vec<[f32; 4]> =
            rgba.chunks_exact(4).map(|p| [decode(p[0]), decode(p[1]), decode(p[2]), f32::from(p[3]) / 255.0]).collect();
        let mut out = vec![(width, height, base)];
        for _ in 0..levels {
            let Some((w, h, img)) = out.last() else { break };
            let (w, h) = (*w, *h);
            if w < 2 || h < 2 {
                break;
            }
            let (nw, nh) = (w / 2, h / 2);
            let mut next = vec![[0.0; 4]; nw * nh];
            for y in 0..nh {
                for x in 0..nw {
                    let at = |dx: usize, dy: usize| img[(2 * y + dy) * w + 2 * x + dx];
                    for (c, v) in next[y * nw + x].iter_mut().enumerate() {
                        *v = (at(0, 0)[c] + at(1, 0)[c] + at(0, 1)[c] + at(1, 1)[c]) / 4.0;
                    }
                }
            }
            out.push((nw, nh, next));
        }
        Self { levels: out }
    }

    /// Bilinear lookup at texture coordinate `uv` on level `level` (clamp to edge).
    pub fn sample(&self, level: usize, uv: [f64; 2]) -> [f64; 4] {
        let (w, h, img) = &self.levels[level.min(self.levels.len() - 1)];
        let (x, y) = (uv[0] * *w as f64 - 0.5, uv[1] * *h as f64 - 0.5);
        let (x0, y0) = (x.floor(), y.floor());
        let (fx, fy) = (x - x0, y - y0);
        #[expect(clippy::cast_possible_truncation, clippy::cast_sign_loss, reason = "clamped to the image")]
        let texel = |xi: f64, yi: f64| {
            let xi = xi.clamp(0.0, *w as f64 - 1.0) as usize;
            let yi = yi.clamp(0.0, *h as f64 - 1.0) as usize;
            img[yi * w + xi].map(f64::from)
        };
        let (a, b, c, d) = (texel(x0, y0), texel(x0 + 1.0, y0), texel(x0, y0 + 1.0), texel(x0 + 1.0, y0 + 1.0));
        std::array::from_fn(|i| (a[i] * (1.0 - fx) + b[i] * fx) * (1.0 - fy) + (c[i] * (1.0 - fx) + d[i] * fx) * fy)
    }
}

/// One triangle as the viewer draws it.
#[derive(Debug, Clone, Copy)]
pub struct ViewerTriangle {
    /// Corner positions.
    pub positions: [[f32; 3]; 3],
    /// Corner texture coordinates (`TEXCOORD_0`).
    pub uvs: [[f32; 2]; 3],
    /// The image of its material's base-color texture.
    pub image: usize,
}

/// An exported GLB as a viewer reads it.
#[derive(Debug, Clone)]
pub struct ViewerMesh {
    /// Every textured triangle.
    pub triangles: Vec<ViewerTriangle>,
    /// Every image's pyramid.
    pub images: std::sync::Arc<[MipPyramid]>,
}

fn accessor(json: &Value, bin: &[u8], index: &Value) -> Result<(Vec<f64>, usize), String> {
    let a = &json["accessors"][index.as_u64().ok_or("accessor index")? as usize];
    let view = &json["bufferViews"][a["bufferView"].as_u64().ok_or("accessor without bufferView")? as usize];
    let count = a["count"].as_u64().ok_or("accessor count")? as usize;
    let n = match a["type"].as_str() {
        Some("SCALAR") => 1,
        Some("VEC2") => 2,
        Some("VEC3") => 3,
        Some("VEC4") => 4,
        t => return Err(format!("accessor type {t:?}")),
    };
    let (size, read): (usize, fn(&[u8]) -> f64) = match a["componentType"].as_u64() {
        Some(5126) => (4, |b| f64::from(f32::from_le_bytes([b[0], b[1], b[2], b[3]]))),
        Some(5125) => (4, |b| f64::from(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))),
        Some(5123) => (2, |b| f64::from(u16::from_le_bytes([b[0], b[1]]))),
        Some(5121) => (1, |b| f64::from(b[0])),
        t => return Err(format!("component type {t:?}")),
    };
    let start = view["byteOffset"].as_u64().unwrap_or(0) as usize + a["byteOffset"].as_u64().unwrap_or(0) as usize;
    let stride = view["byteStride"].as_u64().map_or(n * size, |s| s as usize);
    let mut out = Vec::with_capacity(count * n);
    for i in 0..count {
        for c in 0..n {
            let at = start + i * stride + c * size;
            out.push(read(bin.get(at..at + size).ok_or("accessor past the buffer")?));
        }
    }
    Ok((out, n))
}

/// Reads a GLB's textured triangles and images, as a viewer would (`mips` box levels made).
pub fn read_glb(bytes: &[u8], mips: u32) -> Result<ViewerMesh, String> {
    let u32_at = |at: usize| -> Result<usize, String> {
        bytes
            .get(at..at + 4)
            .map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize)
            .ok_or_else(|| "short GLB".to_string())
    };
    if bytes.get(0..4) != Some(b"glTF") {
        return Err("not a GLB".into());
    }
    let json_len = u32_at(12)?;
    let json: Value =
        serde_json::from_slice(bytes.get(20..20 + json_len).ok_or("short JSON chunk")?).map_err(|e| e.to_string())?;
    let bin_start = 20 + json_len + 8;
    let bin_len = u32_at(20 + json_len)?;
    let bin = bytes.get(bin_start..bin_start + bin_len).ok_or("short BIN chunk")?;
    let mut images = Vec::new();
    for image in json["images"].as_array().into_iter().flatten() {
        let view = &json["bufferViews"][image["bufferView"].as_u64().ok_or("image without bufferView")? as usize];
        let start = view["byteOffset"].as_u64().unwrap_or(0) as usize;
        let len = view["byteLength"].as_u64().ok_or("view length")? as usize;
        let png = image::load_from_memory(bin.get(start..start + len).ok_or("image past the buffer")?)
            .map_err(|e| e.to_string())?
            .to_rgba8();
        images.push(MipPyramid::new(png.width() as usize, png.height() as usize, png.as_raw(), mips));
    }
    let mut triangles = Vec::new();
    for mesh in json["meshes"].as_array().into_iter().flatten() {
        for prim in mesh["primitives"].as_array().into_iter().flatten() {
            let material = &json["materials"][prim["material"].as_u64().ok_or("primitive without material")? as usize];
            let texture = &material["pbrMetallicRoughness"]["baseColorTexture"];
            let Some(tex) = texture["index"].as_u64() else { continue };
            let image = json["textures"][tex as usize]["source"].as_u64().ok_or("texture source")? as usize;
            let (pos, _) = accessor(&json, bin, &prim["attributes"]["POSITION"])?;
            let (uv, _) = accessor(&json, bin, &prim["attributes"]["TEXCOORD_0"])?;
            let (idx, _) = accessor(&json, bin, &prim["indices"])?;
            #[expect(clippy::cast_possible_truncation, clippy::cast_sign_loss, reason = "f32 data and u32 indices")]
            for t in idx.chunks_exact(3) {
                let v = |c: usize| t[c] as usize;
                triangles.push(ViewerTriangle {
                    positions: std::array::from_fn(|c| std::array::from_fn(|k| pos[3 * v(c) + k] as f32)),
                    uvs: std::array::from_fn(|c| std::array::from_fn(|k| uv[2 * v(c) + k] as f32)),
                    image,
                });
            }
        }
    }
    Ok(ViewerMesh { triangles, images: images.into() })
}

/// An edge by its two end positions (f32 bits), lower first.
type EdgeKey = ([u32; 3], [u32; 3]);

/// Seam figures at one viewer mip level, in 8-bit sRGB steps.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SeamStats {
    /// Viewer mip level.
    pub level: u32,
    /// Points compared.
    pub points: usize,
    /// Mean difference.
    pub mean: f64,
    /// 99th percentile.
    pub p99: f64,
    /// Largest difference.
    pub max: f64,
}

/// For every edge two triangles share, `points_per_edge` points at the middles of as many
/// equal parts (so every length of seam counts alike, and a vertex, shared by several edges,
/// not more than its share), looked up on both sides at viewer mips `0 ..= levels`.
pub fn seam_stats(mesh: &ViewerMesh, levels: u32, points_per_edge: u32) -> Vec<SeamStats> {
    let key = |p: [f32; 3]| p.map(f32::to_bits);
    let mut edges: std::collections::HashMap<EdgeKey, Vec<(usize, usize)>> = std::collections::HashMap::new();
    for (t, tri) in mesh.triangles.iter().enumerate() {
        for j in 0..3 {
            let (a, b) = (key(tri.positions[j]), key(tri.positions[(j + 1) % 3]));
            let k = if a <= b { (a, b) } else { (b, a) };
            edges.entry(k).or_default().push((t, j));
        }
    }
    let srgb = |c: [f64; 4]| c.map(|x| linear_to_srgb(x.clamp(0.0, 1.0)) * 255.0);
    let mut diffs: Vec<Vec<f64>> = vec![Vec::new(); levels as usize + 1];
    for ((lo, _), uses) in &edges {
        let [(t0, j0), (t1, j1)] = uses[..] else { continue };
        // Each side's texture coordinates from the edge's `lo` end to the other.
        let side = |t: usize, j: usize| {
            let tri = &mesh.triangles[t];
            let (a, b) = (tri.uvs[j], tri.uvs[(j + 1) % 3]);
            if key(tri.positions[j]) == *lo { (a, b) } else { (b, a) }
        };
        let (s0, s1) = (side(t0, j0), side(t1, j1));
        let (i0, i1) = (mesh.triangles[t0].image, mesh.triangles[t1].image);
        for i in 0..points_per_edge {
            let f = (f64::from(i) + 0.5) / f64::from(points_per_edge);
            let lerp = |(a, b): ([f32; 2], [f32; 2])| {
                [f64::from(a[0]) * (1.0 - f) + f64::from(b[0]) * f, f64::from(a[1]) * (1.0 - f) + f64::from(b[1]) * f]
            };
            let (uv0, uv1) = (lerp(s0), lerp(s1));
            for (level, d) in diffs.iter_mut().enumerate() {
                let (c0, c1) = (srgb(mesh.images[i0].sample(level, uv0)), srgb(mesh.images[i1].sample(level, uv1)));
                d.push((0..3).map(|c| (c0[c] - c1[c]).abs()).fold(0.0, f64::max));
            }
        }
    }
    diffs
        .into_iter()
        .enumerate()
        .map(|(level, mut d)| {
            d.sort_by(f64::total_cmp);
            let n = d.len();
            #[expect(
                clippy::cast_precision_loss,
                clippy::cast_possible_truncation,
                clippy::cast_sign_loss,
                reason = "counts"
            )]
            SeamStats {
                level: level as u32,
                points: n,
                mean: if n == 0 { 0.0 } else { d.iter().sum::<f64>() / n as f64 },
                p99: d.get(((n as f64 * 0.99).ceil() as usize).saturating_sub(1)).copied().unwrap_or(0.0),
                max: d.last().copied().unwrap_or(0.0),
            }
        })
        .collect()
}
