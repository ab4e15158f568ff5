//! Round trips through the project file and the glTF export, baking, the export's PNG
//! precision and mip gutter, and bad input.

use std::sync::Arc;

use meshcolors::{ColorStorage as _, LinearRgba, MeshColors, Resolution, Rgba16};
use meshcolors_io::{DEFAULT_EXPORT_PADDING, corner_bleed, export_atlas, image_size, mip_bleed};
use meshcolors_io::{
    ExportContent, ExportOptions, ImportOptions, Project, ResolutionChoice, export_gltf, import_mesh, read_gltf,
    read_project, write_project,
};

/// A colorful torus with mixed resolutions (1, 2, 4, 8), painted by a smooth function.
fn painted_torus() -> MeshColors<Rgba16> {
    let mesh = Arc::new(meshcolors::procedural::torus(24, 12, 1.0, 0.35));
    let res = (0..mesh.face_count()).map(|f| Resolution::from_log2((f % 4) as u8).unwrap()).collect();
    let mut colors = MeshColors::with_resolutions(mesh, res, LinearRgba::ZERO).unwrap();
    colors
        .fill_with(|p| {
            LinearRgba::new(
                0.5 + 0.5 * (3.0 * p.x).sin(),
                0.5 + 0.5 * (2.0 * p.y + p.z).cos(),
                (p.z * p.z).min(1.0),
                1.0,
            )
        })
        .expect("a finite field");
    colors
}

fn no_files(_: &str) -> Option<Vec<u8>> {
    None
}

#[test]
fn project_round_trip_is_bit_identical() {
    let colors = painted_torus();
    let project = Project {
        colors: colors.clone(),
        name: "torus".into(),
        base_color: LinearRgba::new(0.1, 0.2, 0.3, 1.0),
        adaptive_cap: Resolution::from_segments(64).ok(),
        layers: None,
    };
    let bytes = write_project(&project, &ExportOptions::default()).unwrap();
    let back = read_project(&bytes).unwrap();
    assert_eq!(back.name, "torus");
    assert_eq!(back.base_color, project.base_color);
    assert_eq!(back.adaptive_cap, project.adaptive_cap);
    assert_eq!(back.colors.mesh().positions(), colors.mesh().positions());
    assert_eq!(back.colors.mesh().faces(), colors.mesh().faces());
    assert_eq!(back.colors.face_resolutions(), colors.face_resolutions());
    assert_eq!(back.colors.vertex_samples(), colors.vertex_samples());
    for e in 0..colors.mesh().edge_count() {
        assert_eq!(back.colors.edge_samples(e), colors.edge_samples(e));
    }
    for f in 0..colors.mesh().face_count() {
        assert_eq!(back.colors.face_samples(f), colors.face_samples(f));
    }
    // The project is also a plain glTF that the glTF reader opens, with the same geometry.
    let mut gltf = read_gltf(&bytes, &no_files).unwrap();
    gltf.weld();
    assert_eq!(gltf.faces.len(), colors.mesh().face_count());
    assert_eq!(gltf.positions.len(), colors.mesh().vertex_count());
}

#[test]
fn a_damaged_project_is_refused_with_a_reason() {
    let project = Project {
        colors: painted_torus(),
        name: "t".into(),
        base_color: LinearRgba::ZERO,
        adaptive_cap: None,
        layers: None,
    };
    let bytes = write_project(&project, &ExportOptions::default()).unwrap();
    // Flip one byte in the middle of the binary chunk's samples: the checksum catches it
    // (or the structure check does, if the byte is elsewhere).
    for at in [bytes.len() / 2, bytes.len() - 5, 30] {
        let mut bad = bytes.clone();
        bad[at] ^= 0x5a;
        let _ = read_project(&bad); // must not panic; may succeed only if the byte was padding
    }
    for cut in [0, 3, 11, 20, bytes.len() / 3, bytes.len() - 1] {
        let err = read_project(&bytes[..cut]).unwrap_err().to_string();
        assert!(!err.is_empty());
        assert!(read_gltf(&bytes[..cut], &no_files).is_err(), "cut at {cut}");
    }
}

