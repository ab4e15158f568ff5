//! OBJ and MTL files as other tools write them (`io/tests/data/obj/`, each written for its
//! case): missing material files and textures, several `mtllib` names on a line, texture paths
//! relative to the MTL file, backslash and absolute paths, attributes the file never defines.

use std::path::PathBuf;

use meshcolors::{ColorStorage as _, LinearRgba, MeshColors, Resolution, Rgba16};
use meshcolors_io::{ImportOptions, ImportReport, IoError, ResolutionChoice, import_mesh};

fn data() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/obj")
}

/// Imports `name` from the data folder; files it refers to are read relative to that folder,
/// by the path exactly as the reader asks for it (no separator translation here).
fn import(name: &str, options: &ImportOptions) -> Result<(MeshColors<Rgba16>, ImportReport), IoError> {
    let dir = data();
    let bytes = std::fs::read(dir.join(name)).unwrap();
    let resolve = move |rel: &str| std::fs::read(dir.join(rel)).ok();
    import_mesh(name, &bytes, &resolve, options)
}

const RED: LinearRgba = LinearRgba::new(1.0, 0.0, 0.0, 1.0);
const GREEN: LinearRgba = LinearRgba::new(0.0, 1.0, 0.0, 1.0);
const BLUE: LinearRgba = LinearRgba::new(0.0, 0.0, 1.0, 1.0);

/// The first and last sample along the edge from vertex 0 (u = 0) to vertex 1 (u = 1) of the
/// quad: on the texel centres of `red_blue.png`'s left (red) and right (blue) columns at R = 4.
fn along_the_bottom(colors: &MeshColors<Rgba16>) -> (LinearRgba, LinearRgba) {
    let e = colors.mesh().edges().iter().position(|e| *e == [0, 1]).unwrap();
    let s = colors.edge_samples(e);
    (s[0].to_linear(), s[s.len() - 1].to_linear())
}

fn assert_near(a: LinearRgba, b: LinearRgba, what: &str) {
    assert!(a.max_abs_diff(b) < 1e-4, "{what}: {a:?}, expected {b:?}");
}

/// The red and blue texture was found and baked.
fn assert_red_blue_baked(name: &str) {
    let (colors, report) = import(name, &ImportOptions::default()).unwrap();
    assert!(report.warnings.is_empty(), "{name}: {:?}", report.warnings);
    assert_eq!(report.bake.textured_faces, 2, "{name}");
    assert!(colors.face_resolutions().iter().all(|r| r.segments() == 4), "{name}");
    let (first, last) = along_the_bottom(&colors);
    assert_near(first, RED, name);
    assert_near(last, BLUE, name);
}

#[test]
fn a_missing_material_file_loads_the_mesh_with_the_default_material_and_a_warning() {
    let (colors, report) = import("missing_mtl.obj", &ImportOptions::default()).unwrap();
    assert_eq!(report.faces, 2);
    assert_eq!(report.bake.textured_faces, 0);
    let w = report.warnings.join("\n");
    assert!(w.contains("nowhere.mtl") && w.contains("missing"), "{w}");
    assert!(w.contains("\"paint\" is not defined"), "{w}");
    let base = ImportOptions::default().base_color;
    for v in colors.vertex_samples() {
        assert_near(v.to_linear(), base, "a vertex of the default material");
    }
}

#[test]
fn several_material_files_on_one_mtllib_line_are_all_read() {
    let options = ImportOptions {
        resolution: ResolutionChoice::Fixed(Resolution::from_segments(4).unwrap()),
        ..ImportOptions::default()
    };
    let (colors, report) = import("two_mtllibs.obj", &options).unwrap();
    assert!(report.warnings.is_empty(), "{:?}", report.warnings);
    // Face 0 uses `red` from first.mtl, face 1 `blue` from second.mtl: their interior samples.
    for (face, expected) in [(0, RED), (1, BLUE)] {
        let inside = colors.face_samples(face);
        assert!(!inside.is_empty());
        for s in inside {
            assert_near(s.to_linear(), expected, &format!("face {face}"));
        }
    }
}

#[test]
fn texture_paths_are_relative_to_the_material_file() {
    // textures/red_blue.png beside the OBJ is green: only the MTL's folder gives red and blue.
    assert_red_blue_baked("relative.obj");
}

#[test]
fn backslash_paths_are_found() {
    assert_red_blue_baked("backslash.obj");
}

#[test]
fn an_absolute_texture_path_falls_back_to_the_file_name_beside_the_material_file() {
    assert_red_blue_baked("absolute.obj");
}

#[test]
fn a_missing_texture_keeps_the_material_color_with_a_warning() {
    let (colors, report) = import("missing_texture.obj", &ImportOptions::default()).unwrap();
    assert_eq!(report.bake.textured_faces, 0);
    let w = report.warnings.join("\n");
    assert!(w.contains("gone.png") && w.contains("\"tinted\""), "{w}");
    for v in colors.vertex_samples() {
        assert_near(v.to_linear(), GREEN, "the material's Kd");
    }
}

#[test]
fn attributes_the_file_never_defines_are_dropped_with_a_warning() {
    let (colors, report) = import("undefined_attributes.obj", &ImportOptions::default()).unwrap();
    assert_eq!(report.faces, 2);
    assert_eq!(colors.mesh().positions().len(), 4);
    let w = report.warnings.join("\n");
    assert!(w.contains("1 faces (the first on line 6) reference texture coordinates"), "{w}");
    assert!(w.contains("2 faces (the first on line 6) reference normals"), "{w}");
}

#[test]
fn an_index_beyond_what_the_file_defines_is_an_error() {
    let e = import("vt_out_of_range.obj", &ImportOptions::default()).unwrap_err().to_string();
    assert!(e.contains("line 10") && e.contains("texture coordinate index 5"), "{e}");
}
