//! Figures of the toolkit: stacked line panels, heat maps and box plots,
//! each written as a PNG and an SVG of the same drawing.
//!
//! Everything is validated before anything is drawn and both images are
//! rendered in memory before either file is written, so a bad input leaves no
//! file behind and a good one never leaves a half-written file
//! ([`atomic_write`]). Text uses the embedded DejaVu Sans ([`super::font`]),
//! so figures render the same on a machine with no fonts installed.
//!
//! Non-finite values are never drawn: a NaN or infinite sample breaks a line
//! (the gap is visible), is left out of axis ranges and box statistics, and
//! paints its heat-map cell grey.

use std::path::Path;

use crate::error::{Context, Result, bail, ensure};
use plotters::coord::Shift;
use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint, Ranged};
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::font::{self, FAMILY};
use super::output::atomic_write;

/// One curve of a [`Panel`]: `y[i]` against `x[i]`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Series {
    /// Legend text; a series with an empty label gets no legend entry.
    pub label: String,
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    /// Dashed line (for references: desired trajectories, bounds).
    pub dashed: bool,
}

impl Series {
    /// A solid curve.
    pub fn new(label: impl Into<String>, x: Vec<f64>, y: Vec<f64>) -> Self {
        Series {
            label: label.into(),
            x,
            y,
            dashed: false,
        }
    }

    /// A dashed curve.
    pub fn dashed(label: impl Into<String>, x: Vec<f64>, y: Vec<f64>) -> Self {
        Series {
            dashed: true,
            ..Series::new(label, x, y)
        }
    }
}

/// One set of axes: a title, axis labels (with units) and its curves, drawn
/// in the colours of [`PALETTE`] in order.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Panel {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub series: Vec<Series>,
    /// A logarithmic y axis (errors spanning decades); values <= 0 break the line.
    pub log_y: bool,
    /// A logarithmic x axis (costs spanning decades); values <= 0 break the line.
    pub log_x: bool,
    /// A dot at every sample of the solid curves (scattered measurements).
    pub markers: bool,
    /// Draw only `x` in this range (a zoom on a transient); `None`: all of it.
    pub x_range: Option<(f64, f64)>,
    /// Vertical lines with a caption (where a run stopped).
    pub marks: Vec<Mark>,
}

/// A vertical line across a panel at `x`, with a caption.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Mark {
    pub x: f64,
    pub label: String,
}

impl Panel {
    /// A panel with no curves yet.
    pub fn new(
        title: impl Into<String>,
        x_label: impl Into<String>,
        y_label: impl Into<String>,
    ) -> Self {
        Panel {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            ..Panel::default()
        }
    }

    /// Adds a curve.
    pub fn with(mut self, series: Series) -> Self {
        self.series.push(series);
        self
    }
}

/// Panels stacked vertically, one shared figure title.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    pub title: String,
    pub panels: Vec<Panel>,
    /// Image width (px).
    pub width: u32,
    /// Height of each panel (px); the image adds a title strip on top.
    pub panel_height: u32,
}

impl Figure {
    pub const DEFAULT_WIDTH: u32 = 1000;
    pub const DEFAULT_PANEL_HEIGHT: u32 = 350;

    /// A figure of the default size.
    pub fn new(title: impl Into<String>, panels: Vec<Panel>) -> Self {
        Figure {
            title: title.into(),
            panels,
            ..Figure::default()
        }
    }

    /// Image size (px) as written.
    pub fn size(&self) -> (u32, u32) {
        (
            self.width,
            title_strip(&self.title) + self.panel_height.saturating_mul(self.panels.len() as u32),
        )
    }
}

impl Default for Figure {
    fn default() -> Self {
        Figure {
            title: String::new(),
            panels: Vec::new(),
            width: Self::DEFAULT_WIDTH,
            panel_height: Self::DEFAULT_PANEL_HEIGHT,
        }
    }
}

/// Colour map over a regular grid; values row-major with rows = y index
/// (len = x.len() * y.len()); NaN cells drawn grey.
///
/// `x` and `y` are the cell centres, strictly increasing; each cell reaches
/// half-way to its neighbours. Colours follow viridis (perceptually uniform,
/// colour-blind safe) from the smallest to the largest finite value.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Heatmap {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    /// Caption of the colour bar (quantity and unit).
    pub value_label: String,
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    pub values: Vec<f64>,
    /// Tick labels at the cell centres (empty: numeric ticks along the axis).
    pub x_ticks: Vec<String>,
    pub y_ticks: Vec<String>,
    /// Colours on a log scale of the value (all finite values must be > 0;
    /// otherwise linear).
    pub log_colour: bool,
    /// Lines drawn over the cells, in the axes' coordinates, each with a
    /// legend entry (e.g. the task path over a workspace map); non-finite
    /// points break a line.
    pub paths: Vec<(String, Vec<(f64, f64)>)>,
}

impl Heatmap {
    /// Image size (px) as written.
    pub const SIZE: (u32, u32) = (900, 720);
}

/// Box-and-whisker (5/25/50/75/95 percentiles, plus the points beyond) per
/// group, side by side. Percentiles interpolate linearly between order
/// statistics ([`percentile`]).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Distributions {
    pub title: String,
    pub y_label: String,
    pub groups: Vec<(String, Vec<f64>)>,
}

impl Distributions {
    /// Most boxes side by side in one row; more groups wrap into further
    /// rows (sharing one value axis), so the figure stays readable.
    pub const GROUPS_PER_ROW: usize = 12;
    /// Width of one box's slot (px), room for its label in lines.
    pub const SLOT: u32 = 110;
    /// Most lines a box's label wraps into (the rest shortened in the middle).
    pub const MAX_LABEL_LINES: usize = 4;
    /// Height of one row's plot, without its label lines (px).
    const ROW_PLOT: u32 = 440;

    /// Rows and boxes per row: the groups spread evenly over the fewest
    /// rows of at most [`Self::GROUPS_PER_ROW`].
    pub fn rows(&self) -> (usize, usize) {
        let n = self.groups.len().max(1);
        let rows = n.div_ceil(Self::GROUPS_PER_ROW);
        (rows, n.div_ceil(rows))
    }

    /// Image width (px): at least 1000, wider with more boxes per row.
    fn width(&self) -> u32 {
        1000u32.max(170 + self.rows().1 as u32 * Self::SLOT)
    }

    /// The lines of each group's label as drawn, wrapped to its slot (at
    /// least [`Self::SLOT`] px less the room for the value axis).
    pub fn label_lines(&self) -> Vec<Vec<String>> {
        let width = (self.width() - 170) / self.rows().1.max(1) as u32 - 10;
        self.groups
            .iter()
            .map(|(name, v)| {
                let name = if v.iter().any(|x| x.is_finite()) {
                    name.clone()
                } else {
                    format!("{name} (no data)")
                };
                wrap_text(&name, TICK_SIZE, width, Self::MAX_LABEL_LINES)
            })
            .collect()
    }

    /// The values drawn on a log axis: all positive, spanning more than two
    /// decades (on a linear axis the small ones would sit flat on zero).
    pub fn log_scale(&self) -> bool {
        let all = self.groups.iter().flat_map(|(_, v)| v.iter().copied());
        match finite_range(all) {
            Some((lo, hi)) => lo > 0.0 && hi / lo > 100.0,
            None => false,
        }
    }

    /// Height of the strip under each row's plot: its label lines and the
    /// axis caption.
    fn x_area(&self) -> u32 {
        let lines = self.label_lines().iter().map(Vec::len).max().unwrap_or(1) as u32;
        TICK_LABEL_GAP + lines * LABEL_LINE + 34
    }

    /// Image size (px) as written: wider with more boxes per row, taller
    /// with more rows.
    pub fn size(&self) -> (u32, u32) {
        let rows = self.rows().0 as u32;
        let h = title_strip(&self.title) + rows * (Self::ROW_PLOT + self.x_area());
        (self.width(), h)
    }
}

/// Height of one line of a wrapped tick label (px).
const LABEL_LINE: u32 = 17;

/// Writes `dir/stem.png` and `dir/stem.svg`.
pub fn save_figure(fig: &Figure, dir: &Path, stem: &str) -> Result<()> {
    validate_figure(fig).with_context(|| format!("figure `{}`", fig.title))?;
    save(fig, dir, stem).with_context(|| format!("figure `{}`", fig.title))
}

/// Writes `dir/stem.png` and `dir/stem.svg`.
pub fn save_heatmap(h: &Heatmap, dir: &Path, stem: &str) -> Result<()> {
    validate_heatmap(h).with_context(|| format!("heat map `{}`", h.title))?;
    save(h, dir, stem).with_context(|| format!("heat map `{}`", h.title))
}

/// Writes `dir/stem.png` and `dir/stem.svg`.
pub fn save_distributions(d: &Distributions, dir: &Path, stem: &str) -> Result<()> {
    ensure!(
        !d.groups.is_empty(),
        "distributions `{}`: no groups",
        d.title
    );
    ensure!(
        d.groups.len() <= MAX_GROUPS,
        "distributions `{}`: {} groups, at most {MAX_GROUPS} fit one figure",
        d.title,
        d.groups.len()
    );
    save(d, dir, stem).with_context(|| format!("distributions `{}`", d.title))
}

