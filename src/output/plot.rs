//! PNG line charts: several named series of (x, y) points on one pair of axes, for time
//! series (x = t) and x-y plots alike, one chart or a grid of panels per image.
//!
//! Drawn with plotters' bitmap backend into memory, encoded with `png` and written with
//! [`write_atomic`]. Text uses DejaVu Sans, embedded (`assets/fonts/`, its
//! licence beside it), so no system font is needed.

use super::files::write_atomic;
use crate::analysis::flight::{Trajectory, CURVE_STEP_S, CURVE_WINDOW_S};
use crate::model::AbdomenConfig;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;
use std::sync::OnceLock;

const FONT: &str = "sans-serif";
static FONT_BYTES: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");

/// A plotting failure (drawing or writing), as text.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct PlotError(pub String);

fn err(e: impl std::fmt::Display) -> PlotError {
    PlotError(e.to_string())
}

/// One named curve. Non-finite points break the line.
#[derive(Debug, Clone)]
pub struct Series {
    pub name: String,
    pub points: Vec<(f64, f64)>,
    /// Dashed instead of solid.
    pub dashed: bool,
    /// Its colour's index in the palette (default: the series' own index in its chart).
    pub colour: Option<usize>,
}

impl Series {
    pub fn new(name: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Series {
            name: name.into(),
            points,
            dashed: false,
            colour: None,
        }
    }

    /// From parallel slices of x and y.
    pub fn from_xy(name: impl Into<String>, x: &[f64], y: &[f64]) -> Self {
        Series::new(name, x.iter().copied().zip(y.iter().copied()).collect())
    }

    pub fn dashed(mut self) -> Self {
        self.dashed = true;
        self
    }

    pub fn colour(mut self, index: usize) -> Self {
        self.colour = Some(index);
        self
    }
}

/// Where the legend goes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Legend {
    UpperRight,
    LowerRight,
}

/// One chart: title, axis labels (with units, e.g. `t (s)`), series and optional shaded x
/// spans (e.g. the downstrokes).
#[derive(Debug, Clone)]
pub struct Chart {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub series: Vec<Series>,
    pub shaded: Vec<(f64, f64)>,
    pub legend: Legend,
    /// Fixed axis ranges; `None` fits the data with a margin.
    pub x_range: Option<(f64, f64)>,
    pub y_range: Option<(f64, f64)>,
}

impl Chart {
    pub fn new(
        title: impl Into<String>,
        x_label: impl Into<String>,
        y_label: impl Into<String>,
    ) -> Self {
        Chart {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            series: Vec::new(),
            shaded: Vec::new(),
            legend: Legend::UpperRight,
            x_range: None,
            y_range: None,
        }
    }

    pub fn with(mut self, series: Series) -> Self {
        self.series.push(series);
        self
    }

    pub fn legend(mut self, legend: Legend) -> Self {
        self.legend = legend;
        self
    }

    pub fn shade(mut self, spans: Vec<(f64, f64)>) -> Self {
        self.shaded = spans;
        self
    }

    pub fn x_range(mut self, lo: f64, hi: f64) -> Self {
        self.x_range = Some((lo, hi));
        self
    }

    pub fn y_range(mut self, lo: f64, hi: f64) -> Self {
        self.y_range = Some((lo, hi));
        self
    }

    /// The y range that holds all but `tail` (a fraction, at each end) of the points, padded
    /// by `pad` of its width: a zoom past rare spikes.
    pub fn robust_y_range(&self, tail: f64, pad: f64) -> (f64, f64) {
        let mut y: Vec<f64> = self
            .series
            .iter()
            .flat_map(|s| s.points.iter().map(|p| p.1))
            .filter(|v| v.is_finite())
            .collect();
        if y.is_empty() {
            return (0.0, 1.0);
        }
        y.sort_by(f64::total_cmp);
        let at = |q: f64| y[((y.len() - 1) as f64 * q).round() as usize];
        let (lo, hi) = (at(tail), at(1.0 - tail));
        let d = (hi - lo).max(1e-12) * pad;
        (lo - d, hi + d)
    }

    /// Writes this chart alone as a PNG of `size` pixels, and its SVG beside it.
    pub fn write_png(&self, path: &Path, size: (u32, u32)) -> Result<(), PlotError> {
        write_panels(path, std::slice::from_ref(self), 1, size)
    }
}

