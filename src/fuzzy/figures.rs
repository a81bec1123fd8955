//! Figures of a fuzzy system: the membership functions of every variable and
//! the control surface of every output (PNG and SVG, via [`crate::report::plot`]).

use std::path::{Path, PathBuf};

use crate::error::{Context, Result};

use super::engine::{CompiledSystem, Resolution};
use super::system::{FisKind, FuzzySystem, Variable};
use crate::report::output::StagedDir;
use crate::report::plot::{Figure, Heatmap, Panel, Series, save_figure, save_heatmap};

/// Points per membership-function curve.
const CURVE_POINTS: usize = 601;

/// Each term of `var` sampled on `n` points of its range: `(term, x, mu)`.
/// Sugeno output terms (functions of the inputs, not of the output) are left out.
pub fn membership_curves(var: &Variable, n: usize) -> Vec<(String, Vec<f64>, Vec<f64>)> {
    let [lo, hi] = var.range;
    let n = n.max(2);
    let x: Vec<f64> = (0..n)
        .map(|i| lo + (hi - lo) * i as f64 / (n - 1) as f64)
        .collect();
    var.terms
        .iter()
        .filter_map(|t| {
            let s = t.mf.shape()?;
            Some((
                t.name.clone(),
                x.clone(),
                x.iter().map(|&v| s.eval(v)).collect(),
            ))
        })
        .collect()
}

/// A control surface: output `output` over a grid of the first two inputs
/// (`n` points each across their ranges), every other input at the middle of
/// its range. Returns `(x, y, values)`, values row-major with rows along `y`.
pub fn control_surface(
    sys: &CompiledSystem,
    output: usize,
    n: usize,
) -> crate::Result<(Vec<f64>, Vec<f64>, Vec<f64>)> {
    let def = sys.system();
    let axis = |v: &Variable| -> Vec<f64> {
        let [lo, hi] = v.range;
        (0..n)
            .map(|i| lo + (hi - lo) * i as f64 / (n - 1) as f64)
            .collect()
    };
    let x = axis(&def.inputs[0]);
    let y = if def.inputs.len() > 1 {
        axis(&def.inputs[1])
    } else {
        vec![0.0]
    };
    let mut inputs: Vec<f64> = def.inputs.iter().map(Variable::mid_range).collect();
    let mut outputs = vec![0.0; sys.num_outputs()];
    let mut ws = sys.workspace();
    let mut values = Vec::with_capacity(x.len() * y.len());
    for &yv in &y {
        if inputs.len() > 1 {
            inputs[1] = yv;
        }
        for &xv in &x {
            inputs[0] = xv;
            sys.evaluate(&inputs, &mut outputs, &mut ws)?;
            values.push(outputs[output]);
        }
    }
    Ok((x, y, values))
}

fn axis_label(v: &Variable, units: &str) -> String {
    format!("{} ({units})", v.name)
}

/// Writes into the folder `out` (replacing it whole, never half-written):
/// `membership_functions.{png,svg}` with one panel per variable, and per
/// output `surface_<k>_<name>.{png,svg}`, a heat map over the first two
/// inputs (or a curve when there is one input). `units` names the units of
/// the variables in the axis labels. Returns the files written.
pub fn save_figures(
    system: &FuzzySystem,
    resolution: Resolution,
    out: &Path,
    units: &str,
) -> Result<Vec<PathBuf>> {
    let compiled = CompiledSystem::new(system, resolution)?;
    let staged = StagedDir::new(out)?;
    let dir = staged.path("");
    let mut stems = Vec::new();

    let mut panels = Vec::new();
    for (side, vars) in [("input", &system.inputs), ("output", &system.outputs)] {
        for (i, v) in vars.iter().enumerate() {
            if side == "output" && system.kind == FisKind::Sugeno {
                continue;
            }
            let mut p = Panel::new(
                format!(
                    "{side} {} '{}' on [{}, {}]",
                    i + 1,
                    v.name,
                    v.range[0],
                    v.range[1]
                ),
                axis_label(v, units),
                "degree of membership (0 to 1)",
            );
            for (name, x, y) in membership_curves(v, CURVE_POINTS) {
                p = p.with(Series::new(name, x, y));
            }
            panels.push(p);
        }
    }
    let mut fig = Figure::new(
        format!("Fuzzy system '{}': membership functions", system.name),
        panels,
    );
    fig.panel_height = 320;
    save_figure(&fig, &dir, "membership_functions")?;
    stems.push("membership_functions".to_string());

    let how = match (system.kind, resolution) {
        (FisKind::Sugeno, _) => format!("Sugeno, {}", system.defuzz_method.matlab_name()),
        (_, Resolution::Sampled(n)) => format!(
            "{} defuzzification, {n} samples",
            system.defuzz_method.matlab_name()
        ),
        (_, Resolution::Exact) => format!(
            "{} defuzzification, exact",
            system.defuzz_method.matlab_name()
        ),
    };
    for (o, v) in system.outputs.iter().enumerate() {
        let stem = format!("surface_{}_{}", o + 1, sanitize(&v.name));
        if system.inputs.len() >= 2 {
            let (x, y, values) = control_surface(&compiled, o, 101)?;
            let others = if system.inputs.len() > 2 {
                ", other inputs at mid-range"
            } else {
                ""
            };
            let h = Heatmap {
                title: format!(
                    "'{}': {} over {} and {}{others} ({how})",
                    system.name, v.name, system.inputs[0].name, system.inputs[1].name,
                ),
                x_label: axis_label(&system.inputs[0], units),
                y_label: axis_label(&system.inputs[1], units),
                value_label: axis_label(v, units),
                x,
                y,
                values,
                ..Heatmap::default()
            };
            save_heatmap(&h, &dir, &stem)?;
        } else {
            let (x, _, values) = control_surface(&compiled, o, 401)?;
            let p = Panel::new(
                format!("{} against {}", v.name, system.inputs[0].name),
                axis_label(&system.inputs[0], units),
                axis_label(v, units),
            )
            .with(Series::new(v.name.clone(), x, values));
            save_figure(
                &Figure::new(
                    format!("'{}': control curve of {} ({how})", system.name, v.name),
                    vec![p],
                ),
                &dir,
                &stem,
            )?;
        }
        stems.push(stem);
    }
    let target = staged.commit().context("writing the figures")?;
    Ok(stems
        .iter()
        .flat_map(|s| {
            [
                target.join(format!("{s}.png")),
                target.join(format!("{s}.svg")),
            ]
        })
        .collect())
}

/// A variable name as a file-name fragment.
pub(crate) fn sanitize(name: &str) -> String {
    name.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' {
                c
            } else {
                '_'
            }
        })
        .collect()
}