/// The `p`-th percentile (0..=100) of ascending `sorted` finite values, by
/// linear interpolation between order statistics (R type 7, numpy's default):
/// rank `h = (n - 1) p / 100`. NaN for an empty slice.
pub fn percentile(sorted: &[f64], p: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let h = (sorted.len() - 1) as f64 * (p / 100.0).clamp(0.0, 1.0);
    let lo = h.floor() as usize;
    let hi = (lo + 1).min(sorted.len() - 1);
    sorted[lo] + (h - lo as f64) * (sorted[hi] - sorted[lo])
}

/// Colour-blind-safe line colours (Okabe & Ito, 2008), in the order series use
/// them; the yellow comes last because it is faint on white.
pub const PALETTE: [RGBColor; 8] = [
    RGBColor(0, 114, 178),   // blue
    RGBColor(213, 94, 0),    // vermillion
    RGBColor(0, 158, 115),   // bluish green
    RGBColor(204, 121, 167), // reddish purple
    RGBColor(230, 159, 0),   // orange
    RGBColor(86, 180, 233),  // sky blue
    RGBColor(0, 0, 0),       // black
    RGBColor(240, 228, 66),  // yellow
];

/// Colours of paths over a heat map: vermillion, then magenta (neither is
/// in viridis).
const PATH_COLOURS: [RGBColor; 2] = [RGBColor(213, 94, 0), RGBColor(204, 0, 153)];

/// Colour of heat-map cells with no finite value.
const NO_VALUE: RGBColor = RGBColor(190, 190, 190);
const TEXT: RGBColor = RGBColor(20, 20, 20);
const GRID: RGBColor = RGBColor(225, 225, 225);
const FRAME: RGBColor = RGBColor(120, 120, 120);

const FIGURE_TITLE_SIZE: f64 = 22.0;
const PANEL_TITLE_SIZE: f64 = 18.0;
const AXIS_LABEL_SIZE: f64 = 16.0;
const TICK_SIZE: f64 = 14.0;
const LEGEND_SIZE: f64 = 14.0;

const TICK_MARK: u32 = 5;
/// Pixels between an axis and its tick labels (plotters: twice the tick mark).
const TICK_LABEL_GAP: u32 = 2 * TICK_MARK;
/// Height under the plot for tick labels and the axis label.
const X_AXIS_AREA: u32 = 52;
const LINE_WIDTH: u32 = 2;

const MIN_WIDTH: u32 = 300;
/// Most box plots side by side (each gets 90 px).
const MAX_GROUPS: usize = 180;
const MIN_PANEL_HEIGHT: u32 = 150;
const MAX_SIDE: u32 = 16_384;

/// Height of the strip holding a figure title (a thin margin without one).
fn title_strip(title: &str) -> u32 {
    if title.is_empty() { 10 } else { 44 }
}

/// Something drawable the same way on the PNG and the SVG backend.
trait Drawing {
    fn size(&self) -> (u32, u32);
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>, svg: &SvgLines)
    -> Result<()>;
}

/// A plot area's corners in backend pixels and the data ranges they show:
/// data points mapped to sub-pixel coordinates for [`SvgLines`], and the
/// clip rectangle `(x, y, w, h)` of the area.
struct PixelFrame {
    /// The pixel of `(x.0, y.0)` and of `(x.1, y.1)`.
    low: (i32, i32),
    high: (i32, i32),
    x: (f64, f64),
    y: (f64, f64),
}

impl PixelFrame {
    fn to_px(&self, &(vx, vy): &(f64, f64)) -> (f64, f64) {
        let ((px0, py0), (px1, py1)) = (self.low, self.high);
        (
            f64::from(px0) + (vx - self.x.0) / (self.x.1 - self.x.0) * f64::from(px1 - px0),
            f64::from(py0) + (vy - self.y.0) / (self.y.1 - self.y.0) * f64::from(py1 - py0),
        )
    }

    fn clip(&self) -> (i32, i32, i32, i32) {
        let ((px0, py0), (px1, py1)) = (self.low, self.high);
        (
            px0.min(px1),
            py1.min(py0),
            (px1 - px0).abs() + 1,
            (py0 - py1).abs() + 1,
        )
    }
}

/// Lines written into the SVG by hand. plotters' SVG backend rounds every
/// coordinate to a whole pixel and draws a dashed line as hundreds of
/// separate segments; in the SVG pass the data lines are collected here
/// instead, as `<path>` elements with sub-pixel coordinates, a real
/// `stroke-dasharray` and a clip to the plot, and added on top.
#[derive(Default)]
struct SvgLines {
    on: bool,
    elements: std::cell::RefCell<Vec<String>>,
}

impl SvgLines {
    /// Adds a polyline of pixel points clipped to `clip` (x, y, w, h).
    fn push(
        &self,
        points: &[(f64, f64)],
        colour: RGBColor,
        width: f64,
        dash: Option<(u32, u32)>,
        clip: (i32, i32, i32, i32),
    ) {
        use std::fmt::Write as _;
        let mut el = self.elements.borrow_mut();
        let id = el.len();
        let RGBColor(r, g, b) = colour;
        let mut d = String::with_capacity(points.len() * 16);
        for (i, (x, y)) in points.iter().enumerate() {
            let _ = write!(d, "{}{x:.2} {y:.2}", if i == 0 { "M" } else { " L" });
        }
        let dash = dash.map_or(String::new(), |(a, g)| {
            format!(" stroke-dasharray=\"{a} {g}\"")
        });
        let (cx, cy, cw, ch) = clip;
        el.push(format!(
            "<clipPath id=\"spw-clip-{id}\"><rect x=\"{cx}\" y=\"{cy}\" width=\"{cw}\" height=\"{ch}\"/></clipPath>\
             <path d=\"{d}\" fill=\"none\" stroke=\"#{r:02x}{g:02x}{b:02x}\" stroke-width=\"{width}\"{dash} \
             stroke-linejoin=\"round\" clip-path=\"url(#spw-clip-{id})\"/>"
        ));
    }

    /// `svg` with the collected elements added before its end.
    fn finish(&self, svg: String) -> String {
        let el = self.elements.borrow();
        if el.is_empty() {
            return svg;
        }
        match svg.rfind("</svg>") {
            Some(end) => format!("{}{}\n{}", &svg[..end], el.join("\n"), &svg[end..]),
            None => svg,
        }
    }
}

/// Line style of the `k`-th of `n` solid-drawn series of a panel: width and
/// dash (on, off px). Curves that coincide stay visible: the earlier ones are
/// wider and the later ones dashed, so the one beneath shows in the gaps.
/// References (`dashed`) get their own dash and are drawn last, on top.
fn line_style(k: usize, n: usize, dashed: bool) -> (u32, Option<(u32, u32)>) {
    if dashed {
        return (LINE_WIDTH, Some((9, 6)));
    }
    let width = LINE_WIDTH + (n.saturating_sub(1 + k)).min(2) as u32;
    let dash = match k % 3 {
        0 => None,
        1 => Some((14, 6)),
        _ => Some((4, 4)),
    };
    (width, dash)
}

fn drawing_error(e: impl std::fmt::Display) -> crate::Error {
    crate::Error::Drawing(e.to_string())
}

