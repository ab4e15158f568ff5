//! Seams of the default glTF export as a standard viewer shows them (read back by
//! `meshcolors_bench::viewer_seams`, which shares no code with the exporter), on meshes with
//! an independent random color per vertex: the targets at viewer mips 0 and 1, in
//! 8-bit sRGB steps. With `MESHCOLOR_LARGE_PLY` (`scripts/test.sh` sets it to the 202 520-face
//! dragon scan) that mesh too.

use meshcolors_bench::export_seams::{cases, measure};
use meshcolors_io::ExportLayout;

#[test]
fn the_default_export_meets_the_seam_targets_on_random_vertex_colors() {
    let large = std::env::var_os("MESHCOLOR_LARGE_PLY").map(std::path::PathBuf::from);
    let mut seen = 0;
    for (name, colors) in cases(large.as_deref()).unwrap() {
        if !name.contains("random color per vertex") {
            continue;
        }
        seen += 1;
        let after = measure(&colors, ExportLayout::VIEWER).unwrap();
        let (l0, l1) = (after.seams[0], after.seams[1]);
        eprintln!("{name}: mip 0 {l0:?}\n  mip 1 {l1:?}");
        assert!(l0.points > 1000, "{name}: {l0:?}");
        assert!(l0.p99 <= 4.0 && l0.max <= 16.0, "{name}: level 0 {l0:?}");
        assert!(l1.p99 <= 8.0, "{name}: level 1 {l1:?}");
        assert!(after.protected >= 1, "{name}");
        // The export before the viewer layout misses the level-1 target by far, so the check
        // can tell them apart.
        let before = measure(&colors, ExportLayout::Runtime).unwrap();
        assert!(before.seams[1].p99 > 4.0 * l1.p99.max(1.0), "{name}: before {:?}", before.seams[1]);
    }
    assert!(seen >= 2);
}
