//! The app's state logic without a window (tools, painting, undo, panels' operations), and
//! the app's viewport rendered headless on lavapipe through the same bridge code.

use glam::Vec2;
use meshcolor_studio::studio::{Studio, Tool};
use meshcolor_studio::viewport::ViewportResources;
use meshcolors::atlas::AtlasLimits;
use meshcolors::lattice::lattice_points;
use meshcolors::{Barycentric, Filter};

fn studio() -> Studio {
    Studio::default_scene(AtlasLimits::WEBGL2).unwrap()
}

/// The default scene with the paint tool and a hard, full-flow brush of `color` (sRGB8) and
/// `radius_px` screen pixels.
fn painting_studio(color: [u8; 3], radius_px: f32) -> Studio {
    let mut s = studio();
    s.tool = Tool::Paint;
    s.brush.color = color;
    (s.brush.hardness, s.brush.flow, s.brush.radius_px) = (1.0, 1.0, radius_px);
    s
}

/// The color under the centre of the view.
fn center_color(s: &Studio) -> [f64; 4] {
    let hit = s.canvas.pick(&s.world_ray(Vec2::new(0.0, 0.0), 1.5)).expect("the bunny is under the centre");
    s.canvas.colors().eval(hit.face as usize, hit.bary, Filter::Linear).unwrap().0
}

#[test]
fn the_default_scene_is_painted_and_starts_with_an_empty_history() {
    let mut s = studio();
    assert!(s.stats().faces > 3000);
    assert_eq!((s.stats().undo, s.stats().redo), (0, 0));
    let work = s.take_gpu_work();
    assert!(work.changes.iter().any(|c| c.relayout), "the first frame uploads the whole scene");
    // Not a flat color: the pre-painted pattern varies over the surface.
    let colors = s.canvas.colors();
    let a = colors.eval(0, Barycentric::CENTROID, Filter::Linear).unwrap();
    let differs = (1..colors.mesh().face_count())
        .any(|f| colors.eval(f, Barycentric::CENTROID, Filter::Linear).unwrap().max_abs_diff(a) > 0.1);
    assert!(differs);
}

#[test]
fn a_drag_paints_the_brush_color_and_undo_restores_it() {
    let mut s = painting_studio([20, 200, 30], 30.0);
    let _ = s.take_gpu_work();
    let before = center_color(&s);
    s.press(Vec2::new(-0.05, 0.0), 1.5, 600.0, 1.0).unwrap();
    assert!(s.is_stroking());
    s.drag(Vec2::new(0.05, 0.0), 1.5, 1.0).unwrap();
    s.release().unwrap();
    let painted = center_color(&s);
    let green = meshcolor_studio::studio::srgb8_to_linear([20, 200, 30]);
    assert!((0..3).all(|c| (painted[c] - green.0[c]).abs() < 2e-3), "{painted:?} vs {green:?}");
    let work = s.take_gpu_work();
    assert!(work.changes.iter().any(|c| c.update.is_some()), "the stroke left GPU work");
    assert_eq!(s.stats().undo, 1);
    assert_eq!(s.recent_colors[0], [20, 200, 30]);
    assert!(s.undo().unwrap());
    assert_eq!(center_color(&s), before);
    assert!(s.redo().unwrap());
    assert_eq!(center_color(&s), painted);
}

#[test]
fn eyedropper_fill_and_resolution_tools_work() {
    let mut s = studio();
    s.tool = Tool::Eyedropper;
    s.press(Vec2::ZERO, 1.5, 600.0, 1.0).unwrap();
    let picked = meshcolor_studio::studio::srgb8_to_linear(s.brush.color);
    let under = center_color(&s);
    assert!((0..3).all(|c| (picked.0[c] - under[c]).abs() < 0.01), "eyedropper {picked:?} vs {under:?}");
    s.tool = Tool::Fill;
    s.brush.color = [0, 0, 255];
    s.brush.fill_tolerance = 1.0;
    s.press(Vec2::ZERO, 1.5, 600.0, 1.0).unwrap();
    let filled = center_color(&s);
    assert!(filled[2] > 0.99 && filled[0] < 0.01, "{filled:?}");
    let samples = s.stats().samples;
    s.change_all_resolutions(true).unwrap();
    assert!(s.stats().samples > samples);
    s.optimise(0.01).unwrap();
    assert!(s.stats().samples < samples * 4);
    s.apply_texel_density(1.0).unwrap();
    assert!(s.stats().undo >= 4);
    assert!(Studio::open(b"not a mesh", "broken.ply", &|_| None, AtlasLimits::WEBGL2).is_err());
    let unsupported =
        Studio::open(b"", "model.xyz", &|_| None, AtlasLimits::WEBGL2).err().expect("not a supported format");
    assert!(format!("{unsupported:#}").contains(".ply"), "{unsupported:#}");
    // Save the painted document as a project and open it again: the same samples, bit for bit.
    let revision = s.revision();
    assert!(revision > 0);
    let bytes = s.project_bytes().unwrap();
    let back = Studio::open(&bytes, "saved.glb", &|_| None, AtlasLimits::WEBGL2).unwrap();
    let (a, b) = (s.canvas.colors(), back.canvas.colors());
    assert_eq!(a.face_resolutions(), b.face_resolutions());
    assert_eq!(a.vertex_samples(), b.vertex_samples());
    for f in 0..a.mesh().face_count() {
        assert_eq!(a.face_samples(f), b.face_samples(f));
    }
    for e in 0..a.mesh().edge_count() {
        assert_eq!(a.edge_samples(e), b.edge_samples(e));
    }
    assert_eq!(back.name, s.name);
}

