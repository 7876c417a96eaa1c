//! The report's chart: error against run time, one panel per input depth, one point per
//! kernel × precision, with each panel's Pareto front.

use bumpbake::report::{Precision, SummaryRow};
use bumpbake::Kernel;
use plotters::prelude::*;

const COLOURS: [RGBColor; 7] = [
    RGBColor(228, 26, 28),
    RGBColor(55, 126, 184),
    RGBColor(77, 175, 74),
    RGBColor(152, 78, 163),
    RGBColor(255, 127, 0),
    RGBColor(166, 86, 40),
    RGBColor(20, 20, 20),
];

fn colour(kernel: &str) -> RGBColor {
    let i = Kernel::ALL.iter().position(|k| k.name() == kernel).unwrap_or(0);
    COLOURS[i % COLOURS.len()]
}

/// Renders the summary as an SVG document: columns are input depths; the top row is the error on
/// the λ = 32 sinusoid, the bottom row pooled over every field; each panel draws its Pareto front.
pub fn svg(summary: &[SummaryRow], title: &str) -> Result<String, String> {
    let err = |e: plotters::drawing::DrawingAreaErrorKind<std::io::Error>| e.to_string();
    let mut out = String::new();
    {
        let root = SVGBackend::with_string(&mut out, (1500, 960)).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let (top, body) = root.split_vertically(64);
        top.draw(&Text::new(title.to_string(), (20, 8), ("sans-serif", 20))).map_err(err)?;
        // The keys, drawn by hand: colour is the kernel, shape the output precision.
        for (j, kernel) in Kernel::ALL.map(Kernel::name).into_iter().enumerate() {
            let x = 20 + 105 * j as i32;
            top.draw(&Circle::new((x, 44), 5, colour(kernel).filled())).map_err(err)?;
            top.draw(&Text::new(kernel.to_string(), (x + 10, 37), ("sans-serif", 15))).map_err(err)?;
        }
        for (j, p) in Precision::ALL.map(Precision::name).into_iter().enumerate() {
            let x = 850 + 110 * j as i32;
            let style = BLACK.filled();
            match p {
                "exr-f32" => top.draw(&Circle::new((x, 44), 5, style)),
                "exr-f16" => top.draw(&TriangleMarker::new((x, 44), 6, style)),
                "png16" => top.draw(&Rectangle::new([(x - 4, 40), (x + 4, 48)], style)),
                _ => top.draw(&Cross::new((x, 44), 5, BLACK.stroke_width(2))),
            }
            .map_err(err)?;
            top.draw(&Text::new(p.to_string(), (x + 10, 37), ("sans-serif", 15))).map_err(err)?;
        }
        top.draw(&Text::new("— Pareto front".to_string(), (1300, 37), ("sans-serif", 15))).map_err(err)?;

        let xs: Vec<f64> = summary.iter().map(|r| r.wall_ms_per_mpx).filter(|v| v.is_finite()).collect();
        if xs.is_empty() {
            return Err("no finite points to chart".into());
        }
        let x0 = xs.iter().copied().fold(f64::INFINITY, f64::min) * 0.9;
        let x1 = xs.iter().copied().fold(0.0, f64::max) * 1.05;
        let panels = body.split_evenly((2, 3));
        type Metric = (fn(&SummaryRow) -> f64, fn(&SummaryRow) -> bool, &'static str);
        let metrics: [Metric; 2] =
            [(|r| r.rms_sin32, |r| r.pareto_sin32, "sinusoid λ = 32, 45°"), (|r| r.rms_all, |r| r.pareto_all, "all fields pooled")];
        for (p, panel) in panels.iter().enumerate() {
            let (value, on_front, what) = metrics[p / 3];
            let depth = ["8-bit", "16-bit", "float"][p % 3];
            let ys: Vec<f64> = summary.iter().map(value).filter(|v| v.is_finite() && *v > 0.0).collect();
            let y0 = ys.iter().copied().fold(f64::INFINITY, f64::min) / 1.5;
            let y1 = ys.iter().copied().fold(0.0, f64::max) * 1.5;
            let rows: Vec<&SummaryRow> = summary.iter().filter(|r| r.depth == depth).collect();
            let mut chart = ChartBuilder::on(panel)
                .caption(format!("{depth} input — {what}"), ("sans-serif", 17))
                .margin(12)
                .x_label_area_size(36)
                .y_label_area_size(64)
                .build_cartesian_2d(x0..x1, (y0..y1).log_scale())
                .map_err(|e| e.to_string())?;
            chart
                .configure_mesh()
                .light_line_style(WHITE)
                .x_desc("wall time per megapixel (ms)")
                .y_desc("RMS angle error (°)")
                .x_label_formatter(&|v| format!("{v:.0}"))
                .y_label_formatter(&|v| if *v >= 1.0 { format!("{v:.0}") } else { format!("{v:.1e}") })
                .draw()
                .map_err(|e| e.to_string())?;
            let mut front: Vec<(f64, f64)> = rows.iter().filter(|r| on_front(r)).map(|r| (r.wall_ms_per_mpx, value(r))).collect();
            front.sort_by(|a, b| a.0.total_cmp(&b.0));
            chart.draw_series(LineSeries::new(front, BLACK.mix(0.5).stroke_width(1))).map_err(|e| e.to_string())?;
            for kernel in Kernel::ALL.map(Kernel::name) {
                let c = colour(kernel);
                for precision in Precision::ALL.map(Precision::name) {
                    let pts: Vec<(f64, f64)> = rows
                        .iter()
                        .filter(|r| r.kernel == kernel && r.precision == precision)
                        .map(|r| (r.wall_ms_per_mpx, value(r)))
                        .collect();
                    let style = c.filled();
                    // One shape per precision, as concrete element types (plotters' dynamic
                    // elements cannot borrow the string backend).
                    match precision {
                        "exr-f32" => chart.draw_series(pts.into_iter().map(|p| Circle::new(p, 5, style))),
                        "exr-f16" => chart.draw_series(pts.into_iter().map(|p| TriangleMarker::new(p, 6, style))),
                        "png16" => {
                            chart.draw_series(pts.into_iter().map(|p| EmptyElement::at(p) + Rectangle::new([(-4, -4), (4, 4)], style)))
                        }
                        _ => chart.draw_series(pts.into_iter().map(|p| Cross::new(p, 5, c.stroke_width(2)))),
                    }
                    .map_err(|e| e.to_string())?;
                }
            }
        }
        root.present().map_err(err)?;
    }
    Ok(out)
}