fn save<D: Drawing>(item: &D, dir: &Path, stem: &str) -> Result<()> {
    ensure!(
        !stem.is_empty() && stem != "." && stem != ".." && !stem.contains(['/', '\\']),
        "invalid file stem {stem:?}: expected a plain file name without extension"
    );
    font::ensure_registered()?;
    let (w, h) = item.size();
    ensure!(
        (MIN_WIDTH..=MAX_SIDE).contains(&w) && (MIN_PANEL_HEIGHT..=2 * MAX_SIDE).contains(&h),
        "image size {w}x{h} px is out of range (width {MIN_WIDTH}..={MAX_SIDE}, height {MIN_PANEL_HEIGHT}..={})",
        2 * MAX_SIDE
    );

    let mut rgb = vec![255u8; w as usize * h as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(drawing_error)?;
        item.draw(&root, &SvgLines::default())?;
        root.present().map_err(drawing_error)?;
    }
    let png = encode_png(&rgb, w, h)?;

    let mut svg = String::new();
    let lines = SvgLines {
        on: true,
        ..SvgLines::default()
    };
    {
        let root = SVGBackend::with_string(&mut svg, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(drawing_error)?;
        item.draw(&root, &lines)?;
        root.present().map_err(drawing_error)?;
    }
    let svg = lines.finish(svg);

    atomic_write(&dir.join(format!("{stem}.png")), &png)?;
    atomic_write(&dir.join(format!("{stem}.svg")), svg.as_bytes())
}

fn encode_png(rgb: &[u8], w: u32, h: u32) -> Result<Vec<u8>> {
    let mut bytes = Vec::new();
    let mut encoder = png::Encoder::new(&mut bytes, w, h);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    let mut writer = encoder.write_header().context("encoding PNG")?;
    writer.write_image_data(rgb).context("encoding PNG")?;
    writer.finish().context("encoding PNG")?;
    Ok(bytes)
}

// ---------------------------------------------------------------- validation

fn validate_figure(fig: &Figure) -> Result<()> {
    ensure!(!fig.panels.is_empty(), "no panels");
    ensure!(
        (MIN_WIDTH..=MAX_SIDE).contains(&fig.width),
        "width {} px is out of range {MIN_WIDTH}..={MAX_SIDE}",
        fig.width
    );
    ensure!(
        (MIN_PANEL_HEIGHT..=MAX_SIDE).contains(&fig.panel_height),
        "panel_height {} px is out of range {MIN_PANEL_HEIGHT}..={MAX_SIDE}",
        fig.panel_height
    );
    let (_, h) = fig.size();
    ensure!(
        h <= 2 * MAX_SIDE,
        "{} panels of {} px make an image {h} px high (limit {})",
        fig.panels.len(),
        fig.panel_height,
        2 * MAX_SIDE
    );
    for (p, panel) in fig.panels.iter().enumerate() {
        for (s, series) in panel.series.iter().enumerate() {
            ensure!(
                series.x.len() == series.y.len(),
                "panel {} `{}`, series {} `{}`: x has {} values but y has {}",
                p + 1,
                panel.title,
                s + 1,
                series.label,
                series.x.len(),
                series.y.len()
            );
        }
    }
    Ok(())
}

fn validate_heatmap(h: &Heatmap) -> Result<()> {
    for (name, axis) in [("x", &h.x), ("y", &h.y)] {
        ensure!(!axis.is_empty(), "{name} has no values");
        if let Some(i) = axis.iter().position(|v| !v.is_finite()) {
            bail!("{name}[{i}] = {} is not finite", axis[i]);
        }
        if let Some(i) = axis.windows(2).position(|w| w[1] <= w[0]) {
            bail!(
                "{name} must be strictly increasing, but {name}[{}] = {} follows {name}[{i}] = {}",
                i + 1,
                axis[i + 1],
                axis[i]
            );
        }
    }
    let cells = h.x.len() * h.y.len();
    ensure!(
        h.values.len() == cells,
        "values has {} entries but x.len() * y.len() = {} * {} = {cells}",
        h.values.len(),
        h.x.len(),
        h.y.len()
    );
    Ok(())
}

// ---------------------------------------------------------------- axes

/// An axis: its drawn range and the tick values with their labels.
struct Axis {
    lo: f64,
    hi: f64,
    ticks: Vec<f64>,
    labels: Vec<String>,
}

impl Axis {
    /// Ticks at a 1-2-5 step, at most `max_ticks` of them, over `lo..hi`.
    fn new(lo: f64, hi: f64, max_ticks: u32) -> Self {
        let (ticks, step) = nice_ticks(lo, hi, max_ticks.max(2));
        let max_abs = lo.abs().max(hi.abs());
        let labels = ticks
            .iter()
            .map(|&v| format_tick(v, step, max_abs))
            .collect();
        Axis {
            lo,
            hi,
            ticks,
            labels,
        }
    }

    /// A log10 axis over `lo..hi` (exponents): ticks at the decades, and
    /// at 2 and 5 times them when fewer than three decades show; labels in
    /// the values' own units.
    fn log(lo: f64, hi: f64) -> Self {
        let decades = (hi.floor() - lo.ceil()) as i64;
        let mults: &[f64] = if decades < 3 {
            &[1.0, 2.0, 5.0]
        } else {
            &[1.0]
        };
        let mut ticks = Vec::new();
        let mut labels = Vec::new();
        let first = lo.floor() as i64;
        for d in first..=hi.ceil() as i64 {
            for &m in mults {
                let v = m.log10() + d as f64;
                if v >= lo && v <= hi {
                    ticks.push(v);
                    let value = m * 10f64.powi(d as i32);
                    labels.push(if (-3..4).contains(&d) {
                        let decimals = (-d).max(0) as usize;
                        format!("{value:.decimals$}")
                    } else {
                        format!("{m}e{d}")
                    });
                }
            }
        }
        if ticks.len() < 2 {
            return Axis::new(lo, hi, 4);
        }
        Axis {
            lo,
            hi,
            ticks,
            labels,
        }
    }

    fn coord(&self) -> TickedRange {
        TickedRange {
            lo: self.lo,
            hi: self.hi,
            ticks: self.ticks.clone(),
        }
    }

    /// The label plotters asks for at tick value `v`.
    fn label(&self, v: f64) -> String {
        self.ticks
            .iter()
            .position(|&t| t == v)
            .map(|i| self.labels[i].clone())
            .unwrap_or_else(|| format!("{v}"))
    }

    fn widest_label(&self) -> u32 {
        self.labels
            .iter()
            .map(|l| text_size(l, TICK_SIZE).0)
            .max()
            .unwrap_or(0)
    }
}

/// A linear coordinate whose grid lines and labels sit exactly at the
/// given ticks (plotters' own choice ignores the label formatting).
#[derive(Clone)]
struct TickedRange {
    lo: f64,
    hi: f64,
    ticks: Vec<f64>,
}

impl Ranged for TickedRange {
    type FormatOption = DefaultFormatting;
    type ValueType = f64;

    fn map(&self, v: &f64, (p0, p1): (i32, i32)) -> i32 {
        let t = (v - self.lo) / (self.hi - self.lo);
        let span = f64::from(p1 - p0);
        // Clamped so a far-off value cannot overflow the pixel type.
        p0 + (span * t.clamp(-10.0, 11.0) + 1e-3).floor() as i32
    }

    fn key_points<H: KeyPointHint>(&self, hint: H) -> Vec<f64> {
        if hint.weight().allow_light_points() {
            Vec::new()
        } else {
            self.ticks.clone()
        }
    }

    fn range(&self) -> std::ops::Range<f64> {
        self.lo..self.hi
    }
}

/// The range of the finite `values`, or `None` when there are none.
fn finite_range(values: impl IntoIterator<Item = f64>) -> Option<(f64, f64)> {
    values
        .into_iter()
        .filter(|v| v.is_finite())
        .fold(None, |acc, v| match acc {
            None => Some((v, v)),
            Some((lo, hi)) => Some((lo.min(v), hi.max(v))),
        })
}

/// `range` widened by `margin` of its span on each side; a zero span (a
/// constant) is widened to 10 % of its magnitude (or ±1 around zero), no data
/// to 0..1.
fn padded(range: Option<(f64, f64)>, margin: f64) -> Result<(f64, f64)> {
    let (lo, hi) = match range {
        None => return Ok((0.0, 1.0)),
        Some(r) => r,
    };
    let span = hi - lo;
    let (lo, hi) = if span <= lo.abs().max(hi.abs()) * 1e-12 {
        let mid = 0.5 * (lo + hi);
        let half = if mid == 0.0 { 1.0 } else { 0.1 * mid.abs() };
        (mid - half, mid + half)
    } else {
        (lo - margin * span, hi + margin * span)
    };
    ensure!(
        lo.is_finite() && hi.is_finite() && (hi - lo).is_finite(),
        "values span {lo:e}..{hi:e}, too wide to plot"
    );
    Ok((lo, hi))
}

/// Tick values `k * step` inside `lo..=hi`, with `step` the smallest of
/// 1, 2, 5 x 10^n giving at most `max_ticks` ticks.
fn nice_ticks(lo: f64, hi: f64, max_ticks: u32) -> (Vec<f64>, f64) {
    let span = hi - lo;
    let raw = span / max_ticks as f64;
    if !(raw.is_finite() && raw > 0.0) {
        return (vec![lo, hi], span);
    }
    let magnitude = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * magnitude)
        .find(|&s| span / s <= max_ticks as f64)
        .unwrap_or(10.0 * magnitude);
    let first = (lo / step - 1e-9).ceil();
    let last = (hi / step + 1e-9).floor();
    if !(first.is_finite() && last.is_finite()) || last - first > 4.0 * max_ticks as f64 {
        return (vec![lo, hi], span);
    }
    let ticks = (0..=(last - first) as i64)
        .map(|k| (first + k as f64) * step)
        .collect();
    (ticks, step)
}

/// Fixed notation with as many decimals as the step needs; scientific for
/// very large or very small magnitudes.
fn format_tick(v: f64, step: f64, max_abs: f64) -> String {
    // No "-0.0" from a tick computed as a tiny negative.
    let v = if v.abs() < step * 1e-6 { 0.0 } else { v };
    if (1e-3..1e6).contains(&max_abs) && step >= 1e-4 {
        let decimals = (-step.log10() - 1e-9).ceil().max(0.0) as usize;
        format!("{v:.decimals$}")
    } else if v == 0.0 {
        "0".into()
    } else {
        let digits = (max_abs.log10().floor() - step.log10().floor()).clamp(0.0, 8.0) as usize;
        format!("{v:.digits$e}")
    }
}

fn font_desc(size: f64) -> FontDesc<'static> {
    FontDesc::new(FontFamily::Name(FAMILY), size, FontStyle::Normal)
}

fn style(size: f64) -> TextStyle<'static> {
    TextStyle::from(font_desc(size)).color(&TEXT)
}

/// Laid-out size of `text` (px); a rough estimate if layout fails.
fn text_size(text: &str, size: f64) -> (u32, u32) {
    font_desc(size).box_size(text).unwrap_or((
        (0.6 * size) as u32 * text.chars().count() as u32,
        size as u32,
    ))
}

/// `text`, shortened with an ellipsis at its end if needed to fit `max_width` px.
fn fit_text(text: &str, size: f64, max_width: u32) -> String {
    shorten(text, size, max_width, |chars, n| {
        format!("{}…", chars[..n].iter().collect::<String>())
    })
}

/// `text`, shortened with an ellipsis in its middle if needed to fit
/// `max_width` px: names of a series often differ only at their end
/// ("payload case 3", "payload case 4").
fn fit_text_middle(text: &str, size: f64, max_width: u32) -> String {
    shorten(text, size, max_width, |chars, n| {
        let tail = n / 2;
        let head = n - tail;
        format!(
            "{}…{}",
            chars[..head].iter().collect::<String>(),
            chars[chars.len() - tail..].iter().collect::<String>()
        )
    })
}