#[test]
fn export_then_import_gives_the_same_geometry() {
    let colors = painted_torus();
    let mesh = colors.mesh();
    for content in [ExportContent::Atlas { level: 0 }, ExportContent::VertexColors, ExportContent::PlainMesh] {
        for binary in [true, false] {
            let options = ExportOptions { content, binary, ..ExportOptions::default() };
            let export = export_gltf(&colors, "torus", &options).unwrap();
            let files = export.files.clone();
            let resolve = move |name: &str| files.iter().find(|f| f.name == name).map(|f| f.bytes.clone());
            let mut back = read_gltf(&export.files[0].bytes, &resolve).unwrap();
            back.weld();
            assert_eq!(back.faces.len(), mesh.face_count(), "{content:?}");
            assert_eq!(back.positions.len(), mesh.vertex_count(), "{content:?}");
            // Same triangles as position triples (vertex order may differ after splitting).
            let key = |p: meshcolors::DVec3| [p.x as f32, p.y as f32, p.z as f32].map(f32::to_bits);
            let mut want: Vec<_> = mesh.faces().iter().map(|f| f.map(|v| key(mesh.positions()[v as usize]))).collect();
            let mut got: Vec<_> = back.faces.iter().map(|f| f.map(|v| key(back.positions[v as usize]))).collect();
            want.sort_unstable();
            got.sort_unstable();
            assert_eq!(want, got, "{content:?}");
            if content == ExportContent::VertexColors {
                let c = back.colors.as_ref().unwrap();
                let v0 = colors.vertex_samples()[0].to_linear();
                assert!(c.iter().any(|x| x.max_abs_diff(v0) < 1e-6));
            }
        }
    }
}

#[test]
fn baking_the_exported_atlas_gives_back_the_colors() {
    // Uniform R = 4, so that the re-import at Fixed(4) has the same lattice, and an export
    // density too small to raise it: one texel per lattice step, so the bake reads each
    // lattice point at a texel centre without averaging over a cell.
    let mesh = Arc::new(meshcolors::procedural::icosphere(2));
    let mut colors = MeshColors::<Rgba16>::new(mesh, Resolution::from_segments(4).unwrap(), LinearRgba::ZERO).unwrap();
    colors
        .fill_with(|p| LinearRgba::new(0.5 + 0.4 * p.x, 0.5 + 0.4 * (4.0 * p.y).sin(), 0.5 + 0.4 * p.z, 1.0))
        .expect("a finite field");
    let layout = meshcolors_io::ExportLayout::Viewer {
        texel_density: Some(1e-9),
        min_block_texels: 4,
        gutter: meshcolors::atlas::viewer::ViewerGutter::Extended,
    };
    let export = export_gltf(&colors, "ball", &ExportOptions { layout, ..ExportOptions::default() }).unwrap();
    let options = ImportOptions {
        resolution: ResolutionChoice::Fixed(Resolution::from_segments(4).unwrap()),
        ..ImportOptions::default()
    };
    let (baked, report) = import_mesh("ball.glb", &export.files[0].bytes, &no_files, &options).unwrap();
    assert_eq!(report.bake.textured_faces, colors.mesh().face_count());
    assert_eq!(baked.sample_count(), colors.sample_count());
    // Error bound: 8-bit sRGB quantization, at most half a step times the slope of the sRGB
    // decode (< 2.3 on [0, 1]) = 0.0045 in linear; the lattice points sit on texel centres,
    // so the bilinear lookup adds nothing.
    let bound = 0.5 / 255.0 * 2.3;
    // Export and import renumber vertices and faces: match lattice points by position.
    let points = |c: &MeshColors<Rgba16>| {
        let mut out = Vec::new();
        for f in 0..c.mesh().face_count() {
            let [p0, p1, p2] = c.mesh().face_positions(f);
            for b in 0..=4u32 {
                for a in 0..=4 - b {
                    let p = p0 + (p1 - p0) * (f64::from(a) / 4.0) + (p2 - p0) * (f64::from(b) / 4.0);
                    let meshcolors::LatticeRef::Stored(k) = c.lattice_ref(f, a, b).unwrap() else { panic!() };
                    out.push((p, c.get(k).unwrap()));
                }
            }
        }
        out
    };
    let want = points(&colors);
    let got = points(&baked);
    let mut worst = 0.0f64;
    for (p, c) in &got {
        let (_, w) = want.iter().min_by(|x, y| x.0.distance(*p).total_cmp(&y.0.distance(*p))).unwrap();
        worst = worst.max(c.max_abs_diff(*w));
    }
    assert!(worst <= bound, "worst {worst} > {bound}");
    assert!(worst > 0.0, "8-bit quantization must show");
}

