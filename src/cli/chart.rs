//! The report's chart: error against run time, one panel per input depth, one point per
//! kernel × precision, with each panel's Pareto front.

use crate::report::{Precision, SummaryRow};
use crate::Kernel;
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

/// Font sizes in the page's pixels: plotters draws a font at 0.806 of the size it is given, and
/// the chart is shown about 900 pixels wide, so these read as 13–16 px there.
fn font(px: f64) -> (&'static str, f64) {
    ("sans-serif", px / 0.806)
}

/// Renders the summary as an SVG document: columns are input depths; the top row is the error on
/// the λ = 32 sinusoid, the bottom row pooled over every field; each panel draws its Pareto
/// front as a line through the points no other point beats (less time and less error).
pub fn svg(summary: &[SummaryRow], title: &str) -> Result<String, String> {
    let err = |e: plotters::drawing::DrawingAreaErrorKind<std::io::Error>| e.to_string();
    let mut out = String::new();
    {
        let root = SVGBackend::with_string(&mut out, (1200, 1080)).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let (top, body) = root.split_vertically(110);
        top.draw(&Text::new(title.to_string(), (16, 8), font(20.0))).map_err(err)?;
        // The keys, drawn by hand: colour is the kernel, shape the output precision.
        for (j, kernel) in Kernel::ALL.map(Kernel::name).into_iter().enumerate() {
            let x = 24 + 120 * j as i32;
            top.draw(&Circle::new((x, 52), 7, colour(kernel).filled())).map_err(err)?;
            top.draw(&Text::new(kernel.to_string(), (x + 13, 42), font(18.0))).map_err(err)?;
        }
        for (j, p) in Precision::ALL.map(Precision::name).into_iter().enumerate() {
            let x = 24 + 120 * j as i32;
            let style = BLACK.filled();
            match p {
                "exr-f32" => top.draw(&Circle::new((x, 88), 7, style)),
                "exr-f16" => top.draw(&TriangleMarker::new((x, 88), 8, style)),
                "png16" => top.draw(&Rectangle::new([(x - 6, 82), (x + 6, 94)], style)),
                _ => top.draw(&Cross::new((x, 88), 7, BLACK.stroke_width(2))),
            }
            .map_err(err)?;
            top.draw(&Text::new(p.to_string(), (x + 13, 78), font(18.0))).map_err(err)?;
        }
        let key = 24 + 120 * Precision::ALL.len() as i32;
        top.draw(&PathElement::new(vec![(key, 88), (key + 40, 88)], front_style())).map_err(err)?;
        top.draw(&Text::new("Pareto front".to_string(), (key + 50, 78), font(18.0))).map_err(err)?;

        let xs: Vec<f64> = summary.iter().map(|r| r.wall_ms_per_mpx).filter(|v| v.is_finite()).collect();
        if xs.is_empty() {
            return Err("no finite points to chart".into());
        }
        let x0 = xs.iter().copied().fold(f64::INFINITY, f64::min) * 0.9;
        let x1 = xs.iter().copied().fold(0.0, f64::max) * 1.05;
        let panels = body.split_evenly((2, 3));
        type Metric = (fn(&SummaryRow) -> f64, fn(&SummaryRow) -> bool, &'static str);
        let metrics: [Metric; 2] =
            [(|r| r.rms_sin32, |r| r.pareto_sin32, "sinusoid λ = 32"), (|r| r.rms_all, |r| r.pareto_all, "all fields")];
        for (p, panel) in panels.iter().enumerate() {
            let (value, on_front, what) = metrics[p / 3];
            let depth = ["8-bit", "16-bit", "float"][p % 3];
            let ys: Vec<f64> = summary.iter().map(value).filter(|v| v.is_finite() && *v > 0.0).collect();
            let y0 = ys.iter().copied().fold(f64::INFINITY, f64::min) / 1.5;
            let y1 = ys.iter().copied().fold(0.0, f64::max) * 1.5;
            let rows: Vec<&SummaryRow> = summary.iter().filter(|r| r.depth == depth).collect();
            let mut chart = ChartBuilder::on(panel)
                .caption(format!("{depth} input, {what}"), font(19.0))
                .margin(10)
                .x_label_area_size(58)
                .y_label_area_size(84)
                .build_cartesian_2d(x0..x1, (y0..y1).log_scale())
                .map_err(|e| e.to_string())?;
            chart
                .configure_mesh()
                .light_line_style(WHITE)
                .label_style(font(15.0))
                .axis_desc_style(font(16.0))
                .x_labels(5)
                .y_labels(12)
                .x_desc("wall time per megapixel (ms)")
                .y_desc("RMS angle error (degrees)")
                .x_label_formatter(&|v| format!("{v:.0}"))
                .y_label_formatter(&|v| if *v >= 1.0 { format!("{v:.0}") } else { format!("{v:.0e}") })
                .draw()
                .map_err(|e| e.to_string())?;
            let mut front: Vec<(f64, f64)> = rows.iter().filter(|r| on_front(r)).map(|r| (r.wall_ms_per_mpx, value(r))).collect();
            front.sort_by(|a, b| a.0.total_cmp(&b.0));
            chart.draw_series(std::iter::once(PathElement::new(front, front_style()))).map_err(|e| e.to_string())?;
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
                        "exr-f32" => chart.draw_series(pts.into_iter().map(|p| Circle::new(p, 6, style))),
                        "exr-f16" => chart.draw_series(pts.into_iter().map(|p| TriangleMarker::new(p, 7, style))),
                        "png16" => {
                            chart.draw_series(pts.into_iter().map(|p| EmptyElement::at(p) + Rectangle::new([(-5, -5), (5, 5)], style)))
                        }
                        _ => chart.draw_series(pts.into_iter().map(|p| Cross::new(p, 6, c.stroke_width(2)))),
                    }
                    .map_err(|e| e.to_string())?;
                }
            }
        }
        root.present().map_err(err)?;
    }
    Ok(out)
}

/// The front's stroke: a dark line, never a filled shape.
fn front_style() -> ShapeStyle {
    RGBColor(60, 60, 60).stroke_width(2)
}
