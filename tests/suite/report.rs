//! Figures written to disk: sizes, rendered text (which needs the embedded
//! font), SVG text content, odd data and clear errors.

use std::f64::consts::PI;
use std::fs;
use std::path::{Path, PathBuf};

use spw::report::plot::{
    Distributions, Figure, Heatmap, Panel, Series, percentile, save_distributions, save_figure,
    save_heatmap,
};

/// A fresh folder for one test under `target/tmp`, kept afterwards so the
/// images can be looked at.
fn out_dir(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("report-plot-{name}"));
    let _ = fs::remove_dir_all(&dir);
    fs::create_dir_all(&dir).unwrap();
    dir
}

/// Decoded RGB image.
struct Image {
    width: u32,
    height: u32,
    rgb: Vec<u8>,
}

impl Image {
    fn read(path: &Path) -> Image {
        let decoder = png::Decoder::new(fs::File::open(path).unwrap());
        let mut reader = decoder.read_info().unwrap();
        let mut rgb = vec![0; reader.output_buffer_size()];
        let info = reader.next_frame(&mut rgb).unwrap();
        assert_eq!(info.color_type, png::ColorType::Rgb);
        assert_eq!(info.bit_depth, png::BitDepth::Eight);
        rgb.truncate(info.buffer_size());
        Image {
            width: info.width,
            height: info.height,
            rgb,
        }
    }

    fn pixel(&self, x: u32, y: u32) -> [u8; 3] {
        let i = 3 * (y as usize * self.width as usize + x as usize);
        [self.rgb[i], self.rgb[i + 1], self.rgb[i + 2]]
    }

    /// Pixels darker than mid grey in rows `y0..y1` (text is the only dark ink there).
    fn dark_pixels(&self, y0: u32, y1: u32) -> usize {
        (y0..y1)
            .flat_map(|y| (0..self.width).map(move |x| (x, y)))
            .filter(|&(x, y)| self.pixel(x, y).iter().all(|&c| c < 90))
            .count()
    }

    fn count_colour(&self, colour: [u8; 3]) -> usize {
        self.rgb.chunks(3).filter(|p| *p == colour).count()
    }
}

fn read_svg(dir: &Path, stem: &str) -> String {
    fs::read_to_string(dir.join(format!("{stem}.svg"))).unwrap()
}

/// Only the two figure files, no temporary leftovers.
fn assert_only_outputs(dir: &Path, stems: &[&str]) {
    let mut names: Vec<String> = fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    let mut expected: Vec<String> = stems
        .iter()
        .flat_map(|s| [format!("{s}.png"), format!("{s}.svg")])
        .collect();
    expected.sort();
    assert_eq!(names, expected);
}

fn linspace(a: f64, b: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| a + (b - a) * i as f64 / (n - 1) as f64)
        .collect()
}

fn trajectory_figure() -> Figure {
    let t = linspace(0.0, 2.0, 401);
    let desired: Vec<f64> = t.iter().map(|t| 0.5 * (PI * t).sin()).collect();
    let actual: Vec<f64> = t
        .iter()
        .map(|t| 0.5 * (PI * t).sin() + 0.08 * (-3.0 * t).exp() * (20.0 * t).cos())
        .collect();
    let mut gappy: Vec<f64> = t.iter().map(|t| 0.3 * (PI * t).cos()).collect();
    for v in &mut gappy[150..170] {
        *v = f64::NAN;
    }
    gappy[300] = f64::INFINITY;
    let error: Vec<f64> = actual.iter().zip(&desired).map(|(a, d)| a - d).collect();
    Figure::new(
        "Joint tracking, paper trajectory",
        vec![
            Panel::new("Joint 1 angle", "time t (s)", "angle q1 (rad)")
                .with(Series::dashed("desired", t.clone(), desired))
                .with(Series::new("actual", t.clone(), actual))
                .with(Series::new("with NaN gap", t.clone(), gappy)),
            Panel::new("Tracking error", "time t (s)", "error e1 (rad)")
                .with(Series::new("error", t.clone(), error))
                .with(Series::dashed("zero", vec![0.0, 2.0], vec![0.0, 0.0])),
            Panel::new("Odd data", "time t (s)", "torque (N m)")
                .with(Series::new("constant 3 N m", t.clone(), vec![3.0; t.len()]))
                .with(Series::new("empty", vec![], vec![]))
                .with(Series::new(
                    "all NaN",
                    vec![f64::NAN; 3],
                    vec![1.0, 2.0, 3.0],
                ))
                .with(Series::new("single point", vec![1.0], vec![3.1])),
        ],
    )
}