#[test]
fn the_png_holds_the_atlas_within_half_an_srgb_step() {
    let colors = painted_torus();
    let chain = meshcolors::MipChain::new(colors.clone()).unwrap();
    let options = ExportOptions::default();
    let atlas = export_atlas(&chain, &options).unwrap();
    let png = meshcolors_io::level_png(&atlas, 0, 0).unwrap();
    let img = image::load_from_memory(&png).unwrap().to_rgba8();
    assert_eq!([img.width(), img.height()], image_size(atlas.layout(), 0));
    let tex = atlas.level(0);
    let bpt = atlas.format().bytes_per_texel();
    let mut worst = 0.0f64;
    for y in 0..tex.height {
        for x in 0..tex.width {
            let at = tex.offset(0, x, y, bpt);
            let c = atlas.format().decode(&tex.data[at..at + bpt]);
            let p = img.get_pixel(x, y).0;
            for (lin, byte) in c.0.iter().zip(p).take(3) {
                if (0.0..=1.0).contains(lin) {
                    let enc = meshcolors::linear_to_srgb(*lin);
                    worst = worst.max((enc - f64::from(byte) / 255.0).abs());
                }
            }
        }
    }
    assert!(worst <= 0.5 / 255.0 + 1e-9, "worst {worst}");
}

#[test]
fn gutter_protects_more_viewer_mips_with_more_padding() {
    let colors = painted_torus();
    let chain = meshcolors::MipChain::new(colors).unwrap();
    let mut protected = Vec::new();
    for padding in [1, 2, 4, 8] {
        let atlas = export_atlas(&chain, &ExportOptions { padding, ..ExportOptions::default() }).unwrap();
        let bleed = mip_bleed(atlas.layout(), 0, 6);
        assert_eq!(bleed[0], 0.0, "level 0 never reads outside a block (padding {padding})");
        protected.push(bleed.iter().skip(1).take_while(|&&w| w == 0.0).count());
    }
    assert!(protected.windows(2).all(|w| w[0] <= w[1]), "{protected:?}");
    let default = [1, 2, 4, 8].iter().position(|&p| p == DEFAULT_EXPORT_PADDING).unwrap();
    assert!(protected[default] >= 1, "{protected:?}");
}