/// `text` broken into at most `max_lines` lines of at most `max_width` px,
/// at spaces (a comma stays with the word before it); a word too long for a
/// line, or what does not fit in the last line, is shortened in its middle.
fn wrap_text(text: &str, size: f64, max_width: u32, max_lines: usize) -> Vec<String> {
    let fits = |t: &str| text_size(t, size).0 <= max_width;
    let words: Vec<&str> = text.split(' ').filter(|w| !w.is_empty()).collect();
    let mut lines: Vec<String> = Vec::new();
    let mut k = 0;
    while k < words.len() {
        if lines.len() + 1 == max_lines.max(1) {
            // The last line allowed: the rest of the words, shortened.
            lines.push(fit_text_middle(&words[k..].join(" "), size, max_width));
            break;
        }
        let mut line = words[k].to_string();
        k += 1;
        while k < words.len() && fits(&format!("{line} {}", words[k])) {
            line = format!("{line} {}", words[k]);
            k += 1;
        }
        lines.push(fit_text_middle(&line, size, max_width));
    }
    if lines.is_empty() {
        lines.push(String::new());
    }
    lines
}

/// The longest `cut(chars, n)` (keeping `n` of the characters) that fits.
fn shorten(
    text: &str,
    size: f64,
    max_width: u32,
    cut: impl Fn(&[char], usize) -> String,
) -> String {
    if text_size(text, size).0 <= max_width {
        return text.to_string();
    }
    let chars: Vec<char> = text.chars().collect();
    (0..chars.len())
        .rev()
        .map(|n| cut(&chars, n))
        .find(|t| text_size(t, size).0 <= max_width)
        .unwrap_or_default()
}

fn draw_title<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    title: &str,
    size: f64,
) -> Result<()> {
    if title.is_empty() {
        return Ok(());
    }
    let (w, h) = area.dim_in_pixel();
    let text = fit_text(title, size, w.saturating_sub(20));
    area.draw(&Text::new(
        text,
        (w as i32 / 2, h as i32 / 2),
        style(size).pos(Pos::new(HPos::Center, VPos::Center)),
    ))
    .map_err(drawing_error)
}

/// Margins and label-area sizes of one set of axes.
struct Frame {
    top: u32,
    left: u32,
    right: u32,
    bottom: u32,
    y_area: u32,
    /// Height under the plot for tick labels and the axis label.
    x_area: u32,
}

impl Frame {
    /// Room for `x` and `y` tick labels and the axis labels around a plot
    /// in an area `width` px wide.
    fn around(x: &Axis, y: &Axis) -> Self {
        // The last x tick label is centred on the right end of the axis.
        let last_x = x.labels.last().map_or(0, |l| text_size(l, TICK_SIZE).0);
        Frame {
            top: 8,
            left: 8,
            right: 25u32.max(last_x / 2 + 8),
            bottom: 10,
            y_area: TICK_LABEL_GAP + y.widest_label() + 14 + AXIS_LABEL_SIZE as u32,
            x_area: X_AXIS_AREA,
        }
    }

    /// Plotting-area size (px) inside an area of `w` x `h` px.
    fn plot_size(&self, (w, h): (u32, u32)) -> (u32, u32) {
        (
            w.saturating_sub(self.left + self.right + self.y_area)
                .max(1),
            h.saturating_sub(self.top + self.bottom + self.x_area)
                .max(1),
        )
    }

    fn chart<'a, DB: DrawingBackend>(
        &self,
        area: &'a DrawingArea<DB, Shift>,
    ) -> ChartBuilder<'a, 'a, DB> {
        let mut builder = ChartBuilder::on(area);
        builder
            .margin_top(self.top)
            .margin_left(self.left)
            .margin_right(self.right)
            .margin_bottom(self.bottom)
            .x_label_area_size(self.x_area)
            .y_label_area_size(self.y_area);
        builder
    }
}

type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<TickedRange, TickedRange>>;

/// Grid, axes, tick labels and axis labels, then a frame around the plot.
fn draw_mesh<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    x: &Axis,
    y: &Axis,
    x_label: &str,
    y_label: &str,
    (x_grid, y_grid): (bool, bool),
) -> Result<()> {
    let x_fmt = |v: &f64| x.label(*v);
    let y_fmt = |v: &f64| y.label(*v);
    let mut mesh = chart.configure_mesh();
    mesh.x_label_formatter(&x_fmt)
        .y_label_formatter(&y_fmt)
        .label_style(style(TICK_SIZE))
        .axis_desc_style(style(AXIS_LABEL_SIZE))
        .bold_line_style(GRID)
        .light_line_style(TRANSPARENT)
        .axis_style(FRAME)
        .set_all_tick_mark_size(TICK_MARK);
    if !x_label.is_empty() {
        mesh.x_desc(x_label);
    }
    if !y_label.is_empty() {
        mesh.y_desc(y_label);
    }
    if !x_grid {
        mesh.disable_x_mesh();
    }
    if !y_grid {
        mesh.disable_y_mesh();
    }
    mesh.draw().map_err(drawing_error)?;
    let plot = chart.plotting_area().strip_coord_spec();
    let (w, h) = plot.dim_in_pixel();
    plot.draw(&Rectangle::new(
        [(0, 0), (w as i32 - 1, h as i32 - 1)],
        FRAME.stroke_width(1),
    ))
    .map_err(drawing_error)
}

// ---------------------------------------------------------------- line panels

impl Drawing for Figure {
    fn size(&self) -> (u32, u32) {
        Figure::size(self)
    }

    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        svg: &SvgLines,
    ) -> Result<()> {
        let (head, body) = root.split_vertically(title_strip(&self.title));
        draw_title(&head, &self.title, FIGURE_TITLE_SIZE)?;
        let areas = body.split_evenly((self.panels.len(), 1));
        let context = |i: usize| format!("panel {} `{}`", i + 1, self.panels[i].title);
        let mut layouts = Vec::with_capacity(self.panels.len());
        for (i, (panel, area)) in self.panels.iter().zip(&areas).enumerate() {
            let (w, h) = area.dim_in_pixel();
            let body = (w, h.saturating_sub(panel_title_strip(&panel.title)));
            layouts.push(layout_panel(panel, body).with_context(|| context(i))?);
        }
        // Stacked panels usually share their x quantity: line the plots up.
        let y_area = layouts.iter().map(|l| l.frame.y_area).max().unwrap_or(0);
        let right = layouts.iter().map(|l| l.frame.right).max().unwrap_or(0);
        for l in &mut layouts {
            l.frame.y_area = y_area;
            l.frame.right = right;
        }
        for (i, ((panel, area), layout)) in self.panels.iter().zip(&areas).zip(&layouts).enumerate()
        {
            draw_panel(area, panel, layout, svg).with_context(|| context(i))?;
        }
        Ok(())
    }
}

/// The finite runs of a series: maximal stretches of consecutive samples
/// whose x and y are both finite.
fn finite_runs(s: &Series) -> Vec<Vec<(f64, f64)>> {
    let mut runs = Vec::new();
    let mut run = Vec::new();
    for (&x, &y) in s.x.iter().zip(&s.y) {
        if x.is_finite() && y.is_finite() {
            run.push((x, y));
        } else if !run.is_empty() {
            runs.push(std::mem::take(&mut run));
        }
    }
    if !run.is_empty() {
        runs.push(run);
    }
    runs
}

/// The samples of `run` that move the line to another pixel: dense
/// simulation output would otherwise repeat each pixel many times over
/// (the SVG in particular); the drawing is unchanged.
fn distinct_pixels(
    run: &[(f64, f64)],
    to_pixel: impl Fn(&(f64, f64)) -> (i32, i32),
) -> Vec<(f64, f64)> {
    let mut kept = Vec::with_capacity(run.len().min(4096));
    let mut last = None;
    for p in run {
        let px = Some(to_pixel(p));
        if px != last {
            kept.push(*p);
            last = px;
        }
    }
    kept
}

/// A legend entry: text, colour, dash.
struct Entry {
    text: String,
    colour: RGBColor,
    /// The line's dash (on, off px), `None` for solid.
    dash: Option<(u32, u32)>,
}

/// Pixel geometry of a legend box: entries fill its columns top to bottom.
#[derive(Debug, Clone, PartialEq)]
struct LegendBox {
    rows: usize,
    /// Width of each column: marker, gap and its widest text.
    columns: Vec<u32>,
    width: u32,
    height: u32,
    text_height: u32,
}

const LEGEND_INSET: u32 = 10;
const LEGEND_PAD: u32 = 8;
const LEGEND_ROW: u32 = 20;
const LEGEND_MARK: u32 = 30;
const LEGEND_COLUMN_GAP: u32 = 18;

impl LegendBox {
    /// The box for `entries` in (at most) `columns` columns.
    fn of(entries: &[Entry], columns: usize) -> Self {
        let n = entries.len().max(1);
        let rows = n.div_ceil(columns.clamp(1, n));
        let columns: Vec<u32> = entries
            .chunks(rows)
            .map(|col| {
                let text = col
                    .iter()
                    .map(|e| text_size(&e.text, LEGEND_SIZE).0)
                    .max()
                    .unwrap_or(0);
                LEGEND_MARK + 8 + text
            })
            .collect();
        let gaps = LEGEND_COLUMN_GAP * columns.len().saturating_sub(1) as u32;
        LegendBox {
            rows,
            width: 2 * LEGEND_PAD + columns.iter().sum::<u32>() + gaps,
            height: LEGEND_PAD + LEGEND_ROW * rows as u32 + LEGEND_PAD / 2,
            columns,
            text_height: text_size("Ag", LEGEND_SIZE).1,
        }
    }

