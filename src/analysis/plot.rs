//! Log–log convergence plots (RMSE against time and against spp, one line
//! per combination) as SVG and PNG, drawn with `plotters`.
//!
//! Text needs no system font: plotters' `ab_glyph` feature measures and
//! rasterizes it with the embedded Roboto subset (`font/`, Apache-2.0);
//! the SVG carries it as `<text>` elements, which any viewer draws with its
//! own sans-serif font. The PNG is encoded with the `png` crate.

use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::sync::Once;

use plotters::coord::Shift;
use plotters::prelude::*;

use super::converge::ConvergeReport;
use super::report::Summary;
use crate::Error;

/// The embedded font (see `font/README.md`).
static FONT: &[u8] = include_bytes!("font/Roboto-Regular-subset.ttf");

/// Plot size in pixels.
const SIZE: (u32, u32) = (900, 600);

/// Line colours, in series order (cycled).
const PALETTE: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(23, 190, 207),
];

/// One line of a plot.
#[derive(Clone, Debug, PartialEq)]
pub struct Series {
    /// Legend text.
    pub label: String,
    /// `(x, y)`, both positive.
    pub points: Vec<(f64, f64)>,
}

/// A log–log plot.
#[derive(Clone, Debug, PartialEq)]
pub struct Plot {
    /// Title.
    pub title: String,
    /// x-axis caption.
    pub x_label: String,
    /// y-axis caption.
    pub y_label: String,
    /// The lines.
    pub series: Vec<Series>,
    /// A dashed horizontal line (value, legend text), e.g. the
    /// reference's own noise.
    pub floor: Option<(f64, String)>,
}

fn plot_error(e: impl std::fmt::Display) -> Error {
    Error::Invalid(format!("plot: {e}"))
}

fn register_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // The font is a compile-time constant known to parse; a failure
        // would only leave plots without text metrics (an error later).
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
    });
}

/// An axis label: three significant digits, shortest form (`4`, `0.25`,
/// `1e-3`).
fn tick(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let magnitude = v.abs().log10().floor();
    if !(-2.0..5.0).contains(&magnitude) {
        return format!("{v:.1e}");
    }
    let scale = 10f64.powf(2.0 - magnitude);
    format!("{}", (v * scale).round() / scale)
}

/// A range covering `values` on a log axis, padded by a factor.
fn log_range(values: impl Iterator<Item = f64>) -> Option<std::ops::Range<f64>> {
    let (lo, hi) = values
        .filter(|v| v.is_finite() && *v > 0.0)
        .fold((f64::INFINITY, 0.0f64), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    if hi <= 0.0 {
        return None;
    }
    let (lo, hi) = if hi / lo < 1.5 {
        (lo / 1.5, hi * 1.5)
    } else {
        (lo, hi)
    };
    Some(lo / 1.25..hi * 1.25)
}

fn draw<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, plot: &Plot) -> Result<(), Error>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE).map_err(plot_error)?;
    let points = || plot.series.iter().flat_map(|s| s.points.iter());
    let x_range =
        log_range(points().map(|p| p.0)).ok_or_else(|| plot_error("no positive x values"))?;
    let y_range = log_range(points().map(|p| p.1).chain(plot.floor.iter().map(|f| f.0)))
        .ok_or_else(|| plot_error("no positive y values"))?;
    let mut chart = ChartBuilder::on(root)
        .caption(&plot.title, ("sans-serif", 22))
        .margin(14)
        .x_label_area_size(48)
        .y_label_area_size(80)
        .build_cartesian_2d(x_range.clone().log_scale(), y_range.log_scale())
        .map_err(plot_error)?;
    chart
        .configure_mesh()
        .x_desc(&plot.x_label)
        .y_desc(&plot.y_label)
        .x_labels(8)
        .y_labels(8)
        .x_label_formatter(&|x| tick(*x))
        .y_label_formatter(&|y| tick(*y))
        .light_line_style(RGBColor(235, 235, 235))
        .label_style(("sans-serif", 14))
        .axis_desc_style(("sans-serif", 16))
        .draw()
        .map_err(plot_error)?;
    for (i, s) in plot.series.iter().enumerate() {
        let color = PALETTE[i % PALETTE.len()];
        let pts: Vec<(f64, f64)> = s
            .points
            .iter()
            .copied()
            .filter(|(x, y)| *x > 0.0 && *y > 0.0 && x.is_finite() && y.is_finite())
            .collect();
        chart
            .draw_series(LineSeries::new(pts.clone(), color.stroke_width(2)))
            .map_err(plot_error)?
            .label(s.label.clone())
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
            });
        chart
            .draw_series(pts.iter().map(|&p| Circle::new(p, 4, color.filled())))
            .map_err(plot_error)?;
    }
    if let Some((value, label)) = &plot.floor {
        let grey = RGBColor(120, 120, 120);
        let line = vec![(x_range.start, *value), (x_range.end, *value)];
        chart
            .draw_series(DashedLineSeries::new(line, 8, 6, grey.stroke_width(1)))
            .map_err(plot_error)?
            .label(label.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], grey));
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 14))
        .draw()
        .map_err(plot_error)?;
    root.present().map_err(plot_error)?;
    Ok(())
}