#[test]
fn figure_writes_png_and_svg_with_rendered_text() {
    let dir = out_dir("figure");
    let fig = trajectory_figure();
    save_figure(&fig, &dir, "tracking").unwrap();
    assert_only_outputs(&dir, &["tracking"]);

    let img = Image::read(&dir.join("tracking.png"));
    assert_eq!((img.width, img.height), fig.size());
    assert_eq!((img.width, img.height), (1000, 44 + 3 * 350));
    // The title strip holds nothing but the title text.
    let title_ink = img.dark_pixels(0, 44);
    assert!(title_ink > 150, "title strip has {title_ink} dark pixels");
    // Every panel title renders too (the 30 px strip at the top of a panel).
    for p in 0..3 {
        let y0 = 44 + p * 350;
        let ink = img.dark_pixels(y0, y0 + 30);
        assert!(ink > 100, "panel {p} title strip has {ink} dark pixels");
    }
    // The series colours are really drawn (blue and vermillion of the palette).
    assert!(img.count_colour([0, 114, 178]) > 500);
    assert!(img.count_colour([213, 94, 0]) > 500);

    let svg = read_svg(&dir, "tracking");
    for text in [
        "Joint tracking, paper trajectory",
        "Joint 1 angle",
        "Tracking error",
        "desired",
        "actual",
        "with NaN gap",
        "time t (s)",
        "angle q1 (rad)",
        "constant 3 N m",
        "empty (no data)",
        "all NaN (no data)",
        "single point",
    ] {
        assert!(
            svg.contains(&format!(">\n{text}\n<")),
            "SVG lacks text {text:?}"
        );
    }
    assert!(svg.contains("font-family=\"sans-serif\""));
}

#[test]
fn figure_respects_custom_size_and_untitled_panels() {
    let dir = out_dir("figure-size");
    let fig = Figure {
        title: String::new(),
        panels: vec![
            Panel {
                series: vec![Series::new("", vec![0.0, 1.0], vec![1e-7, 3e-7])],
                ..Panel::default()
            },
            Panel::new("no series at all", "x (m)", "y (m)"),
        ],
        width: 640,
        panel_height: 240,
    };
    save_figure(&fig, &dir, "small").unwrap();
    let img = Image::read(&dir.join("small.png"));
    assert_eq!((img.width, img.height), (640, 10 + 2 * 240));
    let svg = read_svg(&dir, "small");
    // Tick labels in scientific notation; the empty panel says so.
    assert!(svg.contains(">\n3e-7\n<"));
    assert!(svg.contains(">\nno data\n<"));
}

#[test]
fn figure_rejects_bad_input_and_writes_nothing() {
    let dir = out_dir("figure-errors");
    let mut fig = trajectory_figure();
    fig.panels[1].series[1].y.pop();
    let err = format!("{:#}", save_figure(&fig, &dir, "bad").unwrap_err());
    assert!(
        err.contains("panel 2 `Tracking error`, series 2 `zero`: x has 2 values but y has 1"),
        "{err}"
    );

    let empty = Figure::new("nothing", vec![]);
    let err = format!("{:#}", save_figure(&empty, &dir, "bad").unwrap_err());
    assert!(err.contains("no panels"), "{err}");

    let mut tiny = trajectory_figure();
    tiny.width = 10;
    let err = format!("{:#}", save_figure(&tiny, &dir, "bad").unwrap_err());
    assert!(err.contains("width 10 px is out of range"), "{err}");

    let err = format!(
        "{:#}",
        save_figure(&trajectory_figure(), &dir, "../escape").unwrap_err()
    );
    assert!(err.contains("invalid file stem"), "{err}");

    let wide = Figure::new(
        "too wide",
        vec![Panel::new("", "x", "y").with(Series::new("s", vec![0.0, 1.0], vec![-1e308, 1e308]))],
    );
    let err = format!("{:#}", save_figure(&wide, &dir, "bad").unwrap_err());
    assert!(err.contains("too wide to plot"), "{err}");

    assert_eq!(
        fs::read_dir(&dir).unwrap().count(),
        0,
        "no file may be written"
    );
}

