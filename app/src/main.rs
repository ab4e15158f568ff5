//! Meshcolor Studio's native entry point: without a command it opens the painting window,
//! with one it runs the command line (`meshcolor-studio help`).

#[cfg(not(target_arch = "wasm32"))]
fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if !args.is_empty() {
        std::process::exit(meshcolor_studio::cli::run(&args));
    }
    let options = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default().with_title("Meshcolor Studio").with_inner_size([1280.0, 820.0]),
        ..Default::default()
    };
    eframe::run_native("Meshcolor Studio", options, Box::new(|cc| Ok(Box::new(meshcolor_studio::EguiApp::new(cc)))))
        .map_err(|e| anyhow::anyhow!("the window could not be opened: {e}"))
}

#[cfg(target_arch = "wasm32")]
fn main() {}