    /// Share of a `pw` x `ph` plot the box takes, inset included.
    fn fraction(&self, (pw, ph): (u32, u32)) -> (f64, f64) {
        (
            f64::from(self.width + 2 * LEGEND_INSET) / f64::from(pw),
            f64::from(self.height + 2 * LEGEND_INSET) / f64::from(ph),
        )
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Corner {
    UpperRight,
    UpperLeft,
    LowerRight,
    LowerLeft,
}

/// An axis-aligned rectangle in plot fractions (0..1, y up).
#[derive(Debug, Clone, Copy)]
struct Rect {
    x0: f64,
    x1: f64,
    y0: f64,
    y1: f64,
}

impl Corner {
    const ALL: [Corner; 4] = [
        Corner::UpperRight,
        Corner::UpperLeft,
        Corner::LowerRight,
        Corner::LowerLeft,
    ];

    /// The region a legend of `fw` x `fh` (plot fractions, inset included)
    /// covers in this corner.
    fn region(self, fw: f64, fh: f64) -> Rect {
        let (x0, x1) = match self {
            Corner::UpperRight | Corner::LowerRight => (1.0 - fw, 1.0),
            _ => (0.0, fw),
        };
        let (y0, y1) = match self {
            Corner::UpperRight | Corner::UpperLeft => (1.0 - fh, 1.0),
            _ => (0.0, fh),
        };
        Rect { x0, x1, y0, y1 }
    }
}

/// Whether the segment `a`-`b` meets `r` (Liang-Barsky clipping).
fn segment_meets(a: (f64, f64), b: (f64, f64), r: &Rect) -> bool {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (p, q) in [
        (-dx, a.0 - r.x0),
        (dx, r.x1 - a.0),
        (-dy, a.1 - r.y0),
        (dy, r.y1 - a.1),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return false;
            }
        } else {
            let t = q / p;
            if p < 0.0 {
                t0 = t0.max(t);
            } else {
                t1 = t1.min(t);
            }
            if t0 > t1 {
                return false;
            }
        }
    }
    true
}

/// How many samples and segments of `runs` (in plot fractions) lie in `r`.
fn hits(runs: &[Vec<(f64, f64)>], r: &Rect) -> usize {
    runs.iter()
        .map(|run| match run.as_slice() {
            [p] => usize::from(segment_meets(*p, *p, r)),
            _ => run
                .windows(2)
                .filter(|w| segment_meets(w[0], w[1], r))
                .count(),
        })
        .sum()
}

/// Largest share of the plot height a legend may claim as headroom.
const MAX_HEADROOM: f64 = 0.4;

/// Where a legend goes and the y range that makes room for it.
struct LegendPlace {
    legend: LegendBox,
    corner: Corner,
    y_top: f64,
}

/// Places the legend without hiding data: a single column in the corner
/// that covers no data if there is one; otherwise the fewest columns that
/// fit as headroom above the data (the top of the y range is raised so the
/// upper part of the plot is free); failing that (a legend too tall even in
/// columns), a single column in the corner covering the least data, on its
/// translucent background.
fn place_legend(
    entries: &[Entry],
    runs: &[Vec<(f64, f64)>],
    (x_lo, x_hi): (f64, f64),
    (y_lo, y_hi): (f64, f64),
    plot: (u32, u32),
) -> LegendPlace {
    let normalised: Vec<Vec<(f64, f64)>> = runs
        .iter()
        .map(|run| {
            run.iter()
                .map(|&(x, y)| ((x - x_lo) / (x_hi - x_lo), (y - y_lo) / (y_hi - y_lo)))
                .collect()
        })
        .collect();
    let single = LegendBox::of(entries, 1);
    let (fw, fh) = single.fraction(plot);
    let counts = Corner::ALL.map(|c| hits(&normalised, &c.region(fw, fh)));
    let (best, &fewest) = counts
        .iter()
        .enumerate()
        .min_by_key(|&(_, n)| *n)
        .expect("four corners");
    if fewest == 0 {
        return LegendPlace {
            legend: single,
            corner: Corner::ALL[best],
            y_top: y_hi,
        };
    }
    for columns in 1..=entries.len() {
        let legend = LegendBox::of(entries, columns);
        let (fw, fh) = legend.fraction(plot);
        if fw <= 1.0 && fh <= MAX_HEADROOM {
            return LegendPlace {
                legend,
                corner: Corner::UpperRight,
                y_top: y_lo + (y_hi - y_lo) / (1.0 - fh),
            };
        }
    }
    LegendPlace {
        legend: single,
        corner: Corner::ALL[best],
        y_top: y_hi,
    }
}

fn draw_legend<DB: DrawingBackend>(
    plot: &DrawingArea<DB, Shift>,
    entries: &[Entry],
    legend: &LegendBox,
    corner: Corner,
) -> Result<()> {
    let (pw, ph) = plot.dim_in_pixel();
    let x0 = match corner {
        Corner::UpperRight | Corner::LowerRight => pw as i32 - (LEGEND_INSET + legend.width) as i32,
        _ => LEGEND_INSET as i32,
    };
    let y0 = match corner {
        Corner::UpperRight | Corner::UpperLeft => LEGEND_INSET as i32,
        _ => ph as i32 - (LEGEND_INSET + legend.height) as i32,
    };
    let (w, h) = (legend.width as i32, legend.height as i32);
    plot.draw(&Rectangle::new(
        [(x0, y0), (x0 + w, y0 + h)],
        WHITE.mix(0.85).filled(),
    ))
    .map_err(drawing_error)?;
    plot.draw(&Rectangle::new(
        [(x0, y0), (x0 + w, y0 + h)],
        RGBColor(170, 170, 170).stroke_width(1),
    ))
    .map_err(drawing_error)?;
    for (i, e) in entries.iter().enumerate() {
        let (column, row) = (i / legend.rows, i % legend.rows);
        let cy = y0 + (LEGEND_PAD + LEGEND_ROW * row as u32 + LEGEND_ROW / 2) as i32;
        let left: u32 =
            legend.columns[..column].iter().sum::<u32>() + LEGEND_COLUMN_GAP * column as u32;
        let mx = x0 + (LEGEND_PAD + left) as i32;
        let line = e.colour.stroke_width(LINE_WIDTH + 1);
        let mut pieces = Vec::new();
        match e.dash {
            None => pieces.push((0, LEGEND_MARK as i32)),
            Some((on, off)) => {
                let mut a = 0;
                while a < LEGEND_MARK as i32 {
                    pieces.push((a, (a + on as i32).min(LEGEND_MARK as i32)));
                    a += (on + off) as i32;
                }
            }
        }
        for (a, b) in pieces {
            plot.draw(&PathElement::new(vec![(mx + a, cy), (mx + b, cy)], line))
                .map_err(drawing_error)?;
        }
        // plotters centres text on its layout box, which sits a little high
        // for ab_glyph: nudge down by a fifth of the text height.
        let ty = cy + legend.text_height as i32 / 5;
        plot.draw(&Text::new(
            e.text.clone(),
            (mx + LEGEND_MARK as i32 + 8, ty),
            style(LEGEND_SIZE).pos(Pos::new(HPos::Left, VPos::Center)),
        ))
        .map_err(drawing_error)?;
    }
    Ok(())
}

/// Height of the strip holding a panel title.
fn panel_title_strip(title: &str) -> u32 {
    if title.is_empty() { 6 } else { 30 }
}

/// Everything about a panel that is decided before drawing.
struct PanelLayout {
    runs: Vec<Vec<Vec<(f64, f64)>>>,
    entries: Vec<Entry>,
    legend: LegendBox,
    corner: Corner,
    x: Axis,
    y: Axis,
    frame: Frame,
}