fn workspace_map() -> Heatmap {
    let x = linspace(-60.0, 60.0, 61);
    let y = linspace(-45.0, 45.0, 46);
    let mut values = Vec::with_capacity(x.len() * y.len());
    for &b in &y {
        for &a in &x {
            let r = (a * a + b * b).sqrt();
            values.push(if r > 55.0 {
                f64::NAN
            } else {
                (1.0 - r / 60.0).powi(2) * 0.9 + 0.05
            });
        }
    }
    Heatmap {
        title: "Conditioning over the workspace".into(),
        x_label: "roll (deg)".into(),
        y_label: "pitch (deg)".into(),
        value_label: "inverse condition number (-)".into(),
        x,
        y,
        values,
        ..Heatmap::default()
    }
}

#[test]
fn heatmap_writes_colour_map_with_colour_bar() {
    let dir = out_dir("heatmap");
    let h = workspace_map();
    save_heatmap(&h, &dir, "conditioning").unwrap();
    assert_only_outputs(&dir, &["conditioning"]);

    let img = Image::read(&dir.join("conditioning.png"));
    assert_eq!((img.width, img.height), Heatmap::SIZE);
    let ink = img.dark_pixels(0, 44);
    assert!(ink > 150, "title strip has {ink} dark pixels");
    // NaN cells are grey; the colour bar reaches both ends of viridis.
    assert!(img.count_colour([190, 190, 190]) > 5000);
    assert!(img.count_colour([68, 1, 84]) > 20);
    assert!(img.count_colour([253, 231, 37]) > 20);

    let svg = read_svg(&dir, "conditioning");
    for text in [
        "Conditioning over the workspace",
        "roll (deg)",
        "pitch (deg)",
        "inverse condition number (-)",
        "no value",
    ] {
        assert!(
            svg.contains(&format!(">\n{text}\n<")),
            "SVG lacks text {text:?}"
        );
    }
}

#[test]
fn heatmap_of_constant_and_single_cell_renders() {
    let dir = out_dir("heatmap-odd");
    let h = Heatmap {
        title: "constant".into(),
        x: vec![1.0],
        y: vec![0.0, 1.0],
        values: vec![2.0, 2.0],
        ..Heatmap::default()
    };
    save_heatmap(&h, &dir, "constant").unwrap();
    let all_nan = Heatmap {
        title: "all NaN".into(),
        values: vec![f64::NAN; 2],
        ..h
    };
    save_heatmap(&all_nan, &dir, "nan").unwrap();
    assert_only_outputs(&dir, &["constant", "nan"]);
}

#[test]
fn heatmap_rejects_bad_grids() {
    let dir = out_dir("heatmap-errors");
    let mut h = workspace_map();
    h.values.pop();
    let err = format!("{:#}", save_heatmap(&h, &dir, "bad").unwrap_err());
    assert!(
        err.contains("values has 2805 entries but x.len() * y.len() = 61 * 46 = 2806"),
        "{err}"
    );

    let mut h = workspace_map();
    h.x.swap(3, 4);
    let err = format!("{:#}", save_heatmap(&h, &dir, "bad").unwrap_err());
    assert!(err.contains("x must be strictly increasing"), "{err}");

    let mut h = workspace_map();
    h.y[0] = f64::NAN;
    let err = format!("{:#}", save_heatmap(&h, &dir, "bad").unwrap_err());
    assert!(err.contains("y[0] = NaN is not finite"), "{err}");

    let h = Heatmap {
        y: vec![],
        values: vec![],
        ..workspace_map()
    };
    let err = format!("{:#}", save_heatmap(&h, &dir, "bad").unwrap_err());
    assert!(err.contains("y has no values"), "{err}");
    assert_eq!(fs::read_dir(&dir).unwrap().count(), 0);
}

