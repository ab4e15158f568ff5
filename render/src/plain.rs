//! The baseline: the atlas's level 0 as an ordinary mipmapped texture (2×2 box mip chain).

use meshcolors::LinearRgba;
use meshcolors::atlas::{Atlas, TexelFormat};

use crate::atlas_gpu::texture_format;

/// The mip chain of `atlas`'s level 0 (per page), each level halving with a 2×2 box.
pub fn plain_mips(atlas: &Atlas) -> Vec<(u32, u32, Vec<u8>)> {
    let format: TexelFormat = atlas.format();
    let bpp = format.bytes_per_texel();
    let base = atlas.level(0);
    let mut levels = vec![(base.width, base.height, base.compact(bpp))];
    let layers = base.layers as usize;
    loop {
        let (w, h, ref data) = *levels.last().expect("level 0");
        if w == 1 && h == 1 {
            break;
        }
        let (nw, nh) = ((w / 2).max(1), (h / 2).max(1));
        let mut out = vec![0u8; nw as usize * nh as usize * layers * bpp];
        for layer in 0..layers {
            for y in 0..nh as usize {
                for x in 0..nw as usize {
                    let mut sum = LinearRgba::ZERO;
                    for (dx, dy) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                        let sx = (2 * x + dx).min(w as usize - 1);
                        let sy = (2 * y + dy).min(h as usize - 1);
                        let at = ((layer * h as usize + sy) * w as usize + sx) * bpp;
                        sum += format.decode(&data[at..at + bpp]);
                    }
                    let at = ((layer * nh as usize + y) * nw as usize + x) * bpp;
                    format.encode(sum * 0.25, &mut out[at..at + bpp]);
                }
            }
        }
        levels.push((nw, nh, out));
    }
    levels
}

/// Uploads the plain mipmapped texture.
pub(crate) fn plain_texture(device: &wgpu::Device, queue: &wgpu::Queue, atlas: &Atlas) -> wgpu::Texture {
    let mips = plain_mips(atlas);
    let layers = atlas.level(0).layers;
    let allocated = crate::atlas_gpu::array_layers(device, layers);
    #[expect(clippy::cast_possible_truncation, reason = "a mip count")]
    let texture = device.create_texture(&wgpu::TextureDescriptor {
        label: Some("plain uv texture"),
        size: wgpu::Extent3d { width: mips[0].0, height: mips[0].1, depth_or_array_layers: allocated },
        mip_level_count: mips.len() as u32,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: texture_format(atlas.format()),
        usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
        view_formats: &[],
    });
    #[expect(clippy::cast_possible_truncation, reason = "bytes per texel")]
    let bpp = atlas.format().bytes_per_texel() as u32;
    for (m, (w, h, data)) in mips.iter().enumerate() {
        #[expect(clippy::cast_possible_truncation, reason = "a mip index")]
        queue.write_texture(
            wgpu::TexelCopyTextureInfo {
                texture: &texture,
                mip_level: m as u32,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            data,
            wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(w * bpp), rows_per_image: Some(*h) },
            wgpu::Extent3d { width: *w, height: *h, depth_or_array_layers: layers },
        );
    }
    texture
}
