//! Vertex data of a mesh for the atlas pipeline: one vertex per face corner (vertices are
//! split per face, since each face has its own atlas coordinates).

use bytemuck::{Pod, Zeroable};
use glam::DVec3;
use meshcolors::atlas::{AtlasLayout, face_spacing_attribute, vertex_spacing, vertex_spacing_at};
use meshcolors::{Mesh, Resolution};
use wgpu::util::DeviceExt;

use crate::error::RenderError;

/// One face corner, 52 bytes (see `shaders/mesh_atlas.wgsl`, `VertexIn`).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub struct AtlasVertex {
    /// Position in render space (world minus the mesh's bounding-box centre).
    pub position: [f32; 3],
    /// Smooth vertex normal, snorm16 (w unused).
    pub normal: [i16; 4],
    /// This corner's 4D atlas coordinate: scaled x, y, offset x, y.
    pub coord: [u16; 4],
    /// The block's first non-padding texel as a 4D coordinate.
    pub block: [u16; 4],
    /// Face id; page (bits 0-15), class k (16-19), side (20), corner (21-22).
    pub info: [u32; 2],
    /// World-space sample spacing at this mesh vertex (level 0).
    pub spacing: f32,
    /// The face's own world-space sample spacing (level 0), the same at its three corners
    /// ([`face_spacing_attribute`]).
    pub face_spacing: f32,
}

impl AtlasVertex {
    /// The vertex buffer layout matching the shader's locations 0..=6.
    pub const LAYOUT: wgpu::VertexBufferLayout<'static> = wgpu::VertexBufferLayout {
        array_stride: size_of::<Self>() as u64,
        step_mode: wgpu::VertexStepMode::Vertex,
        attributes: &wgpu::vertex_attr_array![
            0 => Float32x3, 1 => Snorm16x4, 2 => Uint16x4, 3 => Uint16x4, 4 => Uint32x2, 5 => Float32,
            6 => Float32
        ],
    };
}

/// The bounding-box centre and radius (half the diagonal) of a mesh, in world units.
pub fn bounds(mesh: &Mesh) -> (DVec3, f64) {
    let (lo, hi) = mesh.bounding_box();
    ((lo + hi) * 0.5, (hi - lo).length() * 0.5)
}

fn to_u16(x: u32) -> Result<u16, RenderError> {
    u16::try_from(x).map_err(|_| RenderError::CoordinateOverflow(x))
}

/// The split vertices of every face, three per face in face order.
pub fn atlas_vertices(mesh: &Mesh, layout: &AtlasLayout, res: &[Resolution]) -> Result<Vec<AtlasVertex>, RenderError> {
    let (center, _) = bounds(mesh);
    let normals = mesh.vertex_normals();
    let spacing = vertex_spacing(mesh, res);
    let faces: Vec<usize> = (0..mesh.face_count()).collect();
    face_vertices(mesh, layout, res, &normals, |v| spacing[v as usize], center, &faces)
}

/// The three vertices of each face of `faces`, in that order.
fn face_vertices(
    mesh: &Mesh,
    layout: &AtlasLayout,
    res: &[Resolution],
    normals: &[DVec3],
    spacing: impl Fn(u32) -> f32,
    center: DVec3,
    faces: &[usize],
) -> Result<Vec<AtlasVertex>, RenderError> {
    let pad = layout.options().padding;
    let mut out = Vec::with_capacity(faces.len() * 3);
    for &f in faces {
        let face = &mesh.faces()[f];
        let place = layout.face(f);
        let block = layout.blocks()[place.block as usize];
        let coords = layout.face_coords(f);
        let block_coord = [
            to_u16(block.scaled[0])?,
            to_u16(block.scaled[1])?,
            to_u16(block.offset[0] + pad)?,
            to_u16(block.offset[1] + pad)?,
        ];
        let packed = to_u16(block.page)?;
        let face_spacing = face_spacing_attribute(mesh, res, f);
        for (corner, &v) in face.iter().enumerate() {
            let p = mesh.positions()[v as usize] - center;
            let n = normals[v as usize];
            let c = coords[corner];
            #[expect(clippy::cast_possible_truncation, reason = "render-space f32 and snorm16 packing")]
            out.push(AtlasVertex {
                position: [p.x as f32, p.y as f32, p.z as f32],
                normal: [(n.x * 32767.0) as i16, (n.y * 32767.0) as i16, (n.z * 32767.0) as i16, 0],
                coord: [to_u16(c.scaled[0])?, to_u16(c.scaled[1])?, to_u16(c.offset[0])?, to_u16(c.offset[1])?],
                block: block_coord,
                info: [
                    f as u32,
                    u32::from(packed)
                        | (u32::from(block.log2) << 16)
                        | (u32::from(place.side) << 20)
                        | ((corner as u32) << 21),
                ],
                spacing: spacing(v),
                face_spacing,
            });
        }
    }
    Ok(out)
}