#[test]
fn distributions_write_box_plots() {
    let dir = out_dir("distributions");
    // Deterministic, skewed samples.
    let sample = |n: usize, scale: f64, shift: f64| -> Vec<f64> {
        (1..=n)
            .map(|i| {
                let u = i as f64 / (n + 1) as f64;
                shift - scale * (1.0 - u).ln()
            })
            .collect()
    };
    let mut with_nan = sample(200, 0.5, 1.0);
    with_nan[10] = f64::NAN;
    let d = Distributions {
        title: "RMS tracking error over 200 payloads".into(),
        y_label: "RMS error (mrad)".into(),
        groups: vec![
            ("fuzzy CTC".into(), sample(200, 0.4, 0.5)),
            ("classic CTC".into(), sample(200, 0.8, 1.0)),
            ("PD".into(), with_nan),
            ("no runs".into(), vec![]),
            ("constant".into(), vec![2.0; 50]),
        ],
    };
    save_distributions(&d, &dir, "rms").unwrap();
    assert_only_outputs(&dir, &["rms"]);
    let img = Image::read(&dir.join("rms.png"));
    assert_eq!((img.width, img.height), d.size());
    let ink = img.dark_pixels(0, 44);
    assert!(ink > 150, "title strip has {ink} dark pixels");
    let svg = read_svg(&dir, "rms");
    for text in [
        "RMS tracking error over 200 payloads",
        "RMS error (mrad)",
        "fuzzy CTC",
        "classic CTC",
        "PD",
        "constant",
    ] {
        assert!(
            svg.contains(&format!(">\n{text}\n<")),
            "SVG lacks text {text:?}"
        );
    }
    // A group without values says so under its box.
    let lines = &d.label_lines()[3];
    assert_eq!(lines.join(" "), "no runs (no data)");
    for l in lines {
        assert!(svg.contains(&format!(">\n{l}\n<")), "SVG lacks {l:?}");
    }

    // Many groups: they wrap into rows of at most 12 boxes, and each label
    // wraps into lines under its box, nothing cut.
    let many = Distributions {
        title: "Settling time per payload case".into(),
        y_label: "settling time (s)".into(),
        groups: (0..14)
            .map(|k| {
                (
                    format!("payload case number {k}"),
                    sample(60, 0.05 * (1 + k % 4) as f64, 0.2 + 0.01 * k as f64),
                )
            })
            .collect(),
    };
    save_distributions(&many, &dir, "many").unwrap();
    assert_eq!(many.rows(), (2, 7));
    assert!(!many.log_scale(), "0.2-0.6 s spans less than two decades");
    let img = Image::read(&dir.join("many.png"));
    assert_eq!((img.width, img.height), many.size());
    assert!(
        img.height > 2 * 440 && img.width == 1000,
        "{:?}",
        many.size()
    );
    let svg = read_svg(&dir, "many");
    assert!(!svg.contains('…'), "a label was cut");
    for (lines, (name, _)) in many.label_lines().iter().zip(&many.groups) {
        assert!(lines.len() > 1, "{name:?} should wrap at 100 px");
        assert_eq!(&lines.join(" "), name);
        for l in lines {
            assert!(svg.contains(&format!(">\n{l}\n<")), "SVG lacks line {l:?}");
        }
    }

    // The study's widest case: 48 boxes with long labels, in 4 rows of 12,
    // every label whole (up to 4 lines of 100 px).
    let names = ["fuzzy PD, geometric rules", "adaptive CT, full regressor"];
    let wide = Distributions {
        title: "48 cases".into(),
        y_label: "RMS error (mm)".into(),
        groups: (0..48)
            .map(|k| {
                (
                    format!("{}: {}, 0.0185937", names[k % 2], 250 * (k + 1)),
                    sample(20, 0.1, 1.0),
                )
            })
            .collect(),
    };
    save_distributions(&wide, &dir, "wide").unwrap();
    assert_eq!(wide.rows(), (4, 12));
    assert!(wide.size().0 <= 1500, "{:?}", wide.size());
    let svg = read_svg(&dir, "wide");
    assert!(!svg.contains('…'), "a label was cut");
    for (lines, (name, _)) in wide.label_lines().iter().zip(&wide.groups) {
        assert_eq!(&lines.join(" "), name);
    }

    // Values over more than two decades: a log axis, on which the small
    // values' box has a height (on a linear 0-10 axis it would be a line).
    let spread = Distributions {
        title: "adaptive".into(),
        y_label: "error (mm)".into(),
        groups: vec![
            (
                "small".into(),
                (0..40)
                    .map(|k| 1e-3 * (1.0 + f64::from(k) / 40.0))
                    .collect(),
            ),
            (
                "large".into(),
                (0..40).map(|k| 1.0 + 9.0 * f64::from(k) / 40.0).collect(),
            ),
        ],
    };
    assert!(spread.log_scale());
    save_distributions(&spread, &dir, "spread").unwrap();
    let svg = read_svg(&dir, "spread");
    for t in ["0.001", "0.01", "0.1", "1", "10", "error (mm) (log scale)"] {
        assert!(svg.contains(&format!(">\n{t}\n<")), "no tick {t}");
    }
    let img = Image::read(&dir.join("spread.png"));
    // The first box's fill: the first palette colour at 30 % over white.
    let fill = |p: [u8; 3]| {
        let want = [179, 213, 232];
        p.iter().zip(want).all(|(&a, b)| a.abs_diff(b) <= 3)
    };
    let box_px = img
        .rgb
        .chunks(3)
        .filter(|p| fill([p[0], p[1], p[2]]))
        .count();
    // (About 15 px tall here; on a linear 0-10 axis under 1 px.)
    assert!(box_px > 500, "the small values' box has {box_px} px");
    let linear = Distributions {
        groups: vec![spread.groups[0].clone(), ("mid".into(), vec![0.05, 0.08])],
        ..spread.clone()
    };
    assert!(!linear.log_scale(), "0.001-0.08: under two decades");

    let err = format!(
        "{:#}",
        save_distributions(&Distributions::default(), &dir, "bad").unwrap_err()
    );
    assert!(err.contains("no groups"), "{err}");
    let crowd = Distributions {
        groups: vec![("g".into(), vec![1.0]); 181],
        ..Distributions::default()
    };
    let err = format!("{:#}", save_distributions(&crowd, &dir, "bad").unwrap_err());
    assert!(err.contains("181 groups, at most 180"), "{err}");
    assert!(!dir.join("bad.png").exists() && !dir.join("bad.svg").exists());
}

