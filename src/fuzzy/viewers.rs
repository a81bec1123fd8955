//! Figures of MATLAB's viewers: the Rule Viewer at one input vector
//! (`ruleview`) and the control surface in 3D (`gensurf`), drawn from the
//! library's data ([`RuleView`], [`control_surface`]) by `crate::report`.

use std::path::{Path, PathBuf};

use super::engine::CompiledSystem;
use super::figures::{control_surface, membership_curves};
use super::rule_view::RuleView;
use super::system::{FisKind, FuzzySystem};
use crate::error::{Error, Result};
use crate::report::output::StagedDir;
use crate::report::plot::{Figure, Panel, Series, save_figure};
use crate::report::surface::{Surface, save_surface as draw_surface};

/// The most rule sets drawn on one output panel (the strongest ones).
const MAX_RULE_SETS: usize = 6;

fn report_error(what: &str) -> impl Fn(Error) -> Error + '_ {
    move |e| e.context(what)
}

/// The Rule Viewer as a figure: one panel per input (its terms, the input
/// value dashed) and one per output (the implied set of each of the
/// strongest firing rules, the aggregate, the crisp value dashed; for
/// Sugeno, each rule's output as a stem as high as its firing strength).
/// Writes `rules.png` and `rules.svg` into `out` (replaced whole).
pub fn save_rule_view(
    system: &FuzzySystem,
    view: &RuleView,
    out: &Path,
    units: &str,
) -> Result<Vec<PathBuf>> {
    let mut panels = Vec::new();
    for (i, v) in system.inputs.iter().enumerate() {
        let x = view.inputs[i];
        let mut p = Panel::new(
            format!("input {} '{}' = {x}", i + 1, v.name),
            format!("{} ({units})", v.name),
            "degree of membership (0 to 1)",
        );
        for (name, xs, ys) in membership_curves(v, 401) {
            p = p.with(Series::new(name, xs, ys));
        }
        p = p.with(Series::dashed(
            format!("{} = {x}", v.name),
            vec![x, x],
            vec![0.0, 1.0],
        ));
        panels.push(p);
    }
    for (o, out_view) in view.outputs.iter().enumerate() {
        let name = &out_view.name;
        let mut p = Panel::new(
            format!(
                "output {} '{name}' = {} ({}, {})",
                o + 1,
                out_view.value,
                view.defuzzification,
                view.resolution
            ),
            format!("{name} ({units})"),
            "degree of membership (0 to 1)",
        );
        let mut order: Vec<usize> = (0..view.rules.len())
            .filter(|&r| view.rules[r].firing > 0.0)
            .collect();
        order.sort_by(|&a, &b| view.rules[b].firing.total_cmp(&view.rules[a].firing));
        order.truncate(MAX_RULE_SETS);
        order.sort_unstable();
        if system.kind == FisKind::Mamdani {
            // Underneath, so that the rule sets stay visible on top of it.
            p = p.with(Series::new(
                "aggregate",
                out_view.x.clone(),
                out_view.aggregate.clone(),
            ));
        }
        for &r in &order {
            let rule = &view.rules[r];
            match system.kind {
                FisKind::Mamdani => {
                    if let Some(set) = &rule.implied[o] {
                        p = p.with(Series::new(
                            format!("rule {} (firing {:.3})", rule.rule, rule.firing),
                            out_view.x.clone(),
                            set.clone(),
                        ));
                    }
                }
                FisKind::Sugeno => {
                    if let Some(z) = rule.sugeno_output[o] {
                        p = p.with(Series::new(
                            format!("rule {}: z = {z:.4} (firing {:.3})", rule.rule, rule.firing),
                            vec![z, z],
                            vec![0.0, rule.firing],
                        ));
                    }
                }
            }
        }
        let y = out_view.value;
        p = p.with(Series::dashed(
            format!("{name} = {y:.6}"),
            vec![y, y],
            vec![0.0, 1.0],
        ));
        panels.push(p);
    }
    let inputs: Vec<String> = view
        .input_names
        .iter()
        .zip(&view.inputs)
        .map(|(n, x)| format!("{n} = {x}"))
        .collect();
    let mut fig = Figure::new(
        format!("Rule viewer of '{}' at {}", system.name, inputs.join(", ")),
        panels,
    );
    fig.panel_height = 320;
    let staged = StagedDir::new(out).map_err(report_error("the rule viewer"))?;
    save_figure(&fig, &staged.path(""), "rules").map_err(report_error("the rule viewer"))?;
    let target = staged.commit().map_err(report_error("the rule viewer"))?;
    Ok(vec![target.join("rules.png"), target.join("rules.svg")])
}

/// The control surface of every output over the first two inputs (`grid`
/// points each, other inputs at the middle of their range) in 3D, as
/// MATLAB's `gensurf` draws it: `surface3d_<k>_<name>.{png,svg}` in `out`
/// (replaced whole).
pub fn save_surface(
    sys: &CompiledSystem,
    grid: usize,
    out: &Path,
    units: &str,
) -> Result<Vec<PathBuf>> {
    let def = sys.system();
    if def.inputs.len() < 2 {
        return Err(Error::Input(format!(
            "the system '{}' has one input: a surface needs two (spw fuzzy plot draws its control curve)",
            def.name
        )));
    }
    if !(2..=401).contains(&grid) {
        return Err(Error::invalid(
            "grid",
            grid,
            "between 2 and 401 points per input",
        ));
    }
    let staged = StagedDir::new(out).map_err(report_error("the surface"))?;
    let mut stems = Vec::new();
    for (o, v) in def.outputs.iter().enumerate() {
        let (x, y, values) = control_surface(sys, o, grid)?;
        let others = if def.inputs.len() > 2 {
            ", other inputs at mid-range"
        } else {
            ""
        };
        let s = Surface {
            title: format!(
                "'{}': {} over {} and {}{others}",
                def.name, v.name, def.inputs[0].name, def.inputs[1].name
            ),
            x_label: format!("{} ({units})", def.inputs[0].name),
            y_label: format!("{} ({units})", def.inputs[1].name),
            z_label: format!("{} ({units})", v.name),
            x,
            y,
            values,
        };
        let stem = format!("surface3d_{}_{}", o + 1, super::figures::sanitize(&v.name));
        draw_surface(&s, &staged.path(""), &stem).map_err(report_error("the surface"))?;
        stems.push(stem);
    }
    let target = staged.commit().map_err(report_error("the surface"))?;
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
