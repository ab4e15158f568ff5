//! PLY import: ASCII and binary in both byte orders, attributes, polygons, and bad input.

use meshcolors_io::{IoError, read_ply};

const ASCII_QUAD: &str = "ply\nformat ascii 1.0\ncomment a unit quad\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\nproperty uchar red\nproperty uchar green\nproperty uchar blue\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0 255 0 0\n1 0 0 0 255 0\n1 1 0 0 0 255\n0 1 0 255 255 255\n4 0 1 2 3\n";

fn binary(big: bool) -> Vec<u8> {
    let order = if big { "binary_big_endian" } else { "binary_little_endian" };
    let header = format!(
        "ply\nformat {order} 1.0\nelement vertex 3\nproperty double x\nproperty double y\nproperty double z\nproperty float nx\nproperty float ny\nproperty float nz\nelement edge 1\nproperty int a\nproperty int b\nelement face 1\nproperty uchar flags\nproperty list uchar uint vertex_indices\nend_header\n"
    );
    let mut out = header.into_bytes();
    let f64b = |x: f64| if big { x.to_be_bytes().to_vec() } else { x.to_le_bytes().to_vec() };
    let f32b = |x: f32| if big { x.to_be_bytes().to_vec() } else { x.to_le_bytes().to_vec() };
    let i32b = |x: i32| if big { x.to_be_bytes().to_vec() } else { x.to_le_bytes().to_vec() };
    let u32b = |x: u32| if big { x.to_be_bytes().to_vec() } else { x.to_le_bytes().to_vec() };
    for p in [[0.0, 0.0, 0.0], [2.0, 0.0, 0.5], [0.0, 3.0, -1.0]] {
        for c in p {
            out.extend(f64b(c));
        }
        for c in [0.0f32, 0.0, 1.0] {
            out.extend(f32b(c));
        }
    }
    out.extend(i32b(0));
    out.extend(i32b(1));
    out.push(7);
    out.push(3);
    for i in [0u32, 1, 2] {
        out.extend(u32b(i));
    }
    out
}

#[test]
fn reads_ascii_with_colors_and_triangulates_polygons() {
    let m = read_ply(ASCII_QUAD.as_bytes()).unwrap();
    assert_eq!(m.positions.len(), 4);
    assert_eq!(m.faces, vec![[0, 1, 2], [0, 2, 3]]);
    let colors = m.colors.as_ref().unwrap();
    assert_eq!(colors[0].0, [1.0, 0.0, 0.0, 1.0]);
    // 8-bit sRGB 255 is linear 1; the conversion is the sRGB curve.
    assert!(m.normals.is_none());
    m.to_mesh().unwrap();
}

#[test]
fn reads_binary_in_both_byte_orders_and_skips_other_elements() {
    for big in [false, true] {
        let m = read_ply(&binary(big)).unwrap();
        assert_eq!(m.positions[1].to_array(), [2.0, 0.0, 0.5]);
        assert_eq!(m.positions[2].to_array(), [0.0, 3.0, -1.0]);
        assert_eq!(m.faces, vec![[0, 1, 2]]);
        assert_eq!(m.normals.as_ref().unwrap()[0].to_array(), [0.0, 0.0, 1.0]);
    }
}

#[test]
fn bad_files_are_clear_errors() {
    let cases: Vec<(Vec<u8>, &str)> = vec![
        (b"not a ply".to_vec(), "end_header"),
        (b"ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nend_header\n1 2\n".to_vec(), "lacks x, y or z"),
        (ASCII_QUAD.replace("element vertex 4", "element vertex 5").into_bytes(), "truncated"),
        (ASCII_QUAD.replace("element vertex 4", "element vertex 99999999999").into_bytes(), "99999999999"),
        (ASCII_QUAD.replace("4 0 1 2 3", "4 0 1 2 -3").into_bytes(), "vertex index -3"),
        (ASCII_QUAD.replace("1 1 0 0 0 255", "1 abc 0 0 0 255").into_bytes(), "not a number"),
        (ASCII_QUAD.replace("format ascii 1.0", "format utf9 1.0").into_bytes(), "unsupported"),
        (binary(false)[..binary(false).len() - 3].to_vec(), "truncated"),
    ];
    for (bytes, needle) in cases {
        let err = read_ply(&bytes).unwrap_err();
        assert!(err.to_string().contains(needle), "{err} should mention {needle:?}");
    }
    // Out-of-range indices and NaN positions are rejected when the mesh is made.
    let out_of_range = read_ply(ASCII_QUAD.replace("4 0 1 2 3", "3 0 1 9").as_bytes()).unwrap();
    assert!(matches!(out_of_range.to_mesh(), Err(IoError::Mesh(_))));
    let nan = read_ply(ASCII_QUAD.replace("1 0 0 0 255 0", "nan 0 0 0 255 0").as_bytes()).unwrap();
    assert!(nan.to_mesh().unwrap_err().to_string().contains("non-finite"));
}
