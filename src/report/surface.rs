//! A surface `z(x, y)` over a regular grid drawn in 3D, as MATLAB's
//! `gensurf` / `surf` draw a fuzzy system's control surface: PNG and SVG of
//! the same drawing, text in the embedded font, written whole or not at all.

use std::path::Path;

use crate::error::{Context, Result, ensure};
use plotters::prelude::*;

use super::font::{self, FAMILY};
use super::output::atomic_write;

/// `values[j * x.len() + i] = z(x[i], y[j])` (rows along `y`).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Surface {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub z_label: String,
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    pub values: Vec<f64>,
}

impl Surface {
    /// Image size (px) as written.
    pub const SIZE: (u32, u32) = (1000, 800);
}

/// Anchors of the viridis colour map (perceptually uniform, colour-blind safe).
const VIRIDIS: [(u8, u8, u8); 5] = [
    (68, 1, 84),
    (59, 82, 139),
    (33, 145, 140),
    (94, 201, 98),
    (253, 231, 37),
];

fn viridis(t: f64) -> RGBColor {
    let s = t.clamp(0.0, 1.0) * (VIRIDIS.len() - 1) as f64;
    let i = (s.floor() as usize).min(VIRIDIS.len() - 2);
    let f = s - i as f64;
    let mix = |a: u8, b: u8| (a as f64 + f * (b as f64 - a as f64)).round() as u8;
    let (a, b) = (VIRIDIS[i], VIRIDIS[i + 1]);
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

fn check(s: &Surface) -> Result<()> {
    for (name, axis) in [("x", &s.x), ("y", &s.y)] {
        ensure!(axis.len() >= 2, "{name} needs at least 2 values");
        ensure!(
            axis.iter().all(|v| v.is_finite()) && axis.windows(2).all(|w| w[1] > w[0]),
            "{name} must be finite and strictly increasing"
        );
    }
    ensure!(
        s.values.len() == s.x.len() * s.y.len(),
        "values has {} entries but x.len() * y.len() = {}",
        s.values.len(),
        s.x.len() * s.y.len()
    );
    ensure!(
        s.values.iter().all(|v| v.is_finite()),
        "values must be finite"
    );
    Ok(())
}

fn draw<DB: DrawingBackend>(
    s: &Surface,
    root: &DrawingArea<DB, plotters::coord::Shift>,
) -> Result<()> {
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| crate::Error::Drawing(e.to_string());
    root.fill(&WHITE).map_err(err)?;
    let (mut zlo, mut zhi) = s
        .values
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    if zhi - zlo < 1e-12 * (1.0 + zlo.abs()) {
        zlo -= 0.5;
        zhi += 0.5;
    }
    let (xlo, xhi) = (s.x[0], s.x[s.x.len() - 1]);
    let (ylo, yhi) = (s.y[0], s.y[s.y.len() - 1]);
    let mut chart = ChartBuilder::on(root)
        .caption(&s.title, (FAMILY, 22))
        .margin(20)
        // Plotters' 3D axes: x to the right, the value upwards, y into the page.
        .build_cartesian_3d(xlo..xhi, zlo..zhi, ylo..yhi)
        .map_err(err)?;
    chart.with_projection(|mut p| {
        p.pitch = 0.45;
        p.yaw = 0.65;
        p.scale = 0.8;
        p.into_matrix()
    });
    chart
        .configure_axes()
        .label_style((FAMILY, 14))
        .light_grid_style(RGBColor(225, 225, 225))
        .max_light_lines(4)
        .draw()
        .map_err(err)?;
    let nx = s.x.len();
    let at = |x: f64, y: f64| {
        // The grid points themselves are asked for: find them exactly.
        let i = s.x.partition_point(|v| *v < x).min(nx - 1);
        let j = s.y.partition_point(|v| *v < y).min(s.y.len() - 1);
        s.values[j * nx + i]
    };
    let style = |z: &f64| viridis((z - zlo) / (zhi - zlo)).mix(0.9).filled();
    chart
        .draw_series(
            SurfaceSeries::xoz(s.x.iter().copied(), s.y.iter().copied(), at).style_func(&style),
        )
        .map_err(err)?;
    // Axis names at the far end of each axis (plotters' 3D axes have no captions).
    let text = (FAMILY, 16).into_font().color(&RGBColor(20, 20, 20));
    let labels = [
        (s.x_label.as_str(), (xhi, zlo, ylo)),
        (s.y_label.as_str(), (xlo, zlo, yhi)),
        (s.z_label.as_str(), (xlo, zhi, ylo)),
    ];
    chart
        .draw_series(
            labels
                .iter()
                .map(|(l, p)| Text::new(l.to_string(), *p, text.clone())),
        )
        .map_err(err)?;
    Ok(())
}

/// Writes `dir/stem.png` and `dir/stem.svg`.
pub fn save_surface(s: &Surface, dir: &Path, stem: &str) -> Result<()> {
    check(s).with_context(|| format!("surface `{}`", s.title))?;
    ensure!(
        !stem.is_empty() && !stem.contains(['/', '\\']) && stem != "." && stem != "..",
        "invalid file stem {stem:?}"
    );
    font::ensure_registered()?;
    let (w, h) = Surface::SIZE;
    let mut rgb = vec![255u8; w as usize * h as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
        draw(s, &root)?;
        root.present()
            .map_err(|e| crate::Error::Drawing(e.to_string()))?;
    }
    let mut png_bytes = Vec::new();
    {
        let mut encoder = png::Encoder::new(&mut png_bytes, w, h);
        encoder.set_color(png::ColorType::Rgb);
        encoder.set_depth(png::BitDepth::Eight);
        let mut writer = encoder.write_header().context("encoding PNG")?;
        writer.write_image_data(&rgb).context("encoding PNG")?;
        writer.finish().context("encoding PNG")?;
    }
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (w, h)).into_drawing_area();
        draw(s, &root)?;
        root.present()
            .map_err(|e| crate::Error::Drawing(e.to_string()))?;
    }
    atomic_write(&dir.join(format!("{stem}.png")), &png_bytes)?;
    atomic_write(&dir.join(format!("{stem}.svg")), svg.as_bytes())
}