/// Axes and legend of `panel` drawn in a body (below its title) of `bw` x `bh` px.
fn layout_panel(panel: &Panel, (bw, bh): (u32, u32)) -> Result<PanelLayout> {
    // A log axis draws log10 of the values (a value <= 0 breaks the line);
    // a zoom keeps only the samples inside its x range.
    let shown = |s: &Series| -> Series {
        let keep = |x: f64| panel.x_range.is_none_or(|(a, b)| (a..=b).contains(&x));
        let (x, y) =
            s.x.iter()
                .zip(&s.y)
                .filter(|(x, _)| keep(**x))
                .map(|(&x, &y)| {
                    let log = |on: bool, v: f64| {
                        if !on {
                            v
                        } else if v > 0.0 {
                            v.log10()
                        } else {
                            f64::NAN
                        }
                    };
                    (log(panel.log_x, x), log(panel.log_y, y))
                })
                .unzip();
        Series { x, y, ..s.clone() }
    };
    let runs: Vec<Vec<Vec<(f64, f64)>>> = panel
        .series
        .iter()
        .map(|s| finite_runs(&shown(s)))
        .collect();
    let points = || runs.iter().flatten().flatten();
    let x_range = match panel.x_range {
        Some((a, b)) if panel.log_x && a > 0.0 && b.is_finite() && b > a => (a.log10(), b.log10()),
        Some((a, b)) if !panel.log_x && a.is_finite() && b.is_finite() && b > a => (a, b),
        // A log axis (scattered costs) keeps its end points off the frame.
        _ => padded(
            finite_range(points().map(|p| p.0)),
            if panel.log_x { 0.05 } else { 0.0 },
        )?,
    };
    let (y_lo, y_hi) = padded(finite_range(points().map(|p| p.1)), 0.05)?;
    let y_ticks_for = |h: u32| (h / 45).clamp(3, 12);

    let max_text = (bw / 2).max(60);
    let solid = panel.series.iter().filter(|s| !s.dashed).count();
    let rank = |i: usize| panel.series[..i].iter().filter(|s| !s.dashed).count();
    let entries: Vec<Entry> = panel
        .series
        .iter()
        .zip(&runs)
        .enumerate()
        .filter(|(_, (s, _))| !s.label.is_empty())
        .map(|(i, (s, r))| {
            let text = if r.is_empty() {
                format!("{} (no data)", s.label)
            } else {
                s.label.clone()
            };
            Entry {
                text: fit_text_middle(&text, LEGEND_SIZE, max_text),
                colour: PALETTE[i % PALETTE.len()],
                dash: line_style(rank(i), solid, s.dashed).1,
            }
        })
        .collect();

    // The frame depends on the tick labels, which depend on the y range,
    // which the legend headroom may change: settle it with a first guess.
    let x = if panel.log_x {
        Axis::log(x_range.0, x_range.1)
    } else {
        Axis::new(x_range.0, x_range.1, bw / 110)
    };
    let y_axis = |lo: f64, hi: f64, n: u32| {
        if panel.log_y {
            Axis::log(lo, hi)
        } else {
            Axis::new(lo, hi, n)
        }
    };
    let guess = Frame::around(&x, &y_axis(y_lo, y_hi, y_ticks_for(bh)));
    let plot_size = guess.plot_size((bw, bh));
    let place = place_legend(&entries, &runs.concat(), x_range, (y_lo, y_hi), plot_size);
    let y = y_axis(y_lo, place.y_top, y_ticks_for(plot_size.1));
    let frame = Frame::around(&x, &y);
    Ok(PanelLayout {
        runs,
        entries,
        legend: place.legend,
        corner: place.corner,
        x,
        y,
        frame,
    })
}

fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    panel: &Panel,
    layout: &PanelLayout,
    svg: &SvgLines,
) -> Result<()> {
    let (head, body) = area.split_vertically(panel_title_strip(&panel.title));
    draw_title(&head, &panel.title, PANEL_TITLE_SIZE)?;
    let PanelLayout {
        runs, x, y, frame, ..
    } = layout;

    let mut chart = frame
        .chart(&body)
        .build_cartesian_2d(x.coord(), y.coord())
        .map_err(drawing_error)?;
    draw_mesh(
        &mut chart,
        x,
        y,
        &panel.x_label,
        &panel.y_label,
        (true, true),
    )?;

    // Sub-pixel mapping for the SVG: the plot's corners in backend pixels.
    let frame = PixelFrame {
        low: chart.backend_coord(&(x.lo, y.lo)),
        high: chart.backend_coord(&(x.hi, y.hi)),
        x: (x.lo, x.hi),
        y: (y.lo, y.hi),
    };
    let to_px = |p: &(f64, f64)| frame.to_px(p);
    let clip = frame.clip();
    let solid = panel.series.iter().filter(|s| !s.dashed).count();
    // Solid-drawn series first, in order; references on top.
    let mut order: Vec<(usize, usize)> = Vec::new();
    let mut k = 0;
    for (i, s) in panel.series.iter().enumerate() {
        if !s.dashed {
            order.push((i, k));
            k += 1;
        }
    }
    order.extend(
        panel
            .series
            .iter()
            .enumerate()
            .filter(|(_, s)| s.dashed)
            .map(|(i, _)| (i, 0)),
    );
    for (i, k) in order {
        let s = &panel.series[i];
        let colour = PALETTE[i % PALETTE.len()];
        let (width, dash) = line_style(k, solid, s.dashed);
        let line = colour.stroke_width(width);
        for run in &runs[i] {
            if panel.markers && !s.dashed {
                chart
                    .draw_series(run.iter().map(|p| Circle::new(*p, 4, colour.filled())))
                    .map_err(drawing_error)?;
            }
            let run = distinct_pixels(run, |p| chart.backend_coord(p));
            if run.len() == 1 {
                chart
                    .draw_series(std::iter::once(Circle::new(run[0], 3, colour.filled())))
                    .map_err(drawing_error)?;
            } else if svg.on {
                let pts: Vec<(f64, f64)> = run.iter().map(to_px).collect();
                svg.push(&pts, colour, f64::from(width), dash, clip);
            } else if let Some((on, off)) = dash {
                chart
                    .draw_series(DashedLineSeries::new(run.iter().copied(), on, off, line))
                    .map_err(drawing_error)?;
            } else {
                chart
                    .draw_series(LineSeries::new(run.iter().copied(), line))
                    .map_err(drawing_error)?;
            }
        }
    }
    for m in &panel.marks {
        if !(m.x.is_finite() && m.x >= x.lo && m.x <= x.hi) {
            continue;
        }
        let mark = RGBColor(176, 0, 32);
        chart
            .draw_series(DashedLineSeries::new(
                [(m.x, y.lo), (m.x, y.hi)],
                6,
                4,
                mark.stroke_width(2),
            ))
            .map_err(drawing_error)?;
        let (mx, my) = chart.backend_coord(&(m.x, y.hi));
        chart
            .plotting_area()
            .strip_coord_spec()
            .draw(&Text::new(
                m.label.clone(),
                (mx - clip.0 - 6, my - clip.1 + 4),
                style(TICK_SIZE)
                    .color(&mark)
                    .pos(Pos::new(HPos::Right, VPos::Top)),
            ))
            .map_err(drawing_error)?;
    }

    let plot = chart.plotting_area().strip_coord_spec();
    if runs.iter().all(|r| r.is_empty()) {
        let (w, h) = plot.dim_in_pixel();
        plot.draw(&Text::new(
            "no data",
            (w as i32 / 2, h as i32 / 2),
            style(AXIS_LABEL_SIZE)
                .color(&FRAME)
                .pos(Pos::new(HPos::Center, VPos::Center)),
        ))
        .map_err(drawing_error)?;
    }
    if !layout.entries.is_empty() {
        draw_legend(&plot, &layout.entries, &layout.legend, layout.corner)?;
    }
    Ok(())
}

// ---------------------------------------------------------------- heat map

/// Viridis (matplotlib), sampled at eleven points and interpolated linearly.
const VIRIDIS: [(u8, u8, u8); 11] = [
    (68, 1, 84),
    (72, 36, 117),
    (65, 68, 135),
    (53, 95, 141),
    (42, 120, 142),
    (33, 145, 140),
    (34, 168, 132),
    (68, 191, 112),
    (122, 209, 81),
    (189, 223, 38),
    (253, 231, 37),
];

