//! Benchmarks: each function measures one thing and returns a Markdown report that names the
//! machine it ran on. Timings are medians of many repetitions.

pub mod adaptive;
pub mod core_bench;
pub mod export_seams;
pub mod layers;
pub mod lowering;
pub mod machine;
pub mod material_view;
pub mod memory;
pub mod paint;
pub mod plot;
pub mod readme;
pub mod render;
pub mod render_truth;
pub mod report;
pub mod rng;
pub mod snapshot;
pub mod viewer_seams;

pub use machine::machine_description;
pub use report::Report;
