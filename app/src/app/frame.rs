//! The frame: the order in which the panels, windows and the view are laid out, and the
//! help window.

use super::{EguiApp, SHORTCUTS};

impl eframe::App for EguiApp {
    fn ui(&mut self, ui: &mut egui::Ui, frame: &mut eframe::Frame) {
        let ctx = ui.ctx().clone();
        // The CPU time of the previous frame (the app's update and its rendering, not the
        // idle time between frames), smoothed.
        if let Some(seconds) = frame.info().cpu_usage {
            let ms = seconds * 1e3;
            self.frame_ms = if self.frame_ms == 0.0 { ms } else { 0.9 * self.frame_ms + 0.1 * ms };
        }
        if let Some(error) = &self.error {
            egui::CentralPanel::default().show(ui, |ui| {
                ui.heading("Meshcolor Studio could not start");
                ui.label(error);
            });
            return;
        }
        self.open_dropped_files(&ctx);
        self.poll_opening(&ctx);
        self.shortcuts(&ctx);
        self.autosave(&ctx, ctx.input(|i| i.time));
        egui::Panel::top("file").show(ui, |ui| self.file_bar(ui));
        self.recovery_window(&ctx);
        self.replace_window(&ctx);
        self.finish_job();
        self.run_optimisation(&ctx);
        egui::Panel::bottom("status").show(ui, |ui| self.status_bar(ui));
        if self.job.is_some() {
            egui::Panel::bottom("job").show(ui, |ui| self.job_panel(ui));
        }
        egui::Panel::left("tools").resizable(false).show(ui, |ui| {
            egui::ScrollArea::vertical().show(ui, |ui| self.tool_panel(ui));
        });
        egui::Panel::right("resolution").resizable(false).show(ui, |ui| {
            egui::ScrollArea::vertical().show(ui, |ui| {
                self.layers_panel(ui);
                ui.separator();
                self.resolution_panel(ui);
                ui.separator();
                self.history_panel(ui);
            });
        });
        egui::CentralPanel::no_frame().show(ui, |ui| self.viewport(ui, frame));
        let mut open = self.show_help;
        egui::Window::new("Shortcuts").open(&mut open).collapsible(false).show(&ctx, |ui| {
            egui::Grid::new("shortcuts").striped(true).show(ui, |ui| {
                for (keys, what) in SHORTCUTS {
                    ui.label(*keys);
                    ui.label(*what);
                    ui.end_row();
                }
            });
            ui.label("Open a mesh or project: drop a .ply, .obj, .gltf or .glb file on the window, or type its path in the file bar (desktop).");
            ui.label("Ctrl + S saves the project (desktop: to the path in the file bar; browser: a download).");
        });
        self.show_help = open;
    }

    // eframe declares this only for wasm32 (the browser handle downcasts the app with it).
    #[cfg(target_arch = "wasm32")]
    fn as_any_mut(&mut self) -> Option<&mut dyn std::any::Any> {
        Some(&mut *self)
    }
}