/// Viridis at `t` in 0..=1 (clamped).
fn viridis(t: f64) -> RGBColor {
    let s = t.clamp(0.0, 1.0) * (VIRIDIS.len() - 1) as f64;
    let i = (s.floor() as usize).min(VIRIDIS.len() - 2);
    let f = s - i as f64;
    let (a, b) = (VIRIDIS[i], VIRIDIS[i + 1]);
    let mix = |p: u8, q: u8| (f64::from(p) + f * (f64::from(q) - f64::from(p))).round() as u8;
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// Cell edges around strictly increasing centres: half-way between
/// neighbours, half a spacing beyond the ends (±0.5 for a single centre).
fn cell_edges(centres: &[f64]) -> Vec<f64> {
    if centres.len() == 1 {
        let c = centres[0];
        let half = if c == 0.0 { 0.5 } else { 0.05 * c.abs() };
        return vec![c - half, c + half];
    }
    let n = centres.len();
    let mut edges = Vec::with_capacity(n + 1);
    edges.push(centres[0] - 0.5 * (centres[1] - centres[0]));
    edges.extend(centres.windows(2).map(|w| 0.5 * (w[0] + w[1])));
    edges.push(centres[n - 1] + 0.5 * (centres[n - 1] - centres[n - 2]));
    edges
}

/// Width of the colour bar strip right of a heat map, for its tick labels.
fn colour_bar_width(bar: &Axis) -> u32 {
    20 + 28 + TICK_LABEL_GAP + bar.widest_label() + 16 + AXIS_LABEL_SIZE as u32 + 12
}

impl Drawing for Heatmap {
    fn size(&self) -> (u32, u32) {
        Heatmap::SIZE
    }

    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        svg: &SvgLines,
    ) -> Result<()> {
        let (head, body) = root.split_vertically(title_strip(&self.title));
        draw_title(&head, &self.title, FIGURE_TITLE_SIZE)?;

        // A log colour scale colours by log10 of the value, when every value is positive.
        let log = self.log_colour && self.values.iter().all(|v| !v.is_finite() || *v > 0.0);
        let shade = |v: f64| if log { v.log10() } else { v };
        let (v_lo, v_hi) = padded(finite_range(self.values.iter().map(|&v| shade(v))), 0.0)?;
        let (_, bh) = body.dim_in_pixel();
        let bar = if log {
            Axis::log(v_lo, v_hi)
        } else {
            Axis::new(v_lo, v_hi, ((bh - X_AXIS_AREA) / 50).clamp(3, 12))
        };
        let (main, side) = body.split_horizontally(body.dim_in_pixel().0 - colour_bar_width(&bar));

        let xe = cell_edges(&self.x);
        let ye = cell_edges(&self.y);
        let (mw, mh) = main.dim_in_pixel();
        // Ticks on the cell centres when the cells are labelled.
        let on_cells = |centres: &[f64], labels: &[String], edges: &[f64], n: u32| {
            if labels.len() == centres.len() {
                Axis {
                    lo: edges[0],
                    hi: edges[edges.len() - 1],
                    ticks: centres.to_vec(),
                    labels: labels.to_vec(),
                }
            } else {
                Axis::new(edges[0], edges[edges.len() - 1], n)
            }
        };
        let x = on_cells(&self.x, &self.x_ticks, &xe, mw / 110);
        let y = on_cells(&self.y, &self.y_ticks, &ye, (mh / 50).clamp(3, 12));
        let frame = Frame {
            right: 10,
            ..Frame::around(&x, &y)
        };
        let mut chart = frame
            .chart(&main)
            .build_cartesian_2d(x.coord(), y.coord())
            .map_err(drawing_error)?;
        let colour = |v: f64| {
            if v.is_finite() {
                viridis((shade(v) - v_lo) / (v_hi - v_lo))
            } else {
                NO_VALUE
            }
        };
        let nx = self.x.len();
        chart
            .draw_series(self.values.iter().enumerate().map(|(k, &v)| {
                let (i, j) = (k % nx, k / nx);
                Rectangle::new([(xe[i], ye[j]), (xe[i + 1], ye[j + 1])], colour(v).filled())
            }))
            .map_err(drawing_error)?;
        // The cells cover the grid, so the mesh goes on top, without grid lines.
        draw_mesh(
            &mut chart,
            &x,
            &y,
            &self.x_label,
            &self.y_label,
            (false, false),
        )?;

        // Paths over the cells: a white halo under each line keeps it visible
        // on every colour of the map.
        if !self.paths.is_empty() {
            let frame = PixelFrame {
                low: chart.backend_coord(&(x.lo, y.lo)),
                high: chart.backend_coord(&(x.hi, y.hi)),
                x: (x.lo, x.hi),
                y: (y.lo, y.hi),
            };
            let to_px = |p: &(f64, f64)| frame.to_px(p);
            let clip = frame.clip();
            let mut entries = Vec::new();
            for (k, (label, points)) in self.paths.iter().enumerate() {
                let colour = PATH_COLOURS[k % PATH_COLOURS.len()];
                let series = Series::new(
                    label.clone(),
                    points.iter().map(|p| p.0).collect(),
                    points.iter().map(|p| p.1).collect(),
                );
                for run in finite_runs(&series) {
                    for (c, w) in [(WHITE, LINE_WIDTH + 4), (colour, LINE_WIDTH + 1)] {
                        if svg.on {
                            let pts: Vec<(f64, f64)> = run.iter().map(to_px).collect();
                            svg.push(&pts, c, f64::from(w), None, clip);
                        } else {
                            chart
                                .draw_series(LineSeries::new(
                                    run.iter().copied(),
                                    c.stroke_width(w),
                                ))
                                .map_err(drawing_error)?;
                        }
                    }
                }
                entries.push(Entry {
                    text: label.clone(),
                    colour,
                    dash: None,
                });
            }
            let plot = chart.plotting_area().strip_coord_spec();
            draw_legend(
                &plot,
                &entries,
                &LegendBox::of(&entries, 1),
                Corner::UpperLeft,
            )?;
        }

        let no_ticks = Axis {
            lo: 0.0,
            hi: 1.0,
            ticks: Vec::new(),
            labels: Vec::new(),
        };
        let mut bar_chart = ChartBuilder::on(&side)
            .margin_top(frame.top)
            .margin_bottom(frame.bottom)
            .margin_left(20)
            .margin_right(12)
            .x_label_area_size(X_AXIS_AREA)
            .right_y_label_area_size(
                TICK_LABEL_GAP + bar.widest_label() + 16 + AXIS_LABEL_SIZE as u32,
            )
            .build_cartesian_2d(no_ticks.coord(), bar.coord())
            .map_err(drawing_error)?;
        let steps = 256;
        bar_chart
            .draw_series((0..steps).map(|k| {
                let t0 = k as f64 / steps as f64;
                let t1 = (k + 1) as f64 / steps as f64;
                let at = |t: f64| v_lo + t * (v_hi - v_lo);
                Rectangle::new(
                    [(0.0, at(t0)), (1.0, at(t1))],
                    viridis(0.5 * (t0 + t1)).filled(),
                )
            }))
            .map_err(drawing_error)?;
        let bar_label = if log {
            format!("{}, log scale", self.value_label)
        } else {
            self.value_label.clone()
        };
        draw_mesh(
            &mut bar_chart,
            &no_ticks,
            &bar,
            "",
            &bar_label,
            (false, false),
        )?;

        if self.values.iter().any(|v| !v.is_finite()) {
            let (sw, sh) = side.dim_in_pixel();
            let swatch_y = sh as i32 - (X_AXIS_AREA / 2) as i32;
            side.draw(&Rectangle::new(
                [(20, swatch_y - 7), (34, swatch_y + 7)],
                NO_VALUE.filled(),
            ))
            .map_err(drawing_error)?;
            side.draw(&Text::new(
                fit_text("no value", TICK_SIZE, sw.saturating_sub(44)),
                (40, swatch_y + 2),
                style(TICK_SIZE).pos(Pos::new(HPos::Left, VPos::Center)),
            ))
            .map_err(drawing_error)?;
        }
        Ok(())
    }
}

// ---------------------------------------------------------------- box plots

/// The five percentiles a box shows and the samples beyond its whiskers.
struct BoxStats {
    p5: f64,
    p25: f64,
    p50: f64,
    p75: f64,
    p95: f64,
    outside: Vec<f64>,
}

impl BoxStats {
    /// `None` when there are no finite values.
    fn of(values: &[f64]) -> Option<Self> {
        let mut v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
        if v.is_empty() {
            return None;
        }
        v.sort_by(f64::total_cmp);
        let (p5, p95) = (percentile(&v, 5.0), percentile(&v, 95.0));
        Some(BoxStats {
            p5,
            p25: percentile(&v, 25.0),
            p50: percentile(&v, 50.0),
            p75: percentile(&v, 75.0),
            p95,
            outside: v.iter().copied().filter(|&x| x < p5 || x > p95).collect(),
        })
    }
}

