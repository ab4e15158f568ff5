//! PNG plots of benchmark results (plotters, bitmap backend, egui's bundled Ubuntu Light font).

use plotters::prelude::*;

/// One series of labelled points.
pub struct Series {
    /// Legend name.
    pub name: String,
    /// Points `(x, y, label)`.
    pub points: Vec<(f64, f64, String)>,
}

fn err<E: std::fmt::Display>(e: E) -> String {
    e.to_string()
}

/// A log-log scatter plot as PNG bytes (`width × height`). Values below `floor` are drawn
/// at `floor`.
pub fn scatter(
    title: &str,
    x_desc: &str,
    y_desc: &str,
    series: &[Series],
    size: (u32, u32),
    floor: f64,
) -> Result<Vec<u8>, String> {
    static FONT: std::sync::Once = std::sync::Once::new();
    FONT.call_once(|| {
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, epaint_default_fonts::UBUNTU_LIGHT);
    });
    let all: Vec<(f64, f64)> = series.iter().flat_map(|s| s.points.iter().map(|p| (p.0, p.1.max(floor)))).collect();
    if all.is_empty() {
        return Err("nothing to plot".into());
    }
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for (x, y) in &all {
        x0 = x0.min(*x);
        x1 = x1.max(*x);
        y0 = y0.min(*y);
        y1 = y1.max(*y);
    }
    let (x0, x1, y0, y1) = (x0 / 1.5, x1 * 1.5, y0 / 3.0, y1 * 3.0);
    let mut buf = vec![0u8; size.0 as usize * size.1 as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut buf, size).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 22))
            .margin(16)
            .x_label_area_size(48)
            .y_label_area_size(72)
            .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc(x_desc)
            .y_desc(y_desc)
            .label_style(("sans-serif", 14))
            .x_label_formatter(&|v| if *v >= 1.0 { format!("{v:.0}") } else { format!("{v:.2}") })
            .y_label_formatter(&|v| format!("{v:.0e}"))
            .draw()
            .map_err(err)?;
        let colors = [
            RGBColor(31, 119, 180),
            RGBColor(214, 39, 40),
            RGBColor(44, 160, 44),
            RGBColor(148, 103, 189),
            RGBColor(255, 127, 14),
            RGBColor(140, 86, 75),
            RGBColor(227, 119, 194),
            RGBColor(127, 127, 127),
            RGBColor(188, 189, 34),
            RGBColor(23, 190, 207),
        ];
        for (i, s) in series.iter().enumerate() {
            let color = colors[i % colors.len()];
            chart
                .draw_series(s.points.iter().map(|(x, y, _)| Circle::new((*x, y.max(floor)), 5, color.filled())))
                .map_err(err)?
                .label(s.name.clone())
                .legend(move |(x, y)| Circle::new((x, y), 5, color.filled()));
            chart
                .draw_series(s.points.iter().map(|(x, y, l)| {
                    Text::new(l.clone(), (*x * 1.04, y.max(floor) * 1.08), ("sans-serif", 12).into_font().color(&color))
                }))
                .map_err(err)?;
        }
        chart
            .configure_series_labels()
            .border_style(BLACK)
            .background_style(WHITE.mix(0.85))
            .label_font(("sans-serif", 14))
            .position(SeriesLabelPosition::UpperRight)
            .draw()
            .map_err(err)?;
        root.present().map_err(err)?;
    }
    let rgba: Vec<u8> = buf.chunks_exact(3).flat_map(|c| [c[0], c[1], c[2], 255]).collect();
    meshcolors_io::encode_png(size.0, size.1, &rgba).map_err(err)
}

/// A short label of a rendering mode name.
pub fn short_mode(mode: &str) -> String {
    let suffix = if mode.contains("vertex spacing only") { " (vertex)" } else { "" };
    if mode.starts_with("software") {
        return format!("software{suffix}");
    }
    let m =
        mode.trim_start_matches("atlas ").replace("plain UV texture trilinear", "plain UV").replace(" (baseline)", "");
    m.replace(" (vertex spacing only)", "")
        .replace("rgba32float", "32F")
        .replace("rgba16float", "16F")
        .replace("rgba8unorm", "8")
        + suffix
}