#[test]
fn the_viewport_renders_headless_on_lavapipe() {
    let ctx =
        pollster::block_on(meshcolors_render::GpuContext::headless(wgpu::Backends::VULKAN, true)).expect("lavapipe");
    let mut s = studio();
    let format = wgpu::TextureFormat::Rgba8UnormSrgb;
    let mut res = ViewportResources::new(&ctx.device, format);
    let work = s.take_gpu_work();
    res.apply(&ctx.device, &ctx.queue, &s, &work).unwrap();
    let size = [200u32, 140u32];
    let image =
        res.render_to_image(&ctx, &s.camera.camera(), &meshcolors_render::RenderSettings::default(), size).unwrap();
    let (w, h) = (image.width as usize, image.height as usize);
    let center = image.pixels[(h / 2) * w + w / 2];
    let corner = image.pixels[0];
    assert_ne!(center[..3], corner[..3], "the bunny covers the centre");
    let covered = image.pixels.iter().filter(|p| p[..3] != corner[..3]).count();
    assert!(covered > w * h / 8, "only {covered} pixels drawn");
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../target/test-output");
    std::fs::create_dir_all(&path).unwrap();
    let bytes: Vec<u8> = image.pixels.iter().flatten().copied().collect();
    image::save_buffer(
        path.join("app-viewport.png"),
        &bytes,
        image.width,
        image.height,
        image::ExtendedColorType::Rgba8,
    )
    .unwrap();
}