/// Distinct colours (Tableau 10), cycled: the colour [`colours`] gives a run in every figure
/// and in the recordings (`recording.rs`), so that a robot in the viewer and its curves in a
/// PNG are told apart by the same hue.
pub const PALETTE: [[u8; 3]; 10] = [
    [31, 119, 180],
    [255, 127, 14],
    [44, 160, 44],
    [214, 39, 40],
    [148, 103, 189],
    [140, 86, 75],
    [227, 119, 194],
    [127, 127, 127],
    [188, 189, 34],
    [23, 190, 207],
];

/// [`PALETTE`]'s colours by name, for the titles that stand in for a legend.
pub const COLOUR_NAMES: [&str; 10] = [
    "blue", "orange", "green", "red", "purple", "brown", "pink", "grey", "olive", "cyan",
];

/// Each run's index in [`PALETTE`], the runs being of the abdomen configurations `configs`:
/// its configuration's (none blue, fixed orange, undulating green) when no two runs share
/// one, so that a configuration is drawn in one colour by `brb run`, `validate`, `compare`
/// and `fit`, in the PNGs and in the viewer; its place in the list otherwise (a sweep of one
/// configuration, two variants of one robot).
pub fn colours(configs: &[AbdomenConfig]) -> Vec<usize> {
    let distinct = configs
        .iter()
        .enumerate()
        .all(|(i, c)| !configs[..i].contains(c));
    if distinct {
        configs.iter().map(|c| colour_of(*c)).collect()
    } else {
        (0..configs.len()).collect()
    }
}

/// The configuration's own index in [`PALETTE`]: a run alone, or among runs of other
/// configurations ([`colours`]).
pub fn colour_of(config: AbdomenConfig) -> usize {
    match config {
        AbdomenConfig::None => 0,
        AbdomenConfig::Fixed => 1,
        AbdomenConfig::Undulating => 2,
    }
}

fn register_font() -> Result<(), PlotError> {
    static DONE: OnceLock<bool> = OnceLock::new();
    let ok = *DONE.get_or_init(|| {
        plotters::style::register_font(FONT, FontStyle::Normal, FONT_BYTES).is_ok()
    });
    if ok {
        Ok(())
    } else {
        Err(PlotError("the embedded font cannot be read".into()))
    }
}

/// Writes `charts` as a grid of `columns` panels (row by row) into one PNG of `size` pixels at
/// `path`, and the same figure as vector graphics beside it ([`svg_path`]), for papers.
pub fn write_panels(
    path: &Path,
    charts: &[Chart],
    columns: usize,
    size: (u32, u32),
) -> Result<(), PlotError> {
    let png = render_panels(charts, columns, size)?;
    let svg = render_svg(charts, columns, size)?;
    let failed = |p: &Path, e: std::io::Error| PlotError(format!("{}: {e}", p.display()));
    write_atomic(path, |f| f.write_all(&png)).map_err(|e| failed(path, e))?;
    let vector = svg_path(path);
    write_atomic(&vector, |f| f.write_all(svg.as_bytes())).map_err(|e| failed(&vector, e))
}

/// Where [`write_panels`] puts a figure's SVG: the PNG's path with `.svg`.
pub fn svg_path(png: &Path) -> std::path::PathBuf {
    png.with_extension("svg")
}

/// The file names a figure written as `name.png` occupies: the PNG and its SVG.
pub fn figure_files(png_name: &str) -> [String; 2] {
    let stem = png_name.strip_suffix(".png").unwrap_or(png_name);
    [format!("{stem}.png"), format!("{stem}.svg")]
}

/// Renders `charts` as a grid of panels into an SVG document (text in the font family the
/// PNG embeds, which the reader's system supplies).
pub fn render_svg(
    charts: &[Chart],
    columns: usize,
    (w, h): (u32, u32),
) -> Result<String, PlotError> {
    register_font()?;
    let columns = columns.max(1);
    let rows = charts.len().div_ceil(columns).max(1);
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let areas = root.split_evenly((rows, columns));
        for (chart, area) in charts.iter().zip(areas.iter()) {
            draw(chart, area)?;
        }
        root.present().map_err(err)?;
    }
    Ok(svg)
}

/// Renders `charts` as a grid of panels and returns the encoded PNG.
pub fn render_panels(
    charts: &[Chart],
    columns: usize,
    (w, h): (u32, u32),
) -> Result<Vec<u8>, PlotError> {
    register_font()?;
    let columns = columns.max(1);
    let rows = charts.len().div_ceil(columns).max(1);
    let mut rgb = vec![255u8; (w as usize) * (h as usize) * 3];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let areas = root.split_evenly((rows, columns));
        for (chart, area) in charts.iter().zip(areas.iter()) {
            draw(chart, area)?;
        }
        root.present().map_err(err)?;
    }
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, w, h);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut writer = enc.write_header().map_err(err)?;
        writer.write_image_data(&rgb).map_err(err)?;
    }
    Ok(out)
}