/// Per-vertex data kept to rewrite some faces' vertices later.
#[derive(Debug, Clone)]
struct VertexData {
    normals: Vec<DVec3>,
    center: DVec3,
}

/// A mesh's vertex buffer on the GPU.
#[derive(Debug)]
pub struct MeshGpu {
    /// The split vertices.
    pub vertices: wgpu::Buffer,
    /// Number of vertices (three per face).
    pub vertex_count: u32,
    /// World-space bounding-box centre (render space is world minus this).
    pub center: DVec3,
    /// Bounding sphere radius.
    pub radius: f64,
    data: VertexData,
}

impl MeshGpu {
    /// Uploads the vertices of `mesh` in `layout`.
    pub fn new(
        device: &wgpu::Device,
        mesh: &Mesh,
        layout: &AtlasLayout,
        res: &[Resolution],
    ) -> Result<Self, RenderError> {
        let vertices = atlas_vertices(mesh, layout, res)?;
        if vertices.is_empty() {
            return Err(RenderError::Empty("the mesh has no faces"));
        }
        let (center, radius) = bounds(mesh);
        let buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("mesh colors vertices"),
            contents: bytemuck::cast_slice(&vertices),
            usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_DST,
        });
        let vertex_count = u32::try_from(vertices.len()).map_err(|_| RenderError::Empty("too many vertices"))?;
        Ok(Self {
            vertices: buffer,
            vertex_count,
            center,
            radius,
            data: VertexData { normals: mesh.vertex_normals(), center },
        })
    }

    /// Rewrites the vertices of the faces whose atlas coordinates changed (`moved`), and of
    /// every face around their vertices (whose sample spacing may have changed with the
    /// resolutions). Returns the bytes written.
    pub fn update_faces(
        &self,
        queue: &wgpu::Queue,
        mesh: &Mesh,
        layout: &AtlasLayout,
        res: &[Resolution],
        moved: &[u32],
    ) -> Result<u64, RenderError> {
        let mut vertices: Vec<u32> = moved.iter().flat_map(|&f| mesh.faces()[f as usize]).collect();
        vertices.sort_unstable();
        vertices.dedup();
        let mut faces: Vec<usize> = moved.iter().map(|&f| f as usize).collect();
        for &v in &vertices {
            for &e in mesh.vertex_edges(v as usize) {
                faces.extend(mesh.edge_uses(e as usize).iter().map(|u| u.face as usize));
            }
        }
        faces.sort_unstable();
        faces.dedup();
        // Spacing of the vertices those faces use (sorted, looked up by binary search: nothing
        // here costs in proportion to the mesh).
        let mut needed: Vec<u32> = faces.iter().flat_map(|&f| mesh.faces()[f]).collect();
        needed.sort_unstable();
        needed.dedup();
        let spacing: Vec<f32> = needed.iter().map(|&v| vertex_spacing_at(mesh, res, v)).collect();
        let lookup = |v: u32| needed.binary_search(&v).map_or(f32::MAX, |i| spacing[i]);
        let data = face_vertices(mesh, layout, res, &self.data.normals, lookup, self.data.center, &faces)?;
        // Contiguous runs of faces go in one write each.
        let stride = 3 * size_of::<AtlasVertex>() as u64;
        let mut written = 0u64;
        let mut start = 0;
        while start < faces.len() {
            let mut end = start + 1;
            while end < faces.len() && faces[end] == faces[end - 1] + 1 {
                end += 1;
            }
            let bytes: &[u8] = bytemuck::cast_slice(&data[3 * start..3 * end]);
            queue.write_buffer(&self.vertices, faces[start] as u64 * stride, bytes);
            written += bytes.len() as u64;
            start = end;
        }
        Ok(written)
    }
}
