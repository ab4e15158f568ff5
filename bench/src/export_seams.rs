//! Seams of the glTF export in a standard viewer, before (the runtime layout with padding 2)
//! and after (the viewer layout): every mesh exported both ways, read back and measured by
//! [`crate::viewer_seams`] at viewer mips 0 to 3, with the texture size each layout costs.

use std::fmt::Write as _;
use std::sync::Arc;

use meshcolors::{ColorStorage as _, LinearRgba, Mesh, MeshColors, Resolution, Rgba16};
use meshcolors_io::{ExportLayout, ExportOptions, export_gltf};

use crate::report::Report;
use crate::rng::XorShift64;
use crate::viewer_seams::{SeamStats, read_glb, seam_stats};

/// Viewer mips measured after level 0.
pub const LEVELS: u32 = 3;

/// Points per shared edge (middles of equal parts).
pub const POINTS_PER_EDGE: u32 = 8;

/// Mesh colors with an independent random color per vertex (`R = 1`: vertex colors only).
pub fn random_vertex_colors(mesh: Mesh, seed: u64) -> MeshColors<Rgba16> {
    let mut colors = MeshColors::<Rgba16>::new(Arc::new(mesh), Resolution::ONE, LinearRgba::ZERO)
        .unwrap_or_else(|e| panic!("vertex colors: {e}"));
    let mut rng = XorShift64(seed | 1);
    for s in colors.vertex_samples_mut() {
        *s = Rgba16::from_linear(LinearRgba::new(rng.fraction(), rng.fraction(), rng.fraction(), 1.0));
    }
    colors
}

/// One export measured.
#[derive(Debug, Clone)]
pub struct Measured {
    /// Texture texels over all pages.
    pub texels: u64,
    /// First page's size.
    pub image_size: [u32; 2],
    /// Pages (images).
    pub pages: u32,
    /// Protected viewer mips (every face).
    pub protected: u32,
    /// Per viewer mip 0 ..= LEVELS.
    pub seams: Vec<SeamStats>,
}

/// Exports `colors` with `layout` and measures the seams.
pub fn measure(colors: &MeshColors<Rgba16>, layout: ExportLayout) -> Result<Measured, String> {
    let options = ExportOptions { layout, ..ExportOptions::default() };
    let export = export_gltf(colors, "m", &options).map_err(|e| e.to_string())?;
    let mesh = read_glb(&export.files[0].bytes, LEVELS)?;
    let r = &export.report;
    Ok(Measured {
        texels: r.viewer.as_ref().map_or(r.runtime_texels, |v| v.texels),
        image_size: r.image_size,
        pages: r.pages,
        protected: r.protected_levels,
        seams: seam_stats(&mesh, LEVELS, POINTS_PER_EDGE),
    })
}

/// The cases: named mesh colors.
pub fn cases(dragon: Option<&std::path::Path>) -> Result<Vec<(String, MeshColors<Rgba16>)>, String> {
    let mut out = vec![
        ("bunny, random color per vertex".to_string(), random_vertex_colors(meshcolors::assets::stanford_bunny(), 7)),
        (
            "torus 48×24, random color per vertex".to_string(),
            random_vertex_colors(meshcolors::procedural::torus(48, 24, 1.0, 0.35), 11),
        ),
    ];
    for r in [4u64, 16] {
        let mesh = Arc::new(meshcolors::assets::stanford_bunny());
        let res = Resolution::from_segments(r).map_err(|e| e.to_string())?;
        let mut c = MeshColors::<Rgba16>::new(mesh, res, LinearRgba::ZERO).map_err(|e| e.to_string())?;
        c.fill_with(stripes).expect("a finite field");
        out.push((format!("bunny, thin stripes at R = {r}"), c));
    }
    if let Some(path) = dragon {
        let bytes = std::fs::read(path).map_err(|e| format!("{}: {e}", path.display()))?;
        let name = path.to_string_lossy();
        let (colors, _) =
            meshcolors_io::import_mesh(&name, &bytes, &|_: &str| None, &meshcolors_io::ImportOptions::default())
                .map_err(|e| e.to_string())?;
        let faces = colors.mesh().face_count();
        let mesh =
            Mesh::new(colors.mesh().positions().to_vec(), colors.mesh().faces().to_vec()).map_err(|e| e.to_string())?;
        out.push((format!("dragon ({faces} faces), random color per vertex"), random_vertex_colors(mesh, 13)));
    }
    Ok(out)
}

/// Thin dark lines on a light ground (high contrast at every scale).
pub fn stripes(p: meshcolors::DVec3) -> LinearRgba {
    let line = ((23.0 * (p.x + 0.7 * p.y - 0.4 * p.z)).sin() * 0.5 + 0.5).powi(16);
    LinearRgba::new(0.9, 0.85, 0.7, 1.0).lerp(LinearRgba::new(0.02, 0.03, 0.1, 1.0), line)
}

/// Runs every case both ways; `command` is what reproduces it.
pub fn run(dragon: Option<&std::path::Path>, command: &str) -> Result<Report, String> {
    let mut md = String::new();
    let mut csv = String::from("mesh,layout,pages,texels,width,height,protected,level,points,mean,p99,max\n");
    let _ = writeln!(md, "# Export seams in a standard viewer\n");
    let _ = writeln!(md, "Machine: {}. Command: `{command}`.\n", crate::machine_description());
    let _ = writeln!(
        md,
        "Each mesh exported as GLB twice: **before**, one level of the runtime atlas with padding 2 \
         (`--layout runtime`, the export until now), and **after**, the viewer layout (the default, gutters \
         that extend each face's own field; and with `--gutter unfolded`, gutters that hold the \
         neighbouring faces unfolded). \
         Read back without the exporter's code (`bench/src/viewer_seams.rs`): box mips in linear light, \
         bilinear lookups (clamp to edge) on both sides of every shared edge at the middles of {} equal parts. \
         Figures are 8-bit sRGB steps (largest RGB difference): mean / p99 / max per viewer mip.\n",
        POINTS_PER_EDGE
    );
    let _ = writeln!(
        md,
        "| mesh | layout | pages × first page | texels | protected mips | mip 0 | mip 1 | mip 2 | mip 3 |"
    );
    let _ = writeln!(md, "|---|---|---|---|---|---|---|---|---|");
    for (name, colors) in cases(dragon)? {
        let unfolded = ExportLayout::Viewer {
            texel_density: None,
            min_block_texels: 4,
            gutter: meshcolors::atlas::viewer::ViewerGutter::Unfolded,
        };
        for (label, layout) in
            [("before", ExportLayout::Runtime), ("after", ExportLayout::VIEWER), ("after, unfolded gutters", unfolded)]
        {
            let m = measure(&colors, layout)?;
            let cells: Vec<String> =
                m.seams.iter().map(|s| format!("{:.2} / {:.1} / {:.1}", s.mean, s.p99, s.max)).collect();
            let _ = writeln!(
                md,
                "| {name} | {label} | {} × {} × {} | {} | {} | {} |",
                m.pages,
                m.image_size[0],
                m.image_size[1],
                m.texels,
                m.protected,
                cells.join(" | ")
            );
            for s in &m.seams {
                let _ = writeln!(
                    csv,
                    "{name},{label},{},{},{},{},{},{},{},{:.4},{:.4},{:.4}",
                    m.pages,
                    m.texels,
                    m.image_size[0],
                    m.image_size[1],
                    m.protected,
                    s.level,
                    s.points,
                    s.mean,
                    s.p99,
                    s.max
                );
            }
        }
    }
    Ok(Report { markdown: md, csv, plot: None })
}