#[test]
fn bad_input_is_an_error_not_a_panic() {
    let cases: Vec<(&str, Vec<u8>)> = vec![
        ("bad.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 7\n".to_vec()),
        ("bad.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 2 3\n".to_vec()),
        ("nan.obj", b"v nan 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n".to_vec()),
        ("inf.obj", b"v 1e999 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n".to_vec()),
        ("counts.ply", b"ply\nformat ascii 1.0\nelement vertex 5\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n".to_vec()),
        ("huge.ply", b"ply\nformat binary_little_endian 1.0\nelement vertex 4000000000\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n".to_vec()),
        ("missing.gltf", br#"{"asset":{"version":"2.0"},"buffers":[{"uri":"missing.bin","byteLength":36}],"bufferViews":[{"buffer":0,"byteLength":36}],"accessors":[{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3"}],"meshes":[{"primitives":[{"attributes":{"POSITION":0}}]}],"nodes":[{"mesh":0}],"scenes":[{"nodes":[0]}]}"#.to_vec()),
        ("short.gltf", br#"{"asset":{"version":"2.0"},"buffers":[{"uri":"data:application/octet-stream;base64,AAAA","byteLength":36}],"bufferViews":[{"buffer":0,"byteLength":36}],"accessors":[{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3"}],"meshes":[{"primitives":[{"attributes":{"POSITION":0}}]}],"nodes":[{"mesh":0}],"scenes":[{"nodes":[0]}]}"#.to_vec()),
        ("overrun.gltf", br#"{"asset":{"version":"2.0"},"buffers":[{"uri":"data:application/octet-stream;base64,AAAAAAAAAAAAAAAA","byteLength":12}],"bufferViews":[{"buffer":0,"byteLength":12}],"accessors":[{"bufferView":0,"componentType":5126,"count":300,"type":"VEC3"}],"meshes":[{"primitives":[{"attributes":{"POSITION":0}}]}],"nodes":[{"mesh":0}],"scenes":[{"nodes":[0]}]}"#.to_vec()),
        ("garbage.glb", b"glTF\x02\0\0\0\xff\xff\xff\x7f".to_vec()),
        // Out-of-range references and an image without a MIME type (the gltf crate's own
        // validation panics on these; found by the fuzzer).
        ("badref.gltf", br#"{"asset":{"version":"2.0"},"accessors":[],"meshes":[{"primitives":[{"attributes":{"POSITION":7}}]}],"nodes":[{"mesh":0}],"scenes":[{"nodes":[0]}]}"#.to_vec()),
        ("nomime.gltf", br#"{"asset":{"version":"2.0"},"buffers":[{"byteLength":4,"uri":"data:application/octet-stream;base64,AAAAAA=="}],"bufferViews":[{"buffer":0,"byteLength":4}],"images":[{"bufferView":0}],"textures":[{"source":0}],"meshes":[],"scenes":[{"nodes":[]}]}"#.to_vec()),
        ("badindex.ply", b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 9\n".to_vec()),
        ("notjson.gltf", b"{ this is not json".to_vec()),
        ("empty.obj", Vec::new()),
        ("unknown.xyz", b"1 2 3".to_vec()),
    ];
    for (name, bytes) in cases {
        let result = import_mesh(name, &bytes, &no_files, &ImportOptions::default());
        let err = result.err().unwrap_or_else(|| panic!("{name} imported"));
        let text = err.to_string();
        assert!(text.len() > 10, "{name}: {text}");
    }
    // An absurd resolution is refused before allocating.
    let obj = b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
    let options = ImportOptions {
        resolution: ResolutionChoice::Fixed(Resolution::MAX),
        sample_limit: 1000,
        ..ImportOptions::default()
    };
    assert!(import_mesh("tri.obj", obj, &no_files, &options).is_err());
    assert!(
        import_mesh(
            "tri.obj",
            obj,
            &no_files,
            &ImportOptions { resolution: ResolutionChoice::TexelDensity(f64::NAN), ..ImportOptions::default() }
        )
        .is_err()
    );
}

#[test]
fn obj_with_uv_seams_welds_into_one_surface() {
    // Two triangles of a quad, split along a UV seam (each has its own copy of the shared edge).
    let obj = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 0\nv 1 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nf 1/1 2/2 3/3\nf 5/1 6/3 4/4\n";
    let (colors, report) = import_mesh("seam.obj", obj.as_bytes(), &no_files, &ImportOptions::default()).unwrap();
    assert_eq!(report.welded, 2);
    assert_eq!(colors.mesh().vertex_count(), 4);
    let (_, interior, _) = colors.mesh().edge_kind_counts();
    assert_eq!(interior, 1, "the seam edge is shared");
}

#[test]
fn the_bleed_model_matches_real_box_mips_and_bilinear_lookups() {
    // For a sample of faces: an image that is 1 on the face's padded block and 0 elsewhere,
    // box-filtered down m times as a viewer does, and sampled bilinearly (clamp to edge) at
    // the face's corners: 1 minus that is the foreign weight, which the model must give
    // (exactly away from the image's edge, as an upper bound at it).
    let colors = painted_torus();
    let chain = meshcolors::MipChain::new(colors).unwrap();
    let atlas = export_atlas(&chain, &ExportOptions::default()).unwrap();
    let layout = atlas.layout();
    let [w, h] = image_size(layout, 0).map(|x| x as usize);
    let mut exact = 0;
    for face in (0..layout.face_count()).step_by(29) {
        let [bx, by, bs] = layout.block_rect(layout.face(face).block as usize, 0).map(|x| x as usize);
        let mut img: Vec<f64> = (0..w * h)
            .map(|i| f64::from(u8::from((bx..bx + bs).contains(&(i % w)) && (by..by + bs).contains(&(i / w)))))
            .collect();
        let (mut mw, mut mh) = (w, h);
        for m in 0..=3u32 {
            if m > 0 {
                let (nw, nh) = (mw / 2, mh / 2);
                img = (0..nw * nh)
                    .map(|i| {
                        let (x, y) = (2 * (i % nw), 2 * (i / nw));
                        (img[y * mw + x] + img[y * mw + x + 1] + img[(y + 1) * mw + x] + img[(y + 1) * mw + x + 1])
                            / 4.0
                    })
                    .collect();
                (mw, mh) = (nw, nh);
            }
            let scale = f64::from(1u32 << m);
            let mut worst = 0.0f64;
            let mut near_edge = false;
            for coord in layout.face_coords(face) {
                let c = coord.at_level(0);
                let (px, py) = ((f64::from(c[0]) + 0.5) / scale - 0.5, (f64::from(c[1]) + 0.5) / scale - 0.5);
                let (x0, y0) = (px.floor(), py.floor());
                let (fx, fy) = (px - x0, py - y0);
                near_edge |= x0 < 0.0 || y0 < 0.0 || x0 + 1.0 >= mw as f64 || y0 + 1.0 >= mh as f64;
                let at = |x: f64, y: f64| {
                    let xi = (x.max(0.0) as usize).min(mw - 1);
                    let yi = (y.max(0.0) as usize).min(mh - 1);
                    img[yi * mw + xi]
                };
                let v = at(x0, y0) * (1.0 - fx) * (1.0 - fy)
                    + at(x0 + 1.0, y0) * fx * (1.0 - fy)
                    + at(x0, y0 + 1.0) * (1.0 - fx) * fy
                    + at(x0 + 1.0, y0 + 1.0) * fx * fy;
                worst = worst.max(1.0 - v);
            }
            let model = corner_bleed(layout, 0, face, m);
            if near_edge {
                assert!(worst <= model + 1e-12, "face {face} mip {m}: measured {worst} above the bound {model}");
            } else {
                assert!((worst - model).abs() < 1e-12, "face {face} mip {m}: measured {worst}, model {model}");
                exact += 1;
            }
        }
    }
    assert!(exact >= 50, "{exact} exact comparisons");
}

#[test]
fn the_exact_filtering_extension_carries_every_level_and_the_4d_coordinates() {
    use meshcolors_io::{COORD_ATTRIBUTE, EXACT_FILTERING_EXTENSION, LOD_ATTRIBUTE};
    let colors = painted_torus();
    let chain = meshcolors::MipChain::new(colors.clone()).unwrap();
    let export = export_gltf(&colors, "t", &ExportOptions::default()).unwrap();
    let glb = meshcolors_io::read_glb(&export.files[0].bytes).unwrap();
    let json = &glb.json;
    assert!(json["extensionsUsed"].as_array().unwrap().iter().any(|e| e == EXACT_FILTERING_EXTENSION));
    assert!(json["extensionsRequired"].is_null(), "the fallback works without it");
    let mut corners = 0;
    for prim in json["meshes"][0]["primitives"].as_array().unwrap() {
        let ext = &prim["extensions"][EXACT_FILTERING_EXTENSION];
        let levels = ext["levels"].as_array().unwrap();
        assert_eq!(levels.len(), chain.level_count());
        assert_eq!(ext["levelSizes"].as_array().unwrap().len(), levels.len());
        for t in levels {
            // Level textures: bilinear without mips, clamped.
            let sampler =
                &json["samplers"][json["textures"][t.as_u64().unwrap() as usize]["sampler"].as_u64().unwrap() as usize];
            assert_eq!(sampler["minFilter"], 9729);
        }
        let vertices = json["accessors"][prim["attributes"]["POSITION"].as_u64().unwrap() as usize]["count"].as_u64();
        for a in [COORD_ATTRIBUTE, LOD_ATTRIBUTE] {
            let acc = &json["accessors"][prim["attributes"][a].as_u64().unwrap() as usize];
            assert_eq!(acc["count"].as_u64(), vertices, "{a}");
            assert_eq!(acc["type"], "VEC4", "{a}");
        }
        // Every face corner is its own vertex (the corner index and the face's spacing).
        let indices = json["accessors"][prim["indices"].as_u64().unwrap() as usize]["count"].as_u64();
        assert_eq!(vertices, indices);
        corners += json["accessors"][prim["indices"].as_u64().unwrap() as usize]["count"].as_u64().unwrap();
    }
    assert_eq!(corners as usize, 3 * colors.mesh().face_count());
    // Without it: no extension, no attributes, no level images.
    let plain =
        export_gltf(&colors, "t", &ExportOptions { exact_filtering: false, ..ExportOptions::default() }).unwrap();
    let glb = meshcolors_io::read_glb(&plain.files[0].bytes).unwrap();
    assert!(glb.json["extensionsUsed"].is_null());
    assert!(glb.json["meshes"][0]["primitives"][0]["attributes"][COORD_ATTRIBUTE].is_null());
    assert!(plain.files[0].bytes.len() < export.files[0].bytes.len());
}