#[test]
fn percentile_interpolates_between_order_statistics() {
    // numpy.percentile([1, 2, 3, 4], [0, 5, 25, 50, 75, 95, 100])
    let v = [1.0, 2.0, 3.0, 4.0];
    let expected = [1.0, 1.15, 1.75, 2.5, 3.25, 3.85, 4.0];
    for (p, e) in [0.0, 5.0, 25.0, 50.0, 75.0, 95.0, 100.0]
        .iter()
        .zip(expected)
    {
        approx::assert_abs_diff_eq!(percentile(&v, *p), e, epsilon = 1e-12);
    }
    assert_eq!(percentile(&[7.0], 50.0), 7.0);
    assert!(percentile(&[], 50.0).is_nan());
}

#[test]
fn crowded_panels_stay_readable() {
    let dir = out_dir("crowded");
    let t = linspace(0.0, 10.0, 20_001);
    // Fills every corner of the plot, so the legend needs headroom.
    let filling: Vec<f64> = t
        .iter()
        .map(|t| (37.0 * t).sin() * (1.0 + 0.1 * t.cos()))
        .collect();
    let many: Vec<Series> = (0..9)
        .map(|k| {
            let y = t.iter().map(|t| (t + k as f64).sin() + 0.2 * k as f64).collect();
            let label = if k == 4 {
                "a very long label that describes this particular series in far too many words, more than fit".to_string()
            } else {
                format!("leg {k} angle")
            };
            Series::new(label, t.clone(), y)
        })
        .collect();
    let fig = Figure::new(
        "Crowded",
        vec![
            Panel::new("Filling", "time t (s)", "signal (-)").with(Series::new(
                "oscillation",
                t.clone(),
                filling,
            )),
            Panel {
                series: many,
                ..Panel::new("Nine series", "time t (s)", "angle (rad)")
            },
            Panel::new("Large values", "time t (s)", "force (N)").with(Series::new(
                "large",
                t.clone(),
                t.iter().map(|t| 2.5e7 + 1e6 * t).collect(),
            )),
        ],
    );
    save_figure(&fig, &dir, "crowded").unwrap();
    let svg = read_svg(&dir, "crowded");
    assert!(svg.contains("leg 8 angle"));
    // The long label is shortened to fit rather than running off the plot.
    assert!(svg.contains("a very long label") && svg.contains("…"));
    assert!(svg.contains("more than fit") && !svg.contains("this particular series"));
    assert!(
        svg.contains("2.5e7") || svg.contains("2.50e7"),
        "scientific ticks"
    );
}