/// Writes `plot` as `<stem>.svg` and `<stem>.png` in `dir`.
pub fn write_plot(dir: &Path, stem: &str, plot: &Plot) -> Result<Vec<PathBuf>, Error> {
    register_font();
    let svg_path = dir.join(format!("{stem}.svg"));
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, SIZE).into_drawing_area();
        draw(&root, plot)?;
    }
    std::fs::write(&svg_path, svg).map_err(|source| Error::Io {
        path: svg_path.clone(),
        source,
    })?;
    let png_path = dir.join(format!("{stem}.png"));
    let mut rgb = vec![0u8; (SIZE.0 * SIZE.1 * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, SIZE).into_drawing_area();
        draw(&root, plot)?;
    }
    write_rgb_png(&png_path, &rgb, SIZE)?;
    Ok(vec![svg_path, png_path])
}

fn write_rgb_png(path: &Path, rgb: &[u8], (w, h): (u32, u32)) -> Result<(), Error> {
    let io = |source| Error::Io {
        path: path.to_path_buf(),
        source,
    };
    let file = std::fs::File::create(path).map_err(io)?;
    let mut encoder = png::Encoder::new(BufWriter::new(file), w, h);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    let mut writer = encoder
        .write_header()
        .map_err(|e| io(std::io::Error::other(e)))?;
    writer
        .write_image_data(rgb)
        .map_err(|e| io(std::io::Error::other(e)))
}

fn series_of(summary: &[Summary], x: impl Fn(&Summary) -> Option<f64>) -> Vec<Series> {
    let mut out: Vec<Series> = Vec::new();
    for s in summary {
        let Some(xv) = x(s) else { continue };
        match out.iter_mut().find(|o| o.label == s.combination) {
            Some(o) => o.points.push((xv, s.rmse)),
            None => out.push(Series {
                label: s.combination.clone(),
                points: vec![(xv, s.rmse)],
            }),
        }
    }
    for o in &mut out {
        o.points.sort_by(|a, b| a.0.total_cmp(&b.0));
    }
    out
}

/// The two plots of a report: `rmse_vs_time` (every budget) and
/// `rmse_vs_spp` (spp budgets), with the reference's own noise
/// `√(reference variance)` as a dashed floor when known.
pub fn report_plots(report: &ConvergeReport) -> Vec<(String, Plot)> {
    let name = report
        .scene
        .file_stem()
        .map_or("scene".into(), |s| s.to_string_lossy().to_string());
    let floor = report
        .reference_variance
        .filter(|v| *v > 0.0)
        .map(|v| (v.sqrt(), "reference noise √var_ref".to_string()));
    let mut plots = vec![(
        "rmse_vs_time".to_string(),
        Plot {
            title: format!("{name}: RMSE against render time"),
            x_label: "render time [s]".into(),
            y_label: "RMSE".into(),
            series: series_of(&report.summary, |s| Some(s.wall_s)),
            floor: floor.clone(),
        },
    )];
    let by_spp = series_of(&report.summary, |s| {
        s.budget.starts_with("spp").then_some(s.spp)
    });
    if !by_spp.is_empty() {
        plots.push((
            "rmse_vs_spp".to_string(),
            Plot {
                title: format!("{name}: RMSE against samples per pixel"),
                x_label: "samples per pixel".into(),
                y_label: "RMSE".into(),
                series: by_spp,
                floor,
            },
        ));
    }
    plots
}