#[test]
fn autosave_writes_a_recovery_file_that_the_next_start_offers_and_saving_clears() {
    use meshcolor_studio::storage::FileState;
    let dir = std::env::temp_dir().join(format!("meshcolor-autosave-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let recovery = dir.join("recovery.mcsnap");
    let mut files = FileState { autosave_minutes: 1.0, recovery_file: Some(recovery.clone()), ..FileState::default() };
    let mut s = studio();
    // No changes: nothing written, even when the interval has passed.
    files.autosave(&mut s, 120.0).unwrap();
    assert!(!recovery.exists());
    // A stroke, then the interval: the recovery file appears.
    s.tool = Tool::Paint;
    s.press(Vec2::ZERO, 1.5, 600.0, 1.0).unwrap();
    s.release().unwrap();
    assert!(files.unsaved(&s));
    files.autosave(&mut s, 130.0).unwrap();
    assert!(!recovery.exists(), "not before the interval");
    files.autosave(&mut s, 181.0).unwrap();
    assert!(recovery.exists());
    let base_len = std::fs::metadata(&recovery).unwrap().len();
    // The next start finds it; it opens as the painted document, bit for bit.
    let same = |recovered: &Studio, s: &Studio| {
        let (a, b) = (recovered.canvas.colors(), s.canvas.colors());
        assert_eq!(a.face_resolutions(), b.face_resolutions());
        assert_eq!(a.vertex_samples(), b.vertex_samples());
        for f in 0..b.mesh().face_count() {
            assert_eq!(a.face_samples(f), b.face_samples(f));
        }
        for e in 0..b.mesh().edge_count() {
            assert_eq!(a.edge_samples(e), b.edge_samples(e));
        }
    };
    let mut next = FileState { recovery_file: Some(recovery.clone()), ..FileState::default() };
    next.check_recovery();
    assert!(next.recovery_offer.is_some());
    let recovered = Studio::open(&std::fs::read(&recovery).unwrap(), "recovery.mcsnap", &|_| None, AtlasLimits::WEBGL2);
    same(&recovered.unwrap(), &s);
    // Another stroke: the next autosave appends what it changed, not the whole document.
    s.press(Vec2::new(0.1, 0.1), 1.5, 600.0, 1.0).unwrap();
    s.release().unwrap();
    files.autosave(&mut s, 300.0).unwrap();
    let grown = std::fs::metadata(&recovery).unwrap().len();
    assert!(
        grown > base_len && grown - base_len < base_len / 4,
        "appended {} to a {base_len}-byte base",
        grown - base_len
    );
    let recovered = Studio::open(&std::fs::read(&recovery).unwrap(), "recovery.mcsnap", &|_| None, AtlasLimits::WEBGL2);
    same(&recovered.unwrap(), &s);
    // Saving the project removes the recovery file.
    let target = dir.join("saved.glb");
    files.save_project(&mut s, &target).unwrap();
    assert!(target.exists() && !recovery.exists());
    assert!(!files.unsaved(&s));
    // ... and makes the project the current file, first of the recent ones.
    assert_eq!(files.path, target.display().to_string());
    assert_eq!(files.recent.paths.first(), Some(&std::path::absolute(&target).unwrap()));
}

/// The world positions of `b`'s lattice points whose color differs from `a`'s linear filter
/// at the same point (painting may raise a face's resolution).
fn changed_points(a: &meshcolors::MeshColors, b: &meshcolors::MeshColors) -> Vec<meshcolors::DVec3> {
    let mesh = a.mesh();
    let mut out = Vec::new();
    for f in 0..mesh.face_count() {
        let r = b.face_resolution(f).segments();
        let [p0, p1, p2] = mesh.face_positions(f);
        for (i, j) in lattice_points(r) {
            let was = a.eval(f, Barycentric::from_lattice(r, i, j), Filter::Linear).unwrap();
            if was.max_abs_diff(b.lattice_value(f, i, j)) > 1e-4 {
                let (u, v) = (f64::from(i) / f64::from(r), f64::from(j) / f64::from(r));
                out.push(p0 + (p1 - p0) * u + (p2 - p0) * v);
            }
        }
    }
    out
}

#[test]
fn the_brush_radius_is_in_screen_pixels_at_the_hit_point() {
    // A click of radius 50 px in a 600 px tall view paints the samples within the world
    // radius that 50 px cover at the hit point's distance from the eye (not from the near
    // plane, which halved it): the farthest changed lattice point lies within one lattice
    // spacing of that radius (inside: the last painted sample; outside: a point of a finer
    // face interpolated from a painted sample of a coarser shared edge).
    let mut s = painting_studio([250, 0, 250], 50.0);
    let before = s.canvas.colors().clone();
    let ray = s.world_ray(Vec2::ZERO, 1.5);
    let hit = s.canvas.pick(&ray).unwrap();
    s.press(Vec2::ZERO, 1.5, 600.0, 1.0).unwrap();
    s.release().unwrap();
    let c = s.camera.camera();
    let eye = meshcolors::DVec3::new(f64::from(c.eye.x), f64::from(c.eye.y), f64::from(c.eye.z)) + s.center();
    let depth = (hit.position - eye).length(); // on the view axis: the centre ray
    let px = 2.0 * depth * (f64::from(c.fov_y) / 2.0).tan() / 600.0;
    let radius = 50.0 * px;
    let changed = changed_points(&before, s.canvas.colors());
    let farthest = changed.iter().map(|p| (*p - hit.position).length()).fold(0.0, f64::max);
    let spacing = (0..s.canvas.mesh().face_count())
        .map(|f| s.canvas.mesh().longest_edge(f) / f64::from(s.canvas.colors().face_resolution(f).segments()))
        .fold(0.0, f64::max);
    assert!(farthest <= radius + spacing, "{farthest} > {radius} + {spacing}");
    assert!(farthest >= radius - spacing, "{farthest} < {radius} - {spacing}: the brush is smaller than its pixels");
}

#[test]
fn a_stroke_that_starts_off_the_mesh_paints_once_it_reaches_it() {
    let mut s = painting_studio([0, 250, 0], 10.0);
    let before = s.canvas.colors().clone();
    // The top-left corner of the view is background.
    assert!(s.canvas.pick(&s.world_ray(Vec2::new(-0.95, 0.95), 1.5)).is_none());
    s.press(Vec2::new(-0.95, 0.95), 1.5, 600.0, 1.0).unwrap();
    assert!(s.is_stroking(), "the stroke is armed off the mesh");
    for k in 1..=20 {
        let t = k as f32 / 20.0;
        s.drag(Vec2::new(-0.95, 0.95) * (1.0 - t), 1.5, 1.0).unwrap();
    }
    s.release().unwrap();
    assert!(!changed_points(&before, s.canvas.colors()).is_empty(), "nothing was painted");
    assert_eq!(s.stats().undo, 1);
    // A stroke that never meets the mesh leaves no undo step.
    s.press(Vec2::new(-0.95, 0.95), 1.5, 600.0, 1.0).unwrap();
    s.drag(Vec2::new(-0.9, 0.95), 1.5, 1.0).unwrap();
    s.release().unwrap();
    assert_eq!(s.stats().undo, 1);
}

#[test]
fn shift_click_draws_a_straight_line_from_the_last_stroke() {
    let mut s = painting_studio([0, 0, 250], 6.0);
    assert!(!s.can_draw_line(), "no stroke yet");
    let before = center_color(&s);
    s.press(Vec2::new(-0.1, 0.0), 1.5, 600.0, 1.0).unwrap();
    s.release().unwrap();
    assert_eq!(center_color(&s), before, "a dab 0.1 to the left leaves the centre");
    assert!(s.can_draw_line());
    s.line_to(Vec2::new(0.1, 0.0), 1.5, 600.0, 1.0).unwrap();
    let blue = meshcolor_studio::studio::srgb8_to_linear([0, 0, 250]);
    let c = center_color(&s);
    assert!((0..3).all(|k| (c[k] - blue.0[k]).abs() < 2e-3), "the line crosses the centre: {c:?}");
    assert_eq!(s.stats().undo, 2, "the line is one undo step");
    // Once the view moves, the last end means nothing on screen any more.
    s.camera.orbit(Vec2::new(30.0, 0.0));
    assert!(!s.can_draw_line());
}

#[test]
fn the_history_list_goes_back_and_forward_to_any_step() {
    let mut s = painting_studio([250, 0, 0], 30.0);
    let mut colors = vec![center_color(&s)];
    for c in [[250, 0, 0], [0, 250, 0], [0, 0, 250]] {
        s.brush.color = c;
        s.press(Vec2::new(0.0, 0.0), 1.5, 600.0, 1.0).unwrap();
        s.release().unwrap();
        colors.push(center_color(&s));
    }
    assert_eq!(s.history_steps(), (vec!["stroke"; 3], vec![]));
    s.go_to_step(0).unwrap();
    assert_eq!(s.history_steps(), (vec![], vec!["stroke"; 3]));
    assert_eq!(center_color(&s), colors[0], "back before the first step");
    s.go_to_step(2).unwrap();
    assert_eq!((s.stats().undo, s.stats().redo), (2, 1));
    assert_eq!(center_color(&s), colors[2], "forward to just after the second");
    s.go_to_step(1).unwrap();
    assert_eq!(center_color(&s), colors[1]);
    s.go_to_step(7).unwrap();
    assert_eq!((s.stats().undo, s.stats().redo), (3, 0), "past the last step: as far as it goes");
    assert_eq!(center_color(&s), colors[3]);
}

#[test]
fn files_chosen_together_open_the_mesh_and_resolve_what_it_refers_to_by_name() {
    use meshcolor_studio::document::{companion_resolver, main_file};
    let names = ["Tex.PNG", "model.mtl", "model.obj"].map(String::from);
    assert_eq!(main_file(&names), 2, "the mesh, not its texture or material");
    assert_eq!(main_file(&["a.png".to_string()]), 0, "else the first");
    let resolve = companion_resolver(vec![("Tex.PNG".into(), vec![1]), ("model.mtl".into(), vec![2])]);
    assert_eq!(resolve("model.mtl"), Some(vec![2]));
    assert_eq!(resolve("textures\\tex.png"), Some(vec![1]), "Windows path, other case");
    assert_eq!(resolve("C:/art/My Files/tex.png"), Some(vec![1]), "a folder in the reference");
    assert_eq!(resolve("other.png"), None);
}

#[test]
fn recent_files_are_kept_newest_first_once_each_and_read_back() {
    use meshcolor_studio::storage::{RECENT_MAX, RecentFiles};
    let dir = std::env::temp_dir().join(format!("meshcolor-recent-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let file = dir.join("recent.txt");
    let mut recent = RecentFiles::load(file.clone());
    assert!(recent.paths.is_empty(), "no file yet");
    for i in 0..RECENT_MAX + 2 {
        recent.add(&dir.join(format!("m{i}.ply"))).unwrap();
    }
    recent.add(&dir.join("m3.ply")).unwrap();
    let names: Vec<String> =
        recent.paths.iter().map(|p| p.file_name().unwrap().to_string_lossy().into_owned()).collect();
    assert_eq!(names.len(), RECENT_MAX);
    assert_eq!(names[0], "m3.ply", "the one added last first, once");
    assert_eq!(names.iter().filter(|n| *n == "m3.ply").count(), 1);
    assert_eq!(names[1], format!("m{}.ply", RECENT_MAX + 1));
    recent.remove(&dir.join("m3.ply")).unwrap();
    let again = RecentFiles::load(file);
    assert_eq!(again.paths, recent.paths, "read back as written");
    assert!(again.paths.iter().all(|p| p.is_absolute()));
    let _ = std::fs::remove_dir_all(&dir);
}

/// A relayout of the document drawn is uploaded over several calls while the scene before it
/// is drawn, and then draws exactly what a viewport that uploaded everything at once draws;
/// a change during the upload builds it at once. (The image a whole upload gives is the
/// reference: the renderer's tests check that one against the CPU sampler.)
#[test]
fn a_relayout_is_uploaded_over_several_frames_and_then_draws_as_a_whole_upload() {
    let ctx =
        pollster::block_on(meshcolors_render::GpuContext::headless(wgpu::Backends::VULKAN, true)).expect("lavapipe");
    let format = wgpu::TextureFormat::Rgba8UnormSrgb;
    let settings = meshcolors_render::RenderSettings {
        filter: meshcolors_render::FilterMode::Trilinear,
        ..meshcolors_render::RenderSettings::default()
    };
    let size = [160u32, 120u32];
    let mut s = studio();
    let mut res = ViewportResources::new(&ctx.device, format);
    let work = s.take_gpu_work();
    res.apply(&ctx.device, &ctx.queue, &s, &work).unwrap();
    assert!(!res.is_building(), "a new document is built at once");
    // Far away as well as near: the trilinear filter blends every level in.
    let cameras = [s.camera.camera(), {
        let mut far = s.camera;
        far.distance *= 6.0;
        far.camera()
    }];
    let images = |res: &mut ViewportResources| {
        cameras.iter().map(|c| res.render_to_image(&ctx, c, &settings, size).unwrap().pixels).collect::<Vec<_>>()
    };
    let before = images(&mut res);
    // R = 16 everywhere: 590 778 samples, as in the browser test's optimise.
    s.change_all_resolutions(true).unwrap();
    s.change_all_resolutions(true).unwrap();
    let work = s.take_gpu_work();
    assert!(work.changes.iter().any(|c| c.relayout), "refining every face lays the atlas out again");
    res.apply(&ctx.device, &ctx.queue, &s, &work).unwrap();
    let mut frames = 0;
    while res.is_building() {
        assert!(images(&mut res) == before, "the scene before the relayout is drawn during the upload");
        res.apply(&ctx.device, &ctx.queue, &s, &meshcolor_studio::studio::GpuWork::default()).unwrap();
        frames += 1;
        assert!(frames < 1000, "the upload ends");
    }
    assert!(frames >= 3, "the relayout took {frames} frames");
    let mut whole = ViewportResources::new(&ctx.device, format);
    let mut all = s.take_gpu_work();
    all.changes.push(meshcolors::atlas::AtlasChange::whole());
    whole.apply(&ctx.device, &ctx.queue, &s, &all).unwrap();
    let after = images(&mut res);
    assert!(after == images(&mut whole), "the scene uploaded in steps draws as the one uploaded at once");
    assert!(after != before, "refining changed the picture");
    // A stroke during the upload: everything at once, stroke included.
    s.change_all_resolutions(false).unwrap();
    let work = s.take_gpu_work();
    res.apply(&ctx.device, &ctx.queue, &s, &work).unwrap();
    assert!(res.is_building());
    s.tool = Tool::Paint;
    s.press(Vec2::ZERO, 1.5, 600.0, 1.0).unwrap();
    s.release().unwrap();
    let work = s.take_gpu_work();
    assert!(!work.changes.is_empty());
    res.apply(&ctx.device, &ctx.queue, &s, &work).unwrap();
    assert!(!res.is_building(), "a change during the upload builds the scene at once");
    let mut whole = ViewportResources::new(&ctx.device, format);
    let mut all = meshcolor_studio::studio::GpuWork::default();
    all.changes.push(meshcolors::atlas::AtlasChange::whole());
    whole.apply(&ctx.device, &ctx.queue, &s, &all).unwrap();
    assert!(images(&mut res) == images(&mut whole), "with the stroke");
}
