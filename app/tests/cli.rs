//! The command line as a user runs it: exit statuses, messages, the files it writes, and a
//! save killed in the middle that leaves the previous file intact.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_meshcolor-studio"))
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("meshcolor-cli-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn run(args: &[&str]) -> (i32, String, String) {
    let out = bin().args(args).output().unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into(),
        String::from_utf8_lossy(&out.stderr).into(),
    )
}

fn entries(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> =
        std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    v.sort();
    v
}

#[test]
fn convert_info_and_project_round_trip() {
    let dir = scratch("convert");
    let glb = dir.join("torus.glb");
    let (code, stdout, stderr) = run(&["convert", "builtin:torus", "-o", glb.to_str().unwrap()]);
    assert_eq!(code, 0, "{stderr}");
    assert!(stdout.contains("wrote"), "{stdout}");
    assert!(stderr.contains("viewer atlas:") && stderr.contains("protected"), "{stderr}");
    let runtime = dir.join("torus-runtime.glb");
    let (code, _, stderr) = run(&["convert", "builtin:torus", "-o", runtime.to_str().unwrap(), "--layout", "runtime"]);
    assert_eq!(code, 0, "{stderr}");
    assert!(stderr.contains("viewer mips without bleeding"), "{stderr}");
    for bad in [["--layout", "nope"], ["--export-density", "-1"], ["--min-block-texels", "3"], ["--gutter", "x"]] {
        let (code, _, stderr) = run(&["convert", "builtin:torus", "-o", runtime.to_str().unwrap(), bad[0], bad[1]]);
        assert_ne!(code, 0, "{bad:?}");
        assert!(stderr.contains(bad[0]), "{bad:?}: {stderr}");
    }
    let project = dir.join("torus-project.glb");
    let (code, _, stderr) = run(&["convert", "builtin:torus", "-o", project.to_str().unwrap(), "--format", "project"]);
    assert_eq!(code, 0, "{stderr}");
    let (code, stdout, stderr) = run(&["info", project.to_str().unwrap()]);
    assert_eq!(code, 0, "{stderr}");
    assert!(stdout.contains("faces: 2304"), "{stdout}");
    assert!(stdout.contains("R =    8: 576 faces"), "{stdout}");
    // The project and the built-in hold the same samples.
    let (_, builtin_info, _) = run(&["info", "builtin:torus"]);
    let samples = |s: &str| s.lines().find(|l| l.starts_with("samples:")).map(str::to_string);
    assert_eq!(samples(&stdout), samples(&builtin_info));
    // .gltf writes its buffer and images beside it.
    let gltf = dir.join("t.gltf");
    let (code, _, stderr) = run(&["convert", "builtin:torus", "-o", gltf.to_str().unwrap(), "--all-levels"]);
    assert_eq!(code, 0, "{stderr}");
    let files = entries(&dir);
    for f in ["t.gltf", "t.bin", "t_page0.png", "t_level0_page0.png", "t_level3_page0.png"] {
        assert!(files.iter().any(|x| x == f), "{f} missing in {files:?}");
    }
    assert!(!files.iter().any(|f| f.contains(".tmp-")), "{files:?}");
}

