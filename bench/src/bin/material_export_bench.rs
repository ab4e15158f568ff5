//! `cargo run --release -p meshcolors-bench --bin material_export_bench [-- DRAGON.ply ...]`
//! (the committed figures: the 202k-face dragon, `scripts/fetch-dragon.sh res2`):
//! what the glTF PBR export costs against the base color alone (`meshcolors_io`'s viewer
//! layout, one GLB), on the bunny and on each PLY given (`scripts/fetch-dragon.sh`): the
//! material planes' composite, the export's time and the GLB's size, with the material painted
//! as smooth fields and as a random value per vertex (high contrast), and the import of that
//! GLB back with its channels (the height solve from the normal texture), on this machine's
//! CPU. Writes `docs/bench/material-export.md` and `.csv` (`MESHCOLOR_BENCH_OUT` overrides the
//! folder).
#![expect(clippy::print_stdout, clippy::print_stderr, reason = "a report on stdout")]

use std::fmt::Write as _;
use std::sync::Arc;
use std::time::Instant;

use meshcolors::layers::{
    Channel, LayerStack, MaterialPlanes, bump_depth, paint_layer_from_vertices, random_vertex_values,
};
use meshcolors::{Mesh, MipChain, Resolution, Rgba16};
use meshcolors_bench::{Report, machine_description, material_view};
use meshcolors_io::{
    ExportOptions, ImportOptions, MaterialSource, Progress, ResolutionChoice, export_gltf_of_chain_with,
    import_document,
};

/// One measured export.
struct Row {
    mesh: String,
    faces: usize,
    samples: u64,
    material: &'static str,
    planes_s: f64,
    base_s: f64,
    base_bytes: usize,
    pbr_s: f64,
    pbr_bytes: usize,
    textures: String,
    /// Importing the PBR GLB back with its channels (the height solved from the normal
    /// texture), and the height solve's conjugate-gradient iterations.
    import_s: f64,
    height_iterations: usize,
}

/// `chain` with the painted layer's channels replaced by a random value per vertex, linear
/// over each face (`meshcolors::layers::random_vertex_values`: a random color, roughness,
/// metal or not, emission and height per vertex), the levels rebuilt.
fn random_per_vertex(mut chain: MipChain<Rgba16>, stack: &mut LayerStack, seed: u64) -> MipChain<Rgba16> {
    let mesh = chain.base().mesh().clone();
    let values = random_vertex_values(mesh.vertex_count(), seed);
    let layer_id = stack.layers().last().expect("the painted layer").id();
    let base = chain.base_mut();
    paint_layer_from_vertices(stack, layer_id, base, &values).expect("paint");
    stack.composite_all(Channel::BaseColor, base).expect("composite");
    chain.rebuild().expect("levels");
    chain
}

fn run(name: &str, mesh: &Arc<Mesh>, resolution: Resolution, material: &'static str) -> Row {
    eprintln!("{name}: {material}");
    let (chain, mut stack) = material_view::painted_scene(mesh, resolution);
    let chain = if material == "random per vertex" { random_per_vertex(chain, &mut stack, 17) } else { chain };
    let t = Instant::now();
    let planes = MaterialPlanes::build(&stack, &chain).expect("planes");
    let planes_s = t.elapsed().as_secs_f64();
    let options = ExportOptions::default();
    let t = Instant::now();
    let base = export_gltf_of_chain_with(&chain, None, name, &options, &mut Progress::none()).expect("export");
    let base_s = t.elapsed().as_secs_f64();
    let source = MaterialSource { planes: &planes, bump_depth: bump_depth(mesh) };
    let t = Instant::now();
    let pbr = export_gltf_of_chain_with(&chain, Some(&source), name, &options, &mut Progress::none()).expect("export");
    let pbr_s = t.elapsed().as_secs_f64();
    let textures = pbr.report.material.as_ref().map_or_else(String::new, |m| m.textures.join(", "));
    let glb = &pbr.files.iter().find(|f| f.name.ends_with(".glb")).expect("one GLB").bytes;
    let at_resolution = ImportOptions { resolution: ResolutionChoice::Fixed(resolution), ..ImportOptions::default() };
    let t = Instant::now();
    let (_, channels, _) = import_document(&format!("{name}.glb"), glb, &|_| None, &at_resolution).expect("import");
    let import_s = t.elapsed().as_secs_f64();
    let height_iterations = channels.and_then(|c| c.height).map_or(0, |(_, h)| h.iterations);
    Row {
        mesh: name.to_owned(),
        faces: mesh.face_count(),
        samples: chain.base().sample_count(),
        material,
        planes_s,
        base_s,
        base_bytes: base.files.iter().map(|f| f.bytes.len()).sum(),
        pbr_s,
        pbr_bytes: pbr.files.iter().map(|f| f.bytes.len()).sum(),
        textures,
        import_s,
        height_iterations,
    }
}

