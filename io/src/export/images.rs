//! The export's images: sizes and texture coordinates of a level, how far a viewer's own
//! mipmaps bleed across blocks, and PNG encoding with progress.

use meshcolors::atlas::viewer::encode_srgb8;
use meshcolors::atlas::{Atlas, AtlasLayout, LevelTexture, TexelFormat};

use super::ALIGN_LOG2;
use crate::error::IoError;
use crate::progress::Progress;

/// The image size of `level` rounded up to a multiple of `2^ALIGN_LOG2`.
pub fn image_size(layout: &AtlasLayout, level: usize) -> [u32; 2] {
    let align = 1u32 << ALIGN_LOG2;
    layout.level_size(level).map(|s| s.div_ceil(align) * align)
}

/// One face corner's exported texture coordinate at `level`: `(x + 0.5) / width`.
pub fn corner_uv(layout: &AtlasLayout, face: usize, corner: usize, level: usize) -> [f32; 2] {
    let size = image_size(layout, level);
    let l_eff = u32::try_from(level).unwrap_or(u32::MAX).min(layout.face_max_level(face));
    let c = layout.face_coords(face)[corner].at_level(l_eff);
    #[expect(clippy::cast_possible_truncation, reason = "texel coordinates < 2^24")]
    let uv =
        [((f64::from(c[0]) + 0.5) / f64::from(size[0])) as f32, ((f64::from(c[1]) + 0.5) / f64::from(size[1])) as f32];
    uv
}

/// The largest weight a viewer's box mip `m` (bilinear, 2×2-box pyramid of `level`'s image)
/// gives to texels outside a face's padded block, over every face corner, for
/// `m = 0 ..= max_m`.
pub fn mip_bleed(layout: &AtlasLayout, level: usize, max_m: u32) -> Vec<f64> {
    (0..=max_m)
        .map(|m| (0..layout.face_count()).map(|f| corner_bleed(layout, level, f, m)).fold(0.0, f64::max))
        .collect()
}

/// The largest weight that a bilinear lookup at viewer mip `m` at one of `face`'s corners
/// gives to texels outside the face's padded block. An upper bound where the lookup would
/// reach past the image's edge (a clamp-to-edge sampler reads the edge texel instead).
pub fn corner_bleed(layout: &AtlasLayout, level: usize, face: usize, m: u32) -> f64 {
    let cell = f64::from(1u32 << m);
    let block = layout.face(face).block as usize;
    let [bx, by, bs] = layout.block_rect(block, level);
    let l_eff = u32::try_from(level).unwrap_or(u32::MAX).min(layout.face_max_level(face));
    // Per axis: the weight the bilinear lookup at mip m puts inside [lo, lo + size).
    let inside = |x: u32, lo: u32| -> f64 {
        let pos = (f64::from(x) + 0.5) / cell - 0.5;
        let i0 = pos.floor();
        let frac = pos - i0;
        let mut w_in = 0.0;
        for (i, w) in [(i0, 1.0 - frac), (i0 + 1.0, frac)] {
            if w <= 0.0 {
                continue;
            }
            // Level texels [i*cell, (i+1)*cell) of which inside the block's range.
            let a = (i * cell).max(f64::from(lo));
            let b = ((i + 1.0) * cell).min(f64::from(lo + bs));
            w_in += w * ((b - a).max(0.0) / cell);
        }
        w_in
    };
    layout
        .face_coords(face)
        .iter()
        .map(|coord| {
            let c = coord.at_level(l_eff);
            1.0 - inside(c[0], bx) * inside(c[1], by)
        })
        .fold(0.0, f64::max)
}

/// `level`'s page `page` as an sRGB PNG of [`image_size`] (the rounding-up area transparent black).
pub fn level_png(atlas: &Atlas, level: usize, page: u32) -> Result<Vec<u8>, IoError> {
    texture_png(atlas.level(level), image_size(atlas.layout(), level), atlas.format(), page, "", &mut Progress::none())
}

/// Page `page` of `tex` (in `format`) as an sRGB PNG of `[w, h]` (beyond the texture:
/// transparent black), reporting to `progress` as `stage`.
pub(super) fn texture_png(
    tex: &LevelTexture,
    [w, h]: [u32; 2],
    format: TexelFormat,
    page: u32,
    stage: &str,
    progress: &mut Progress<'_>,
) -> Result<Vec<u8>, IoError> {
    let bpt = format.bytes_per_texel();
    let mut rgba = vec![0u8; w as usize * h as usize * 4];
    for y in 0..tex.height {
        if y % PROGRESS_ROWS == 0 {
            progress.at(stage, 0.5 * f64::from(y) / f64::from(tex.height))?;
        }
        for x in 0..tex.width {
            let at = tex.offset(page, x, y, bpt);
            let c = format.decode(&tex.data[at..at + bpt]);
            let o = (y as usize * w as usize + x as usize) * 4;
            rgba[o..o + 4].copy_from_slice(&encode_srgb8(c));
        }
    }
    encode_png_rows(w, h, &rgba, &mut |done| progress.at(stage, 0.5 + 0.5 * done))
}

/// Rows between two progress reports while an image is converted or compressed.
const PROGRESS_ROWS: u32 = 256;

/// Encodes 8-bit RGBA as PNG.
pub fn encode_png(w: u32, h: u32, rgba: &[u8]) -> Result<Vec<u8>, IoError> {
    encode_png_rows(w, h, rgba, &mut |_| Ok(()))
}

/// [`encode_png`], calling `rows_done` with the fraction of rows compressed, every
/// [`PROGRESS_ROWS`] rows (an error from it stops the encoding). The settings are those of
/// the `image` crate's default PNG encoder: fast deflate (`fdeflate`) and the adaptive filter;
/// the balanced (zlib level 6) setting makes files 1–3 % smaller and takes twice as long.
pub(super) fn encode_png_rows(
    w: u32,
    h: u32,
    rgba: &[u8],
    rows_done: &mut dyn FnMut(f64) -> Result<(), IoError>,
) -> Result<Vec<u8>, IoError> {
    use std::io::Write as _;
    let png_error = |e: &dyn std::fmt::Display| IoError::Export(format!("PNG encoding: {e}"));
    let row = w as usize * 4;
    if rgba.len() != row * h as usize {
        return Err(IoError::Export(format!("{} bytes for a {w}×{h} RGBA image", rgba.len())));
    }
    let mut out = Vec::new();
    let mut encoder = png::Encoder::new(&mut out, w, h);
    encoder.set_color(png::ColorType::Rgba);
    encoder.set_depth(png::BitDepth::Eight);
    encoder.set_compression(png::Compression::Fast);
    encoder.set_filter(png::Filter::Adaptive);
    let mut writer = encoder.write_header().map_err(|e| png_error(&e))?;
    {
        let mut stream = writer.stream_writer().map_err(|e| png_error(&e))?;
        for (i, rows) in rgba.chunks(row * PROGRESS_ROWS as usize).enumerate() {
            rows_done(i as f64 * f64::from(PROGRESS_ROWS) / f64::from(h.max(1)))?;
            stream.write_all(rows).map_err(|e| png_error(&e))?;
        }
        stream.finish().map_err(|e| png_error(&e))?;
    }
    drop(writer);
    Ok(out)
}