/// The paper's run, once per test binary (its figures are what the issue
/// found hidden curves in).
fn paper_rows() -> &'static [spw::sim::LogRow] {
    use std::sync::OnceLock;
    static ROWS: OnceLock<Vec<spw::sim::LogRow>> = OnceLock::new();
    ROWS.get_or_init(|| {
        spw::scenario::Scenario::default()
            .run(&mut |_| {})
            .unwrap()
            .result
            .rows
    })
}

/// Each series drawn alone paints pixels of its colour; drawn with the
/// others it must still paint a good part of them: no series is hidden
/// under another, even where the curves coincide.
fn assert_every_series_visible(fig: &Figure, name: &str) {
    use spw::report::plot::PALETTE;
    let dir = out_dir(name);
    save_figure(fig, &dir, "all").unwrap();
    let all = Image::read(&dir.join("all.png"));
    for (p, panel) in fig.panels.iter().enumerate() {
        for (i, s) in panel.series.iter().enumerate() {
            // Alone: the other series become empty, so this one keeps its index and colour.
            let stem = format!("alone-{p}-{i}");
            let mut padded = fig.clone();
            for (q, other) in padded.panels.iter_mut().enumerate() {
                other.series = if q == p {
                    let mut list: Vec<Series> = (0..i)
                        .map(|_| Series::new("", Vec::new(), Vec::new()))
                        .collect();
                    list.push(Series {
                        label: String::new(),
                        ..s.clone()
                    });
                    list
                } else {
                    Vec::new()
                };
            }
            save_figure(&padded, &dir, &stem).unwrap();
            let solo = Image::read(&dir.join(format!("{stem}.png")));
            let c = PALETTE[i % PALETTE.len()];
            let colour = [c.0, c.1, c.2];
            let (n_alone, n_all) = (solo.count_colour(colour), all.count_colour(colour));
            assert!(
                n_alone > 100,
                "{name}: panel {p} series {i} draws {n_alone} pixels alone"
            );
            assert!(
                n_all * 5 >= n_alone,
                "{name}: panel {p} series `{}` is mostly hidden: {n_all} of its {n_alone} pixels show",
                s.label
            );
        }
    }
}

#[test]
fn no_series_is_hidden_in_the_run_figures() {
    use spw::report::figures;
    let rows = paper_rows();
    assert_every_series_visible(&figures::tracking(rows, "test"), "visible-tracking");
    assert_every_series_visible(&figures::tracking_error(rows, "test"), "visible-error");
    assert_every_series_visible(&figures::gains(rows, "test", false, "1/s^2"), "visible-kp");
}

#[test]
fn no_series_is_hidden_when_curves_coincide() {
    // Three identical curves (like the three computed-torque runs of the comparison).
    let x = linspace(0.0, 1.0, 400);
    let y: Vec<f64> = x.iter().map(|t| (6.0 * t).sin()).collect();
    let fig = Figure::new(
        "coinciding curves",
        vec![
            Panel::new("three alike", "t [s]", "y [1]")
                .with(Series::new("a", x.clone(), y.clone()))
                .with(Series::new("b", x.clone(), y.clone()))
                .with(Series::new("c", x.clone(), y.clone()))
                .with(Series::dashed("reference", x.clone(), y.clone())),
        ],
    );
    assert_every_series_visible(&fig, "visible-coincide");
}

#[test]
fn gain_figures_only_for_changing_gains_with_a_transient_zoom() {
    use spw::report::figures;
    let rows = paper_rows();
    assert!(figures::gains_change(rows));
    let t1 = figures::gain_transient_end(rows);
    // The fuzzy gains move within the first 0.3 s of 5 s (README).
    assert!(t1 > 0.05 && t1 < 1.0, "transient end {t1}");
    let fig = figures::gains(rows, "test", false, "1/s^2");
    assert_eq!(fig.panels[0].x_range, Some((0.0, t1)));
    let mut constant = rows.to_vec();
    for r in &mut constant {
        r.gains = rows[0].gains;
    }
    assert!(!figures::gains_change(&constant));
    let dir = out_dir("constant-gains");
    let stems = figures::write_run_figures(&dir, &constant, "PD", ("1/s^2", "1/s"), None).unwrap();
    assert_eq!(stems, vec!["tracking", "tracking_error"]);
    assert_only_outputs(&dir, &["tracking", "tracking_error"]);
}

