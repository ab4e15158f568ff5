//! Data textures for the software mesh color filter: every level's samples and per-face
//! records (layout documented in `shaders/mesh_software.wgsl`).

use meshcolors::{ColorStorage, MipChain, Rgba16, lattice::interior_count};

use crate::error::RenderError;

/// The software path's data, ready to upload.
#[derive(Debug, Clone)]
pub struct SoftwareData {
    /// Every level's samples as two unorm16x2 words (r | g << 16, b | a << 16).
    pub samples: Vec<[u32; 2]>,
    /// Three texels per level and face.
    pub records: Vec<[u32; 4]>,
}

fn pack<S: ColorStorage>(s: S) -> [u32; 2] {
    let q = Rgba16::from_linear(s.to_linear()).0;
    [u32::from(q[0]) | (u32::from(q[1]) << 16), u32::from(q[2]) | (u32::from(q[3]) << 16)]
}

fn index(x: usize) -> Result<u32, RenderError> {
    u32::try_from(x).map_err(|_| RenderError::Empty("more software samples than 32-bit indices"))
}

/// Packs every level of `chain`.
pub fn software_data<S: ColorStorage>(chain: &MipChain<S>) -> Result<SoftwareData, RenderError> {
    let mesh = chain.base().mesh().clone();
    let mut samples = Vec::new();
    let mut records = Vec::with_capacity(chain.level_count() * mesh.face_count() * 3);
    for level in chain.levels() {
        let vertex_base = index(samples.len())?;
        samples.extend(level.vertex_samples().iter().map(|&s| pack(s)));
        let mut edge_base = Vec::with_capacity(mesh.edge_count());
        for e in 0..mesh.edge_count() {
            edge_base.push(index(samples.len())?);
            samples.extend(level.edge_samples(e).iter().map(|&s| pack(s)));
        }
        let mut face_base = Vec::with_capacity(mesh.face_count());
        for f in 0..mesh.face_count() {
            face_base.push(index(samples.len())?);
            debug_assert_eq!(level.face_samples(f).len(), interior_count(level.face_resolution(f).segments()) as usize);
            samples.extend(level.face_samples(f).iter().map(|&s| pack(s)));
        }
        for (f, face) in mesh.faces().iter().enumerate() {
            let edges = mesh.face_edges(f);
            let mut info = 0u32;
            for j in 0..3u8 {
                let re = level.edge_resolution(edges[j as usize] as usize);
                let bits = u32::from(re.log2()) | (u32::from(mesh.is_forward(f, j)) << 4);
                info |= bits << (8 * u32::from(j));
            }
            records.push([
                vertex_base + face[0],
                vertex_base + face[1],
                vertex_base + face[2],
                u32::from(level.face_resolution(f).log2()),
            ]);
            records.push([
                edge_base[edges[0] as usize],
                edge_base[edges[1] as usize],
                edge_base[edges[2] as usize],
                info,
            ]);
            records.push([face_base[f], 0, 0, 0]);
        }
    }
    Ok(SoftwareData { samples, records })
}

/// A data texture of `texels` (each `T`, 8 or 16 bytes) in rows of the device's widest size.
pub(crate) fn data_texture<T: bytemuck::Pod>(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    texels: &[T],
    format: wgpu::TextureFormat,
    label: &str,
) -> Result<wgpu::Texture, RenderError> {
    let max = device.limits().max_texture_dimension_2d;
    let n = u32::try_from(texels.len().max(1)).map_err(|_| RenderError::Empty("too many texels"))?;
    let width = n.min(max);
    let height = n.div_ceil(width);
    if height > max {
        return Err(RenderError::DeviceLimit { what: "software data texture rows", needed: height, allowed: max });
    }
    let bpp = size_of::<T>();
    let mut data = vec![0u8; width as usize * height as usize * bpp];
    data[..size_of_val(texels)].copy_from_slice(bytemuck::cast_slice(texels));
    let texture = device.create_texture(&wgpu::TextureDescriptor {
        label: Some(label),
        size: wgpu::Extent3d { width, height, depth_or_array_layers: 1 },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
        view_formats: &[],
    });
    #[expect(clippy::cast_possible_truncation, reason = "8 or 16 bytes per texel")]
    let row = width * bpp as u32;
    queue.write_texture(
        texture.as_image_copy(),
        &data,
        wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(row), rows_per_image: Some(height) },
        wgpu::Extent3d { width, height, depth_or_array_layers: 1 },
    );
    Ok(texture)
}
