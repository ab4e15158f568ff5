//! # Meshcolor Studio — the painting application
//!
//! An egui application that paints mesh colors on a 3D mesh, natively and in the browser
//! from the same code. The core (`meshcolors`) does the painting, the renderer
//! (`meshcolors-render`) draws; this crate is where they meet egui:
//!
//! * [`studio`]: the application state and logic without a window (tools, brush, camera,
//!   undo, resolution operations), testable headless;
//! * [`app`]: the egui layer (panels, input mapping, shortcuts);
//! * [`viewport`]: the one egui↔wgpu bridge (an `egui_wgpu::CallbackTrait`);
//! * [`camera`]: the orbit camera and its navigation;
//! * [`document`]: opening any supported file, and the project file a save writes;
//! * [`storage`]: save, export, autosave and recovery;
//! * [`jobs`], [`opening`]: export, save and opening beside the UI, with progress;
//! * [`pen`]: pen pressure, tilt and coalesced samples from the page's pointer events;
//! * `cli` (native): the command line (`info`, `convert`, `render`);
//! * `web` (wasm32 only): the browser entry point.
//!
//! Conventions are those of `meshcolors` (world space, linear colors) and
//! `meshcolors-render` (render space = world minus the mesh's bounding-box centre). Colors
//! in the UI are sRGB bytes; they become linear at the boundary ([`studio::srgb8_to_linear`]).

pub mod app;
pub mod camera;
#[cfg(not(target_arch = "wasm32"))]
pub mod cli;
pub mod document;
pub mod jobs;
pub mod opening;
pub mod pen;
pub mod storage;
pub mod studio;
pub mod viewport;
#[cfg(target_arch = "wasm32")]
mod web;

pub use app::EguiApp;