impl Drawing for Distributions {
    fn size(&self) -> (u32, u32) {
        Distributions::size(self)
    }

    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        _svg: &SvgLines,
    ) -> Result<()> {
        let (head, body) = root.split_vertically(title_strip(&self.title));
        draw_title(&head, &self.title, FIGURE_TITLE_SIZE)?;

        let stats: Vec<Option<BoxStats>> =
            self.groups.iter().map(|(_, v)| BoxStats::of(v)).collect();
        // A log axis draws log10 of the values (boxes are percentiles, which
        // a monotone map keeps).
        let log = self.log_scale();
        let at = |v: f64| if log { v.log10() } else { v };
        let all = self
            .groups
            .iter()
            .flat_map(|(_, v)| v.iter().map(|&x| at(x)));
        let (y_lo, y_hi) = padded(finite_range(all), 0.05)?;
        let (rows, per_row) = self.rows();
        let labels = self.label_lines();
        let x_area = self.x_area();
        let y_label = if log {
            format!("{} (log scale)", self.y_label)
        } else {
            self.y_label.clone()
        };
        let y = if log {
            Axis::log(y_lo, y_hi)
        } else {
            Axis::new(y_lo, y_hi, (Self::ROW_PLOT / 45).clamp(3, 12))
        };
        let n = self.groups.len();
        for (row, area) in body.split_evenly((rows, 1)).iter().enumerate() {
            let first = row * per_row;
            let last = n.min(first + per_row);
            // Every row spans `per_row` slots, so boxes line up across rows.
            let x = Axis {
                lo: -0.5,
                hi: per_row as f64 - 0.5,
                ticks: (0..last - first).map(|i| i as f64).collect(),
                labels: vec![String::new(); last - first],
            };
            let frame = Frame {
                right: 20,
                x_area,
                ..Frame::around(&x, &y)
            };
            let mut chart = frame
                .chart(area)
                .build_cartesian_2d(x.coord(), y.coord())
                .map_err(drawing_error)?;
            let caption = if row + 1 == rows {
                "box: 25-75 %, bar: median, whiskers: 5-95 %, dots: beyond"
            } else {
                ""
            };
            draw_mesh(&mut chart, &x, &y, caption, &y_label, (false, true))?;
            // The labels, line by line under each box (plotters draws one line).
            for (slot, lines) in labels[first..last].iter().enumerate() {
                let (px, py) = chart.backend_coord(&(slot as f64, y.lo));
                for (l, line) in lines.iter().enumerate() {
                    root.draw(&Text::new(
                        line.clone(),
                        (px, py + (TICK_LABEL_GAP + 2 + l as u32 * LABEL_LINE) as i32),
                        style(TICK_SIZE).pos(Pos::new(HPos::Center, VPos::Top)),
                    ))
                    .map_err(drawing_error)?;
                }
            }

            for (slot, i) in (first..last).enumerate() {
                let Some(s) = &stats[i] else { continue };
                let c = slot as f64;
                let colour = PALETTE[i % PALETTE.len()];
                let edge = colour.stroke_width(2);
                let (half, cap) = (0.25, 0.12);
                let (p5, p25, p50, p75, p95) =
                    (at(s.p5), at(s.p25), at(s.p50), at(s.p75), at(s.p95));
                chart
                    .draw_series([
                        Rectangle::new(
                            [(c - half, p25), (c + half, p75)],
                            colour.mix(0.3).filled(),
                        ),
                        Rectangle::new([(c - half, p25), (c + half, p75)], edge),
                    ])
                    .map_err(drawing_error)?;
                chart
                    .draw_series(
                        [
                            vec![(c, p75), (c, p95)],
                            vec![(c, p25), (c, p5)],
                            vec![(c - cap, p95), (c + cap, p95)],
                            vec![(c - cap, p5), (c + cap, p5)],
                        ]
                        .into_iter()
                        .map(|p| PathElement::new(p, edge)),
                    )
                    .map_err(drawing_error)?;
                chart
                    .draw_series(std::iter::once(PathElement::new(
                        vec![(c - half, p50), (c + half, p50)],
                        BLACK.stroke_width(3),
                    )))
                    .map_err(drawing_error)?;
                chart
                    .draw_series(
                        s.outside
                            .iter()
                            .map(|&v| Circle::new((c, at(v)), 3, colour.stroke_width(1))),
                    )
                    .map_err(drawing_error)?;
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_use_a_1_2_5_step_inside_the_range() {
        let (t, step) = nice_ticks(-0.55, 0.55, 5);
        assert_eq!(step, 0.5);
        assert_eq!(t, vec![-0.5, 0.0, 0.5]);
        let (t, step) = nice_ticks(0.0, 10.0, 6);
        assert_eq!(step, 2.0);
        assert_eq!(t, vec![0.0, 2.0, 4.0, 6.0, 8.0, 10.0]);
        let (t, step) = nice_ticks(2.95, 3.105, 6);
        assert_eq!(step, 0.05);
        assert_eq!(t.len(), 4);
        assert!((t[0] - 2.95).abs() < 1e-12 && (t[3] - 3.1).abs() < 1e-12);
        // A degenerate range gives its ends rather than looping or panicking.
        assert_eq!(nice_ticks(1.0, 1.0, 5).0, vec![1.0, 1.0]);
    }

    #[test]
    fn tick_labels_show_what_the_step_needs() {
        assert_eq!(format_tick(0.5, 0.5, 0.55), "0.5");
        assert_eq!(format_tick(-1e-17, 0.5, 0.55), "0.0");
        assert_eq!(format_tick(3.05, 0.05, 3.1), "3.05");
        assert_eq!(format_tick(40.0, 10.0, 60.0), "40");
        assert_eq!(format_tick(2.5e7, 5e6, 3.5e7), "2.5e7");
        assert_eq!(format_tick(2e-7, 1e-7, 3e-7), "2e-7");
        assert_eq!(format_tick(0.0, 1e-7, 3e-7), "0");
    }

    #[test]
    fn ranges_are_padded_and_survive_constants_and_no_data() {
        assert_eq!(padded(Some((0.0, 10.0)), 0.05).unwrap(), (-0.5, 10.5));
        assert_eq!(padded(Some((3.0, 3.0)), 0.05).unwrap(), (2.7, 3.3));
        assert_eq!(padded(Some((0.0, 0.0)), 0.05).unwrap(), (-1.0, 1.0));
        assert_eq!(padded(None, 0.05).unwrap(), (0.0, 1.0));
        assert!(padded(Some((-f64::MAX, f64::MAX)), 0.05).is_err());
        assert_eq!(
            finite_range([f64::NAN, 2.0, f64::INFINITY, -1.0]),
            Some((-1.0, 2.0))
        );
        assert_eq!(finite_range([f64::NAN]), None);
    }

    #[test]
    fn runs_break_at_non_finite_samples() {
        let s = Series::new(
            "s",
            vec![0.0, 1.0, 2.0, 3.0, 4.0, f64::NAN],
            vec![0.0, f64::NAN, 2.0, 3.0, f64::NEG_INFINITY, 5.0],
        );
        assert_eq!(
            finite_runs(&s),
            vec![vec![(0.0, 0.0)], vec![(2.0, 2.0), (3.0, 3.0)]]
        );
    }

    #[test]
    fn segments_meet_rectangles_exactly() {
        let r = Rect {
            x0: 0.8,
            x1: 1.0,
            y0: 0.8,
            y1: 1.0,
        };
        assert!(segment_meets((0.0, 0.0), (1.0, 1.0), &r)); // diagonal through the box
        assert!(segment_meets((0.9, 0.9), (0.9, 0.9), &r)); // a point inside
        assert!(!segment_meets((0.0, 0.9), (0.7, 0.9), &r)); // stops short
        assert!(!segment_meets((0.0, 0.5), (1.0, 0.5), &r)); // passes below
        assert!(segment_meets((0.5, 0.95), (1.5, 0.95), &r)); // crosses through
    }

    fn entries(n: usize) -> Vec<Entry> {
        (0..n)
            .map(|i| Entry {
                text: format!("series {i}"),
                colour: PALETTE[i % PALETTE.len()],
                dash: None,
            })
            .collect()
    }

    #[test]
    fn legend_goes_to_a_free_corner() {
        // A rising line leaves the upper left and lower right free.
        let line = vec![vec![(0.0, 0.0), (1.0, 1.0)]];
        let p = place_legend(&entries(2), &line, (0.0, 1.0), (0.0, 1.0), (800, 260));
        assert_eq!(p.corner, Corner::UpperLeft);
        assert_eq!(p.y_top, 1.0);
        assert_eq!(p.legend.columns.len(), 1);
    }

    #[test]
    fn legend_makes_headroom_when_every_corner_is_taken() {
        let zigzag: Vec<(f64, f64)> = (0..=100)
            .map(|i| (i as f64 / 100.0, (i % 2) as f64))
            .collect();
        let runs = vec![zigzag];
        let p = place_legend(&entries(2), &runs, (0.0, 1.0), (0.0, 1.0), (800, 260));
        assert_eq!(p.corner, Corner::UpperRight);
        // The data (top at y = 1) now ends where the legend's inset begins.
        let (_, fh) = p.legend.fraction((800, 260));
        assert!(p.y_top > 1.0);
        assert!((1.0 / p.y_top - (1.0 - fh)).abs() < 1e-12);

        // Nine entries do not fit one column of headroom: they spread into columns.
        let p = place_legend(&entries(9), &runs, (0.0, 1.0), (0.0, 1.0), (800, 260));
        assert!(p.legend.columns.len() > 1 && p.y_top > 1.0);
        assert!(p.legend.fraction((800, 260)).1 <= MAX_HEADROOM);
    }

    #[test]
    fn legend_columns_fill_top_to_bottom() {
        let b = LegendBox::of(&entries(5), 2);
        assert_eq!(b.rows, 3);
        assert_eq!(b.columns.len(), 2);
        assert_eq!(b.height, LEGEND_PAD + 3 * LEGEND_ROW + LEGEND_PAD / 2);
        let one = LegendBox::of(&entries(5), 1);
        assert_eq!((one.rows, one.columns.len()), (5, 1));
        assert!(one.width < b.width);
    }

    #[test]
    fn dense_runs_keep_one_sample_per_pixel_step() {
        let run: Vec<(f64, f64)> = (0..1000).map(|i| (i as f64 / 1000.0, 0.0)).collect();
        let kept = distinct_pixels(&run, |&(x, _)| ((x * 10.0) as i32, 0));
        assert_eq!(kept.len(), 10);
        assert_eq!(kept[0], (0.0, 0.0));
        assert_eq!(kept[9], (0.9, 0.0));
    }

    #[test]
    fn cells_reach_half_way_to_their_neighbours() {
        assert_eq!(cell_edges(&[0.0, 1.0, 3.0]), vec![-0.5, 0.5, 2.0, 4.0]);
        assert_eq!(cell_edges(&[0.0]), vec![-0.5, 0.5]);
        assert_eq!(cell_edges(&[2.0]), vec![1.9, 2.1]);
    }

    #[test]
    fn viridis_spans_its_anchors() {
        assert_eq!(viridis(0.0), RGBColor(68, 1, 84));
        assert_eq!(viridis(1.0), RGBColor(253, 231, 37));
        assert_eq!(viridis(0.5), RGBColor(33, 145, 140));
        assert_eq!(viridis(-3.0), viridis(0.0));
        assert_eq!(viridis(0.05), RGBColor(70, 19, 101)); // half-way between the first two
    }

    #[test]
    fn long_text_is_shortened_with_an_ellipsis() {
        font::ensure_registered().unwrap();
        let long = "a label much too long for the space it is given";
        let short = fit_text(long, 14.0, 120);
        assert!(short.ends_with('…') && short.len() < long.len());
        assert!(text_size(&short, 14.0).0 <= 120);
        assert_eq!(fit_text("fits", 14.0, 120), "fits");
        let middle = fit_text_middle("payload case number 13", 14.0, 90);
        assert!(middle.starts_with("pay") && middle.ends_with("13") && middle.contains('…'));
        assert!(text_size(&middle, 14.0).0 <= 90);
    }

    #[test]
    fn box_statistics_skip_non_finite_values() {
        let values: Vec<f64> = (0..=100).map(f64::from).chain([f64::NAN]).collect();
        let s = BoxStats::of(&values).unwrap();
        assert_eq!(
            (s.p5, s.p25, s.p50, s.p75, s.p95),
            (5.0, 25.0, 50.0, 75.0, 95.0)
        );
        assert_eq!(s.outside.len(), 10);
        assert!(BoxStats::of(&[f64::NAN]).is_none());
    }
}