fn main() {
    let r = |s: u64| Resolution::from_segments(s).expect("a resolution");
    let bunny = Arc::new(meshcolors::assets::stanford_bunny());
    let mut rows = vec![run("bunny", &bunny, r(8), "smooth fields"), run("bunny", &bunny, r(8), "random per vertex")];
    for path in std::env::args().skip(1) {
        let bytes = std::fs::read(&path).expect("read the PLY");
        let mut imported = meshcolors_io::read_ply(&bytes).expect("parse the PLY");
        imported.drop_repeated_vertex_faces();
        let mesh = Arc::new(imported.to_mesh().expect("a valid mesh"));
        let name = std::path::Path::new(&path).file_stem().map_or_else(String::new, |s| s.to_string_lossy().into());
        rows.push(run(&name, &mesh, r(2), "smooth fields"));
        rows.push(run(&name, &mesh, r(2), "random per vertex"));
    }
    let mib = |b: usize| {
        #[expect(clippy::cast_precision_loss, reason = "a display value")]
        let x = b as f64 / f64::from(1u32 << 20);
        x
    };
    let command =
        "cargo run --release -p meshcolors-bench --bin material_export_bench -- $(bash scripts/fetch-dragon.sh res2)";
    let mut md = String::new();
    let _ = writeln!(md, "# The glTF PBR export\n");
    let _ = writeln!(md, "Machine: {}; CPU only. Command: `{command}`.\n", machine_description());
    let _ = writeln!(
        md,
        "One GLB in the viewer layout (`ExportOptions::default()`), of a document whose paint layer holds every channel, as smooth fields of the position or as a random value per vertex, linear over each face (a random color, roughness, metal or not, emission and height per vertex). *Planes*: compositing the material planes from the layer stack (`MaterialPlanes::build`); *base color only*: the export without a material; *PBR*: with the metallic-roughness, emissive and normal textures (and a `TANGENT` per face corner); *import*: reading that GLB back with its channels (`import_document` at the document's resolution: the base color and material textures baked, the height solved from the normal texture by conjugate gradients with a multigrid preconditioner, *iterations* of which). One run each (wall clock).\n"
    );
    let _ = writeln!(
        md,
        "| mesh | faces | samples | material | planes | base color only | GLB | PBR | GLB | PBR textures | import | iterations |\n|---|---|---|---|---|---|---|---|---|---|---|---|"
    );
    let mut csv = String::from(
        "mesh,faces,samples,material,planes_s,base_s,base_bytes,pbr_s,pbr_bytes,textures,import_s,height_iterations\n",
    );
    for row in &rows {
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {:.2} s | {:.2} s | {:.1} MiB | {:.2} s | {:.1} MiB | {} | {:.2} s | {} |",
            row.mesh,
            row.faces,
            row.samples,
            row.material,
            row.planes_s,
            row.base_s,
            mib(row.base_bytes),
            row.pbr_s,
            mib(row.pbr_bytes),
            row.textures,
            row.import_s,
            row.height_iterations
        );
        let _ = writeln!(
            csv,
            "{},{},{},{},{:.4},{:.4},{},{:.4},{},{},{:.4},{}",
            row.mesh,
            row.faces,
            row.samples,
            row.material,
            row.planes_s,
            row.base_s,
            row.base_bytes,
            row.pbr_s,
            row.pbr_bytes,
            row.textures.replace(", ", " "),
            row.import_s,
            row.height_iterations
        );
    }
    println!("{md}");
    let report = Report { markdown: md, csv, plot: None };
    report.write_to_bench_dir("material-export");
}
