//! `spw model-error`: the lumped estimate against the full model along the
//! scenario's reference motion.

use std::fmt::Write as _;
use std::path::PathBuf;

use anyhow::Result;
use clap::Args;
use spw::dynamics::FullModel;
use spw::dynamics::model_error::{ModelErrorSample, model_error_along, stats};
use spw::report::output::StagedDir;
use spw::report::plot::{Figure, Panel, Series, save_figure};

use super::simulate::load_scenario;

#[derive(Args)]
pub struct ModelErrorArgs {
    /// Scenario file whose plant, estimate and trajectory are compared (default: the paper's experiment).
    file: Option<PathBuf>,
    /// Output folder (default: out/model-error/).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Sampling step along the trajectory, s.
    #[arg(long, default_value_t = 0.001)]
    step: f64,
}

/// Picks one relative error out of a sample.
type Pick = fn(&ModelErrorSample) -> f64;

pub fn model_error(a: ModelErrorArgs) -> Result<()> {
    anyhow::ensure!(
        a.step.is_finite() && a.step > 0.0,
        "--step must be a positive number of seconds, got {}",
        a.step
    );
    let scenario = load_scenario(a.file.as_deref())?;
    let plant = FullModel::new(scenario.plant_mechanism()?);
    let estimate = scenario.estimate_model()?;
    let motion = scenario
        .trajectory
        .build(&scenario.nominal_mechanism()?, &scenario.base_dir)?;
    let samples = model_error_along(&plant, estimate.as_ref(), motion.as_ref(), a.step)?;
    let target = a.out.unwrap_or_else(|| PathBuf::from("out/model-error"));
    let dir = StagedDir::new(&target)?;
    let mut csv = String::from(
        "t,mass_matrix,velocity_product,gravity,torque,tau_full_1,tau_full_2,tau_full_3,tau_est_1,tau_est_2,tau_est_3\n",
    );
    for s in &samples {
        let (r, e) = (s.torque_reference, s.torque_estimate);
        writeln!(
            csv,
            "{},{},{},{},{},{},{},{},{},{},{}",
            s.t,
            s.mass_matrix,
            s.velocity_product,
            s.gravity,
            s.torque,
            r.x,
            r.y,
            r.z,
            e.x,
            e.y,
            e.z
        )?;
    }
    dir.write("model_error.csv", csv.as_bytes())?;
    let series = |label: &str, f: fn(&ModelErrorSample) -> f64| Series {
        label: label.into(),
        x: samples.iter().map(|s| s.t).collect(),
        y: samples.iter().map(|s| 100.0 * f(s)).collect(),
        dashed: false,
    };
    let fig = Figure {
        title: format!("Lumped estimate against the full model, {}", scenario.name),
        panels: vec![
            Panel {
                title: "relative error of M, g and the torque of the desired motion".into(),
                x_label: "time t [s]".into(),
                y_label: "relative error [%]".into(),
                series: vec![
                    series("M (Frobenius)", |s| s.mass_matrix),
                    series("g", |s| s.gravity),
                    series("tau = M qdd + c + g", |s| s.torque),
                ],
                ..Panel::default()
            },
            Panel {
                title: "relative error of c = C(q, qd) qd".into(),
                x_label: "time t [s]".into(),
                y_label: "relative error [%]".into(),
                series: vec![series("c", |s| s.velocity_product)],
                ..Panel::default()
            },
        ],
        width: 1000,
        panel_height: 320,
    };
    save_figure(&fig, &dir.path(""), "model_error")?;
    let written = dir.commit()?;
    say!(
        "{} estimate against the full model (the plant), along the {} trajectory, {} samples:",
        match scenario.estimate.model {
            spw::dynamics::ModelKind::Lumped => "lumped",
            spw::dynamics::ModelKind::Full => "full",
        },
        scenario.trajectory.kind(),
        samples.len()
    );
    say!("| quantity | max relative error | RMS relative error |");
    say!("|---|---|---|");
    let rows: [(&str, Pick); 4] = [
        ("M", |s| s.mass_matrix),
        ("c", |s| s.velocity_product),
        ("g", |s| s.gravity),
        ("tau of the desired motion", |s| s.torque),
    ];
    for (name, f) in rows {
        let (max, rms) = stats(samples.iter().map(f));
        say!("| {name} | {:.3} % | {:.3} % |", 100.0 * max, 100.0 * rms);
    }
    say!("wrote {}", written.display());
    Ok(())
}