#[test]
fn a_stopped_run_is_marked_where_it_stopped() {
    use spw::report::figures;
    let rows = &paper_rows()[..1200];
    let dir = out_dir("stopped");
    figures::write_run_figures(
        &dir,
        rows,
        "test",
        ("1/s^2", "1/s"),
        Some((1.199, "diverged")),
    )
    .unwrap();
    let svg = read_svg(&dir, "tracking_error");
    assert!(svg.contains("stopped at 1.199 s: diverged"));
    let img = Image::read(&dir.join("tracking_error.png"));
    assert!(img.count_colour([176, 0, 32]) > 300, "no stop line drawn");
}

#[test]
fn svg_lines_have_sub_pixel_coordinates_and_real_dashes() {
    let dir = out_dir("svg-lines");
    save_figure(&trajectory_figure(), &dir, "fig").unwrap();
    let svg = read_svg(&dir, "fig");
    let paths: Vec<&str> = svg
        .match_indices("<path d=\"M")
        .map(|(i, _)| &svg[i..])
        .collect();
    assert!(!paths.is_empty(), "no hand-written line paths");
    let first = &paths[0][..paths[0].find("/>").unwrap()];
    // Two decimals, not whole pixels.
    let coords: Vec<&str> = first["<path d=\"M".len()..first.find("\" fill").unwrap()]
        .split([' ', 'L'])
        .filter(|s| !s.is_empty())
        .collect();
    assert!(coords.len() > 20);
    assert!(coords.iter().any(|c| !c.ends_with(".00")), "{first}");
    assert!(
        svg.contains("stroke-dasharray=\"9 6\""),
        "the dashed reference has no dasharray"
    );
    // One path per dashed curve, not hundreds of fragments.
    assert!(svg.matches("stroke-dasharray=\"9 6\"").count() < 10);
}

#[test]
fn heat_map_ticks_sit_on_the_cells_with_a_log_colour_scale() {
    let dir = out_dir("heat-ticks");
    let x: Vec<f64> = (0..5).map(f64::from).collect();
    let y: Vec<f64> = (0..4).map(f64::from).collect();
    let values: Vec<f64> = (0..20)
        .map(|k| 10f64.powf(f64::from(k) / 5.0 - 2.0))
        .collect();
    let h = Heatmap {
        title: "cells".into(),
        x_label: "K_P [1/s^2]".into(),
        y_label: "K_D [1/s]".into(),
        value_label: "error [mm]".into(),
        x,
        y,
        values,
        x_ticks: ["250", "1000", "4000", "16000", "64000"]
            .map(String::from)
            .to_vec(),
        y_ticks: ["10", "40", "160", "400"].map(String::from).to_vec(),
        log_colour: true,
        paths: Vec::new(),
    };
    save_heatmap(&h, &dir, "h").unwrap();
    let svg = read_svg(&dir, "h");
    for t in ["250", "64000", "400", "error [mm], log scale"] {
        assert!(svg.contains(&format!(">\n{t}\n<")), "no label {t}");
    }
    // Decades on the colour bar: 0.01 .. 10.
    for t in ["0.01", "0.1", "1", "10"] {
        assert!(
            svg.contains(&format!(">\n{t}\n<")),
            "no colour-bar tick {t}"
        );
    }
}

// ---------------------------------------------------------------- workspace figures

