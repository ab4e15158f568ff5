//! Every WGSL file in `shaders/` parses and validates with naga, with every pipeline
//! constant value the renderer uses, and translates to GLSL ES 3.00 (WebGL2). No GPU needed.

use meshcolors_render::shaders;

fn validate(name: &str, source: &str) -> (naga::Module, naga::valid::ModuleInfo) {
    let module =
        naga::front::wgsl::parse_str(source).unwrap_or_else(|e| panic!("{name}: {}", e.emit_to_string(source)));
    let info = naga::valid::Validator::new(naga::valid::ValidationFlags::all(), naga::valid::Capabilities::empty())
        .validate(&module)
        .unwrap_or_else(|e| panic!("{name}: {e:?}"));
    (module, info)
}

#[test]
fn every_shader_file_is_listed_and_validates() {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../shaders");
    let mut on_disk: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .filter_map(|e| e.ok()?.file_name().into_string().ok())
        .filter(|n| n.ends_with(".wgsl"))
        .collect();
    on_disk.sort();
    let mut listed: Vec<String> = shaders::FILES.iter().map(|n| (*n).to_string()).collect();
    listed.sort();
    assert_eq!(on_disk, listed, "shaders/ and shaders::FILES must list the same files");
    for (name, source) in shaders::MODULES {
        validate(name, source);
    }
}

/// Translates `source` (with pipeline constants) to GLSL ES 3.00 for WebGL2, both stages.
fn to_webgl2(name: &str, source: &str, constants: &naga::back::PipelineConstants) {
    let (module, info) = validate(name, source);
    let (module, info) = naga::back::pipeline_constants::process_overrides(&module, &info, None, constants).unwrap();
    for (stage, entry) in [(naga::ShaderStage::Vertex, "vs_main"), (naga::ShaderStage::Fragment, "fs_main")] {
        let options = naga::back::glsl::Options {
            version: naga::back::glsl::Version::Embedded { version: 300, is_webgl: true },
            ..Default::default()
        };
        let pipeline =
            naga::back::glsl::PipelineOptions { shader_stage: stage, entry_point: entry.to_string(), multiview: None };
        let mut out = String::new();
        let mut writer = naga::back::glsl::Writer::new(
            &mut out,
            &module,
            &info,
            &options,
            &pipeline,
            naga::proc::BoundsCheckPolicies::default(),
        )
        .unwrap_or_else(|e| panic!("{name} {entry}: {e:?}"));
        writer.write().unwrap_or_else(|e| panic!("{name} {entry}: {e:?}"));
        assert!(out.contains("#version 300 es"));
    }
}

#[test]
fn every_mesh_pipeline_translates_to_webgl2_glsl() {
    for filter in 0..4 {
        let constants: naga::back::PipelineConstants =
            [("FILTER".to_string(), f64::from(filter))].into_iter().collect();
        to_webgl2(&format!("mesh_atlas, FILTER = {filter}"), shaders::MESH_ATLAS, &constants);
    }
    to_webgl2("mesh_software", shaders::MESH_SOFTWARE, &naga::back::PipelineConstants::default());
    to_webgl2("plain_uv", shaders::PLAIN_UV, &naga::back::PipelineConstants::default());
    for encode in [0.0, 1.0] {
        let constants: naga::back::PipelineConstants = [("SRGB_ENCODE".to_string(), encode)].into_iter().collect();
        to_webgl2("blit", shaders::BLIT, &constants);
    }
}