#[test]
fn bad_input_fails_clearly_and_writes_nothing() {
    let dir = scratch("bad");
    let broken = dir.join("broken.glb");
    std::fs::write(&broken, b"glTF\x02\0\0\0\x40\0\0\0garbage").unwrap();
    let nan = dir.join("nan.obj");
    std::fs::write(&nan, "v nan 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
    let out = dir.join("out.glb");
    let fov = dir.join("fov.json");
    std::fs::write(&fov, r#"{"width":4,"height":4,"eye":[0,0,1],"target":[0,0,0],"up":[0,1,0],"fovYDegrees":200,"near":0.1,"far":10,"background":[0,0,0]}"#).unwrap();
    let not_json = dir.join("not.json");
    std::fs::write(&not_json, "{").unwrap();
    let png = dir.join("truth.png");
    let truth = |camera: &Path, extra: &[&'static str]| -> Vec<String> {
        let mut v: Vec<String> =
            ["ground-truth", "builtin:torus", "--camera-json", camera.to_str().unwrap(), "-o", png.to_str().unwrap()]
                .map(String::from)
                .to_vec();
        v.extend(extra.iter().map(|s| (*s).to_string()));
        v
    };
    let truth_cases = [
        (truth(&fov, &[]), "field of view"),
        (truth(&not_json, &[]), "not valid json"),
        (truth(&dir.join("missing.json"), &[]), "missing.json"),
        (truth(&fov, &["--rays", "0"]), "rays"),
        (truth(&fov, &["--filter", "cubic"]), "--filter"),
    ];
    for (args, want) in truth_cases {
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let (code, _, stderr) = run(&args);
        assert_eq!(code, 1, "{args:?}: {stderr}");
        assert!(stderr.to_lowercase().contains(want), "{args:?}: {stderr}");
        assert!(!stderr.contains("panicked"), "{stderr}");
    }
    for (args, want) in [
        (vec!["convert", broken.to_str().unwrap(), "-o", out.to_str().unwrap()], "truncated"),
        (vec!["convert", nan.to_str().unwrap(), "-o", out.to_str().unwrap()], "invalid"),
        (vec!["convert", "missing.ply", "-o", out.to_str().unwrap()], "missing.ply"),
        (vec!["convert", "builtin:torus", "-o", out.to_str().unwrap(), "--resolution", "3"], "resolution"),
        (vec!["convert", "builtin:torus", "-o", out.to_str().unwrap(), "--resolution", "1024"], "budget"),
        (vec!["convert", "builtin:torus", "-o", dir.join("x.png").to_str().unwrap()], ".glb"),
        (vec!["render", "builtin:torus", "-o", out.to_str().unwrap(), "--size", "0x5"], "size"),
        (vec!["info", "builtin:torus", "--bogus", "1"], "unknown option"),
    ] {
        let (code, _, stderr) = run(&args);
        assert_eq!(code, 1, "{args:?}: {stderr}");
        assert!(stderr.to_lowercase().contains(want), "{args:?}: {stderr}");
        assert!(!stderr.contains("panicked"), "{stderr}");
    }
    let (code, _, _) = run(&["frobnicate"]);
    assert_eq!(code, 2);
    assert_eq!(entries(&dir), ["broken.glb", "fov.json", "nan.obj", "not.json"].map(String::from).to_vec());
}

#[test]
fn a_save_killed_midway_leaves_the_previous_file_intact() {
    let dir = scratch("kill");
    let target = dir.join("work.glb");
    // The previous version of the file.
    let (code, _, stderr) = run(&["convert", "builtin:torus", "-o", target.to_str().unwrap(), "--format", "project"]);
    assert_eq!(code, 0, "{stderr}");
    let before = std::fs::read(&target).unwrap();
    // A bigger document saved over it, slowly (the test hook sleeps after each 64 KiB), and
    // killed in the middle.
    let mut child = bin()
        .args(["convert", "builtin:bunny", "-o", target.to_str().unwrap(), "--format", "project"])
        .env("MESHCOLOR_TEST_SAVE_DELAY_MS", "200")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    // Wait until the temporary file exists and has grown, then kill.
    let started = std::time::Instant::now();
    loop {
        let tmp = entries(&dir).into_iter().find(|f| f.contains(".tmp-"));
        if let Some(tmp) = tmp
            && std::fs::metadata(dir.join(&tmp)).map(|m| m.len()).unwrap_or(0) > 0
        {
            break;
        }
        assert!(started.elapsed().as_secs() < 60, "the save never started");
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    child.kill().unwrap();
    let _ = child.wait();
    assert_eq!(std::fs::read(&target).unwrap(), before, "the previous file must be intact");
    let (code, _, stderr) = run(&["info", target.to_str().unwrap()]);
    assert_eq!(code, 0, "{stderr}");
}

#[test]
fn paint_material_puts_a_pbr_material_on_any_mesh() {
    let dir = scratch("paint-material");
    let glb = dir.join("torus-material.glb");
    let (code, _, stderr) =
        run(&["convert", "builtin:torus", "-o", glb.to_str().unwrap(), "--paint-material", "random:3"]);
    assert_eq!(code, 0, "{stderr}");
    assert!(stderr.contains("painted Random { seed: 3 } over 2304 faces"), "{stderr}");
    assert!(stderr.contains(r#"PBR material: textures ["metallicRoughness", "emissive", "normal"]"#), "{stderr}");
    // Kept in the project file as the top layer, over the torus's own colors.
    let project = dir.join("torus-material-project.glb");
    let (code, _, stderr) = run(&[
        "convert",
        "builtin:torus",
        "-o",
        project.to_str().unwrap(),
        "--paint-material",
        "demo",
        "--format",
        "project",
    ]);
    assert_eq!(code, 0, "{stderr}");
    let bytes = std::fs::read(&project).unwrap();
    let reopened = meshcolors_io::read_project(&bytes).unwrap();
    let (stack, _) = reopened.layers.expect("the layers");
    let names: Vec<&str> = stack.layers().iter().map(|l| l.name.as_str()).collect();
    assert_eq!(names, ["Background", "material"]);
    // A name that is not a material fails before the mesh is read.
    let (code, _, stderr) =
        run(&["convert", "no-such-file.ply", "-o", glb.to_str().unwrap(), "--paint-material", "gold"]);
    assert_eq!(code, 1);
    assert!(stderr.contains("no material \"gold\" (try demo, random or random:SEED)"), "{stderr}");
}
