//! glTF node transforms, mesh selection and `COLOR_0`; OBJ materials with a texture (baked).

use meshcolors::{ColorStorage as _, LinearRgba};
use meshcolors_io::{GltfOptions, ImportOptions, import_mesh, read_gltf, read_gltf_with};

/// Standard base64 (for data URIs in test files).
fn base64(bytes: &[u8]) -> String {
    const A: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::new();
    for chunk in bytes.chunks(3) {
        let b = [chunk[0], *chunk.get(1).unwrap_or(&0), *chunk.get(2).unwrap_or(&0)];
        let n = (u32::from(b[0]) << 16) | (u32::from(b[1]) << 8) | u32::from(b[2]);
        for i in 0..4 {
            if i <= chunk.len() {
                out.push(A[((n >> (18 - 6 * i)) & 63) as usize] as char);
            } else {
                out.push('=');
            }
        }
    }
    out
}

/// One triangle (positions, then `COLOR_0` as normalized u8 RGBA) used by two nodes, one of them
/// translated by +10 in x and scaled by 2; a second mesh that no node uses by default.
fn two_node_gltf() -> Vec<u8> {
    let mut bin = Vec::new();
    for p in [[0f32, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]] {
        for c in p {
            bin.extend_from_slice(&c.to_le_bytes());
        }
    }
    bin.extend_from_slice(&[255, 0, 0, 255, 0, 255, 0, 255, 0, 0, 255, 255]);
    let json = format!(
        r#"{{"asset":{{"version":"2.0"}},
        "buffers":[{{"uri":"data:application/octet-stream;base64,{}","byteLength":{}}}],
        "bufferViews":[{{"buffer":0,"byteOffset":0,"byteLength":36}},{{"buffer":0,"byteOffset":36,"byteLength":12}}],
        "accessors":[{{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[1,1,0]}},
                     {{"bufferView":1,"componentType":5121,"normalized":true,"count":3,"type":"VEC4"}}],
        "meshes":[{{"name":"tri","primitives":[{{"attributes":{{"POSITION":0,"COLOR_0":1}}}}]}},
                  {{"name":"other","primitives":[{{"attributes":{{"POSITION":0}}}}]}}],
        "nodes":[{{"mesh":0}},{{"mesh":0,"translation":[10,0,0],"scale":[2,2,2]}},{{"children":[1]}},{{"mesh":1,"translation":[0,0,5]}}],
        "scenes":[{{"nodes":[0,2]}},{{"nodes":[3]}}],"scene":0}}"#,
        base64(&bin),
        bin.len()
    );
    json.into_bytes()
}

#[test]
fn gltf_node_transforms_and_colors() {
    let m = read_gltf(&two_node_gltf(), &|_| None).unwrap();
    assert_eq!(m.faces.len(), 2);
    assert_eq!(m.positions.len(), 6);
    let xs: Vec<f64> = m.positions.iter().map(|p| p.x).collect();
    assert!(xs.contains(&10.0) && xs.contains(&12.0), "{xs:?}");
    assert!(m.positions.iter().any(|p| p.y == 2.0), "the scale applies");
    let colors = m.colors.as_ref().unwrap();
    assert!((colors[0].0[0] - 1.0).abs() < 1e-12 && colors[0].0[1].abs() < 1e-12);
    // Only mesh 1 (which the default scene does not show): read through the nodes that use it.
    let only = read_gltf_with(&two_node_gltf(), &|_| None, GltfOptions { mesh: Some(0) }).unwrap();
    assert_eq!(only.faces.len(), 2);
    // Vertex colors become R = 1 mesh colors.
    let (colors, report) = import_mesh("t.gltf", &two_node_gltf(), &|_| None, &ImportOptions::default()).unwrap();
    assert_eq!(report.faces, 2);
    assert!(colors.face_resolutions().iter().all(|r| r.segments() == 1));
    let red = colors.vertex_samples()[0].to_linear();
    assert!(red.max_abs_diff(LinearRgba::new(1.0, 0.0, 0.0, 1.0)) < 1e-4, "{red:?}");
}

#[test]
fn obj_material_texture_is_baked() {
    // A quad textured with a 2x2 image: left column red, right column blue (in the image's
    // top-to-bottom rows), UVs spanning the image.
    let mut png = Vec::new();
    let img = image::RgbaImage::from_fn(2, 2, |x, _| {
        if x == 0 { image::Rgba([255, 0, 0, 255]) } else { image::Rgba([0, 0, 255, 255]) }
    });
    img.write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png).unwrap();
    let obj = "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nusemtl paint\nf 1/1 2/2 3/3 4/4\n";
    let mtl = "newmtl paint\nKd 1 1 1\nmap_Kd tex.png\n";
    let resolve = move |name: &str| match name {
        "m.mtl" => Some(mtl.as_bytes().to_vec()),
        "tex.png" => Some(png.clone()),
        _ => None,
    };
    let (colors, report) = import_mesh("quad.obj", obj.as_bytes(), &resolve, &ImportOptions::default()).unwrap();
    assert_eq!(report.bake.textured_faces, 2);
    // Along the edge from vertex 0 (u = 0) to vertex 1 (u = 1) at R = 4 (the UV triangle spans
    // 2.8 texels): the samples at u = 1/4 and 3/4 sit on the texel centres, red and blue.
    let mesh = colors.mesh();
    assert!(colors.face_resolutions().iter().all(|r| r.segments() == 4));
    let e = mesh.edges().iter().position(|e| *e == [0, 1]).unwrap();
    let s = colors.edge_samples(e);
    let (first, last) = (s[0].to_linear(), s[2].to_linear());
    assert!(first.max_abs_diff(LinearRgba::new(1.0, 0.0, 0.0, 1.0)) < 1e-4, "{first:?}");
    assert!(last.max_abs_diff(LinearRgba::new(0.0, 0.0, 1.0, 1.0)) < 1e-4, "{last:?}");
    // A missing texture is not a silent white mesh: the material's color, and a warning.
    let missing = |name: &str| (name == "m.mtl").then(|| mtl.as_bytes().to_vec());
    let (_, report) = import_mesh("quad.obj", obj.as_bytes(), &missing, &ImportOptions::default()).unwrap();
    assert_eq!(report.bake.textured_faces, 0);
    assert!(report.warnings.iter().any(|w| w.contains("tex.png")), "{:?}", report.warnings);
}