/// The finite range of some values, padded by `pad` of its width (a unit span if empty or flat).
fn fit(values: impl Iterator<Item = f64>, pad: f64) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    if lo > hi {
        return (0.0, 1.0);
    }
    if hi - lo < 1e-12 * (1.0 + lo.abs()) {
        let d = if lo == 0.0 { 1.0 } else { 0.1 * lo.abs() };
        return (lo - d, hi + d);
    }
    let d = pad * (hi - lo);
    (lo - d, hi + d)
}

/// Tick labels with as many decimals as the tick spacing needs.
fn tick_label(v: f64, span: f64) -> String {
    let step = span / 8.0;
    let decimals = if step > 0.0 {
        (-step.log10().floor()).clamp(0.0, 8.0) as usize
    } else {
        2
    };
    let s = format!("{v:.decimals$}");
    if s.starts_with('-') && s[1..].chars().all(|c| c == '0' || c == '.') {
        s[1..].to_string()
    } else {
        s
    }
}

fn draw<DB: DrawingBackend>(chart: &Chart, area: &DrawingArea<DB, Shift>) -> Result<(), PlotError> {
    let points = || chart.series.iter().flat_map(|s| s.points.iter());
    let (x0, x1) = chart
        .x_range
        .unwrap_or_else(|| fit(points().map(|p| p.0), 0.0));
    let (h, w) = (area.dim_in_pixel().1 as f64, area.dim_in_pixel().0 as f64);
    let text = (h / 28.0).clamp(13.0, 20.0);
    let named = chart.series.iter().filter(|s| !s.name.is_empty()).count();
    let (y0, y1) = chart.y_range.unwrap_or_else(|| {
        let (y0, y1) = fit(
            points().filter(|p| p.0 >= x0 && p.0 <= x1).map(|p| p.1),
            0.06,
        );
        // Room for the legend above or below the data, so it covers none of it.
        let legend_px = named as f64 * text * 1.6 + 12.0;
        let plot_px = (h - text * 6.0).max(1.0);
        let frac = if named == 0 {
            0.0
        } else {
            (legend_px / plot_px).min(0.6)
        };
        let extra = (y1 - y0) * frac / (1.0 - frac);
        match chart.legend {
            Legend::UpperRight => (y0, y1 + extra),
            Legend::LowerRight => (y0 - extra, y1),
        }
    });
    let mut ctx = ChartBuilder::on(area)
        .caption(&chart.title, (FONT, text * 1.2))
        .margin((w / 60.0).max(8.0) as u32)
        .x_label_area_size((text * 3.0) as u32)
        .y_label_area_size((text * 4.5) as u32)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(err)?;
    let (xs, ys) = (x1 - x0, y1 - y0);
    let x_fmt = move |v: &f64| tick_label(*v, xs);
    let y_fmt = move |v: &f64| tick_label(*v, ys);
    ctx.configure_mesh()
        .x_desc(&chart.x_label)
        .y_desc(&chart.y_label)
        .x_label_formatter(&x_fmt)
        .y_label_formatter(&y_fmt)
        .label_style((FONT, text))
        .axis_desc_style((FONT, text))
        .light_line_style(RGBColor(235, 235, 235))
        .bold_line_style(RGBColor(205, 205, 205))
        .draw()
        .map_err(err)?;
    for &(a, b) in &chart.shaded {
        let (a, b) = (a.max(x0), b.min(x1));
        if a < b {
            ctx.draw_series(std::iter::once(Rectangle::new(
                [(a, y0), (b, y1)],
                RGBColor(120, 120, 120).mix(0.12).filled(),
            )))
            .map_err(err)?;
        }
    }
    let stroke = (h / 300.0).clamp(1.0, 2.5) as u32 + 1;
    for (i, s) in chart.series.iter().enumerate() {
        let [r, g, b] = PALETTE[s.colour.unwrap_or(i) % PALETTE.len()];
        let colour = RGBColor(r, g, b);
        let style = ShapeStyle::from(colour).stroke_width(stroke);
        // One path per finite run of points.
        let mut runs: Vec<Vec<(f64, f64)>> = vec![Vec::new()];
        for &(x, y) in &s.points {
            if chart.x_range.is_some() && !(x0..=x1).contains(&x) {
                continue;
            }
            if x.is_finite() && y.is_finite() {
                runs.last_mut().expect("one run").push((x, y));
            } else if !runs.last().expect("one run").is_empty() {
                runs.push(Vec::new());
            }
        }
        let mut labelled = false;
        for run in runs.into_iter().filter(|r| !r.is_empty()) {
            let anno = if s.dashed {
                ctx.draw_series(DashedLineSeries::new(
                    run,
                    (text * 0.6) as u32,
                    (text * 0.4) as u32,
                    style,
                ))
                .map_err(err)?
            } else {
                ctx.draw_series(LineSeries::new(run, style)).map_err(err)?
            };
            if !labelled && !s.name.is_empty() {
                // A dashed series' swatch is dashed too: two strokes with a gap.
                let gap = if s.dashed { (8, 12) } else { (20, 20) };
                anno.label(s.name.clone()).legend(move |(x, y)| {
                    let style = colour.stroke_width(3);
                    EmptyElement::at((x, y))
                        + PathElement::new(vec![(0, 0), (gap.0, 0)], style)
                        + PathElement::new(vec![(gap.1, 0), (20, 0)], style)
                });
                labelled = true;
            }
        }
    }
    let position = match chart.legend {
        Legend::UpperRight => SeriesLabelPosition::UpperRight,
        Legend::LowerRight => SeriesLabelPosition::LowerRight,
    };
    if named > 0 {
        ctx.configure_series_labels()
            .position(position)
            .label_font((FONT, text))
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(160, 160, 160))
            .draw()
            .map_err(err)?;
    }
    Ok(())
}

