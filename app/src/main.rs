//! Meshcolor Studio's native entry point: without a command it opens the painting window.

#[cfg(not(target_arch = "wasm32"))]
fn main() -> anyhow::Result<()> {
    let options = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default().with_title("Meshcolor Studio").with_inner_size([1280.0, 820.0]),
        ..Default::default()
    };
    eframe::run_native("Meshcolor Studio", options, Box::new(|cc| Ok(Box::new(meshcolor_studio::StudioApp::new(cc)))))
        .map_err(|e| anyhow::anyhow!("the window could not be opened: {e}"))
}

#[cfg(target_arch = "wasm32")]
fn main() {}