/// `spw workspace`'s static figures: both views written as PNG and SVG, the
/// reachable cells coloured and the unreachable ones grey; a sample count
/// that does not fit the grid is a clear error, not a wrong picture.
#[test]
fn workspace_figures_colour_the_reachable_cells_and_check_the_grid() {
    use spw::kinematics::workspace::WorkspaceGrid;
    use spw::mechanism::Mechanism;
    use spw::report::workspace::save_workspace_figures;

    let mech = Mechanism::default();
    let grid = WorkspaceGrid::enclosing(&mech, [12, 12, 12]);
    let dir = out_dir("workspace");
    // The paper's path, as `spw workspace` draws it.
    use spw::trajectory::{PaperTrajectory, TaskTrajectory as _};
    let traj = PaperTrajectory::default();
    let path: Vec<_> = (0..=200)
        .map(|k| traj.task_point(traj.duration() * f64::from(k) / 200.0).p)
        .collect();
    let files = save_workspace_figures(&grid, grid.samples(&mech), &path, &dir, "ws").unwrap();
    assert_eq!(files.len(), 4);
    let bare = out_dir("workspace-bare");
    save_workspace_figures(&grid, grid.samples(&mech), &[], &bare, "ws").unwrap();
    for (view, (a, b)) in [("top", (0, 1)), ("side", (0, 2))] {
        // The path's line, in its colour, where the map without it has none;
        // and its legend entry.
        let with = Image::read(&dir.join(format!("ws_{view}.png")));
        let without = Image::read(&bare.join(format!("ws_{view}.png")));
        let path_colour = [213, 94, 0];
        let drawn = with.count_colour(path_colour);
        assert!(drawn > 300, "{view}: {drawn} pixels of the path's colour");
        assert_eq!(without.count_colour(path_colour), 0, "{view}");
        let svg = fs::read_to_string(dir.join(format!("ws_{view}.svg"))).unwrap();
        assert!(
            svg.contains("the paper&apos;s task path"),
            "{view}: no legend entry"
        );
        // The drawn path follows the projection: its SVG path's extent in
        // pixels matches the path's extent in mm, scaled as the axes are.
        let d = svg
            .split("<path d=\"")
            .skip(1)
            .map(|p| p.split('"').next().unwrap())
            .find(|_| true)
            .expect("the path is an SVG path");
        let pts: Vec<(f64, f64)> = d
            .split(['M', 'L'])
            .filter(|t| !t.trim().is_empty())
            .map(|t| {
                let mut n = t.split_whitespace().map(|v| v.parse::<f64>().unwrap());
                (n.next().unwrap(), n.next().unwrap())
            })
            .collect();
        assert!(pts.len() > 50, "{view}: {} points", pts.len());
        let span = |v: &mut dyn Iterator<Item = f64>| {
            let v: Vec<f64> = v.collect();
            v.iter().cloned().fold(f64::MIN, f64::max) - v.iter().cloned().fold(f64::MAX, f64::min)
        };
        let (sx, sy) = (
            span(&mut pts.iter().map(|p| p.0)),
            span(&mut pts.iter().map(|p| p.1)),
        );
        let (mx, my) = (
            span(&mut path.iter().map(|p| p[a])),
            span(&mut path.iter().map(|p| p[b])),
        );
        assert!(mx > 0.0 && sx > 10.0, "{view}: the path spans {sx} px in x");
        if my > 1e-9 {
            // Pixels per metre along x and along the other axis agree within
            // what the cell sizes of the two axes allow (same mm per cell on
            // this cubic grid, but unequal plot sides): ratio within 3x.
            let r = (sx / mx) / (sy / my);
            assert!((0.2..5.0).contains(&r), "{view}: scale ratio {r}");
        }
    }
    for view in ["top", "side"] {
        let img = Image::read(&dir.join(format!("ws_{view}.png")));
        let grey = img.count_colour([190, 190, 190]);
        let total = (img.width * img.height) as usize;
        // Both reachable (coloured) and unreachable (grey) cells show.
        assert!(grey > total / 100, "{view}: {grey} grey pixels");
        let coloured = (0..img.height)
            .flat_map(|y| (0..img.width).map(move |x| (x, y)))
            .filter(|&(x, y)| {
                let [r, g, b] = img.pixel(x, y);
                r.abs_diff(g) > 40 || g.abs_diff(b) > 40
            })
            .count();
        assert!(coloured > total / 20, "{view}: {coloured} coloured pixels");
        let svg = fs::read_to_string(dir.join(format!("ws_{view}.svg"))).unwrap();
        assert!(svg.contains("x [mm]") && svg.contains("cond J"), "{view}");
    }
    let short = grid.samples(&mech).take(100);
    let e = save_workspace_figures(&grid, short, &path, &dir, "bad").unwrap_err();
    assert!(
        e.to_string()
            .contains("100 samples for a grid of 12 x 12 x 12"),
        "{e}"
    );
}