/// One flight of [`write_flight_plots`]: its name, and how it is drawn (a trial dashed in its
/// simulation's colour).
pub struct Flight<'a> {
    pub name: &'a str,
    pub flight: &'a Trajectory,
    pub colour: usize,
    pub dashed: bool,
    /// The flapping-frequency curve where the pitch band cannot give it (a flight held to a
    /// trial's pitch: [`crate::analysis::metrics::stroke_frequency_curve`]).
    pub beats: Option<&'a [(f64, f64)]>,
}

impl Flight<'_> {
    fn series(&self, s: Series) -> Series {
        let s = s.colour(self.colour);
        if self.dashed {
            s.dashed()
        } else {
            s
        }
    }
}

/// Flights overlaid, as the paper's Figs. data and 3dline: position, velocity and attitude
/// against time since release, and the path in three projections. x and y are taken from
/// the release point and z as it is, so flights released at different places overlay.
/// Writes `DIR/PREFIX-{position,velocity,attitude,trajectory}.png`; returns the file names.
pub fn write_flight_plots(
    dir: &Path,
    prefix: &str,
    flights: &[Flight],
) -> Result<Vec<String>, PlotError> {
    let rel = |f: &Trajectory, c: usize| -> Vec<f64> {
        let p0 = f
            .pos
            .first()
            .map_or(0.0, |p| if c < 2 { p[c] } else { 0.0 });
        f.pos.iter().map(|p| p[c] - p0).collect()
    };
    let time_chart = |title: &str, unit: &str, value: &dyn Fn(&Trajectory) -> Vec<f64>| {
        flights
            .iter()
            .fold(Chart::new(title, "t since release (s)", unit), |c, f| {
                c.with(f.series(Series::from_xy(f.name, &f.flight.t, &value(f.flight))))
            })
    };
    let axes = ["x", "y", "z"];
    let mut files = Vec::new();
    let mut write = |name: &str, charts: &[Chart], columns: usize, size: (u32, u32)| {
        let file = format!("{prefix}-{name}.png");
        write_panels(&dir.join(&file), charts, columns, size)?;
        files.extend(figure_files(&file));
        Ok::<(), PlotError>(())
    };
    let position: Vec<Chart> = (0..3)
        .map(|c| {
            let what = if c < 2 { " from release" } else { "" };
            time_chart(
                &format!("{}{what}", axes[c]),
                &format!("{} (m)", axes[c]),
                &|f| rel(f, c),
            )
        })
        .collect();
    write("position", &position, 1, (1400, 1200))?;
    let velocity: Vec<Chart> = (0..3)
        .map(|c| {
            time_chart(
                &format!("v{}", axes[c]),
                &format!("v{} (m/s)", axes[c]),
                &|f| f.vel.iter().map(|v| v[c]).collect(),
            )
        })
        .collect();
    write("velocity", &velocity, 1, (1400, 1200))?;
    // Against the path and unwrapped, so a tumble reads as one curve (Trajectory::attitude).
    let attitude: Vec<Chart> = [
        "roll about the body axis, left wing up + (unwrapped)",
        "pitch of the body axis in the vertical plane through the path, nose up - (unwrapped)",
        "yaw of the body axis from the path's plane, nose left +",
    ]
    .iter()
    .enumerate()
    .map(|(c, name)| {
        time_chart(
            name,
            &format!("{} (deg)", ["roll", "pitch", "yaw"][c]),
            &|f| f.attitude().iter().map(|r| r[c].to_degrees()).collect(),
        )
    })
    .collect();
    write("attitude", &attitude, 1, (1400, 1200))?;
    let trajectory: Vec<Chart> = [("side", 0, 2), ("top", 0, 1), ("front", 1, 2)]
        .iter()
        .map(|&(view, a, b)| {
            flights.iter().fold(
                Chart::new(
                    format!("{view} view"),
                    format!("{} (m)", axes[a]),
                    format!("{} (m)", axes[b]),
                ),
                |c, f| {
                    let (x, y) = (rel(f.flight, a), rel(f.flight, b));
                    c.with(f.series(Series::from_xy(f.name, &x, &y)))
                },
            )
        })
        .collect();
    write("trajectory", &trajectory, 3, (1800, 650))?;
    for (name, title, unit, curve) in [
        (
            "flap-frequency",
            "flapping frequency (fundamental of pitch 4-20 Hz)",
            "f (Hz)",
            Trajectory::flap_frequency_curve as fn(&Trajectory, f64, f64) -> Vec<(f64, f64)>,
        ),
        (
            "pitch-oscillation",
            "pitch oscillation (RMS of pitch 4-20 Hz)",
            "pitch (deg)",
            Trajectory::pitch_osc_curve,
        ),
    ] {
        let held = name == "flap-frequency" && flights.iter().any(|f| f.beats.is_some());
        let title = if held {
            format!("{title}; held flights: their strokes")
        } else {
            title.to_string()
        };
        let chart = flights.iter().fold(
            Chart::new(
                format!("{title}, {CURVE_WINDOW_S} s windows every {CURVE_STEP_S} s"),
                "t since release (s), window centre",
                unit,
            ),
            |c, f| {
                let points = match f.beats {
                    Some(beats) if name == "flap-frequency" => beats.to_vec(),
                    _ => curve(f.flight, CURVE_WINDOW_S, CURVE_STEP_S),
                };
                c.with(f.series(Series::new(f.name, points)))
            },
        );
        write(name, &[chart], 1, (1400, 600))?;
    }
    Ok(files)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A configuration keeps its colour alone and among the others, in any order; runs that
    /// share a configuration are told apart by their place.
    #[test]
    fn a_configuration_has_one_colour() {
        use AbdomenConfig::*;
        assert_eq!(colours(&[Undulating]), [2]);
        assert_eq!(colours(&[Fixed, None, Undulating]), [1, 0, 2]);
        assert_eq!(colours(&[Undulating, Undulating]), [0, 1]);
        assert_eq!(COLOUR_NAMES.len(), PALETTE.len());
    }

    #[test]
    fn renders_a_png_with_panels_and_gaps() {
        let t: Vec<f64> = (0..200).map(|i| i as f64 * 0.01).collect();
        let y: Vec<f64> = t
            .iter()
            .map(|t| {
                if (0.5..0.6).contains(t) {
                    f64::NAN
                } else {
                    t.sin()
                }
            })
            .collect();
        let a = Chart::new("sine", "t (s)", "y (1)")
            .with(Series::from_xy("sin", &t, &y))
            .with(
                Series::from_xy("cos", &t, &t.iter().map(|t| t.cos()).collect::<Vec<_>>()).dashed(),
            )
            .shade(vec![(0.2, 0.4)]);
        let b = Chart::new("empty", "x (m)", "y (m)").legend(Legend::LowerRight);
        let png = render_panels(&[a, b], 2, (640, 240)).unwrap();
        assert_eq!(&png[1..4], b"PNG");
    }

    #[test]
    fn tick_labels_follow_the_spacing() {
        assert_eq!(tick_label(0.3, 1.0), "0.3");
        assert_eq!(tick_label(0.25, 0.5), "0.25");
        assert_eq!(tick_label(20.0, 80.0), "20");
        assert_eq!(tick_label(-0.0001, 0.5), "0.00");
    }
}
