//! `spw fuzzy eval | rules | show | plot | surface`: fuzzy inference systems
//! for people.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use clap::Subcommand;
use spw::fuzzy::{
    CompiledSystem, FuzzySystem, MATLAB_SAMPLES, Resolution, default_self_tuning,
    load_fis_with_warnings, rule_view, save_figures, save_rule_view, save_surface,
};

#[derive(Subcommand)]
pub enum FuzzyCommand {
    /// Evaluate a system at one input vector and print every output by name.
    Eval {
        /// A MATLAB .fis file, or `default` for the built-in self-tuning system.
        file: String,
        /// One value per input, in the system's order.
        #[arg(allow_negative_numbers = true, required = true)]
        values: Vec<f64>,
        /// Sample points of each Mamdani output range (MATLAB's NumSamplePoints); 0 = exact.
        #[arg(long, default_value_t = MATLAB_SAMPLES)]
        samples: usize,
        /// One JSON object: {"outputs":{name:value},"values":[...],"warnings":[...]}.
        #[arg(long)]
        json: bool,
    },
    /// MATLAB's Rule Viewer at one input vector: each rule's antecedent
    /// degrees and firing strength, the implied and aggregated output sets,
    /// the crisp outputs; as text, JSON, or a figure (PNG and SVG).
    Rules {
        /// A MATLAB .fis file, or `default` for the built-in self-tuning system.
        file: String,
        /// One value per input, in the system's order.
        #[arg(allow_negative_numbers = true, required = true)]
        values: Vec<f64>,
        /// Sample points of each Mamdani output range; 0 = exact.
        #[arg(long, default_value_t = MATLAB_SAMPLES)]
        samples: usize,
        /// Print the whole data (sets included) as one JSON object.
        #[arg(long)]
        json: bool,
        /// Also write rules.png and rules.svg into this folder (replaced whole).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Print the system in words: variables, terms, membership functions, rules.
    Show {
        /// A MATLAB .fis file, or `default` for the built-in self-tuning system.
        file: String,
    },
    /// Figures (PNG and SVG) of every variable's membership functions and of
    /// each output's control surface over the first two inputs.
    Plot {
        /// A MATLAB .fis file, or `default` for the built-in self-tuning system.
        file: String,
        /// Output folder (replaced whole).
        #[arg(long, default_value = "out/fuzzy")]
        out: PathBuf,
        /// Sample points of each Mamdani output range for the surfaces; 0 = exact.
        #[arg(long, default_value_t = MATLAB_SAMPLES)]
        samples: usize,
    },
    /// The control surface of each output over two inputs as a 3D figure
    /// (as MATLAB's gensurf draws it), PNG and SVG.
    Surface {
        /// A MATLAB .fis file, or `default` for the built-in self-tuning system.
        file: String,
        /// Output folder (replaced whole).
        #[arg(long, default_value = "out/fuzzy_surface")]
        out: PathBuf,
        /// Grid points along each input (gensurf's default is 15; 31 draws smoother).
        #[arg(long, default_value_t = 31)]
        grid: usize,
        /// Sample points of each Mamdani output range; 0 = exact.
        #[arg(long, default_value_t = MATLAB_SAMPLES)]
        samples: usize,
    },
}

/// The system named on the command line; what the reader accepted but warns
/// about goes to standard error.
pub fn load(file: &str) -> Result<FuzzySystem> {
    if file == "default" {
        return Ok(default_self_tuning());
    }
    let (system, warnings) = load_fis_with_warnings(Path::new(file))?;
    for w in warnings {
        eprintln!("warning: {file}: {w}");
    }
    Ok(system)
}

fn compile(file: &str, samples: usize) -> Result<(FuzzySystem, CompiledSystem)> {
    let system = load(file)?;
    let resolution = Resolution::from_samples(samples).context("--samples")?;
    let compiled =
        CompiledSystem::new(&system, resolution).with_context(|| format!("compiling {file}"))?;
    Ok((system, compiled))
}

fn check_count(system: &FuzzySystem, values: &[f64]) -> Result<()> {
    if values.len() != system.inputs.len() {
        let names: Vec<&str> = system.inputs.iter().map(|v| v.name.as_str()).collect();
        bail!(
            "the system '{}' takes {} inputs ({}), got {} values",
            system.name,
            names.len(),
            names.join(", "),
            values.len()
        );
    }
    Ok(())
}

/// Every digit of the double, in exponent form when tiny or huge.
fn number(y: f64) -> String {
    if y == 0.0 || (1e-4..1e15).contains(&y.abs()) {
        format!("{y}")
    } else {
        format!("{y:e}")
    }
}

fn units(file: &str) -> &'static str {
    // The default system's variables are normalised (E = k_e e, K_P = K_P0 + g_p dKp).
    if file == "default" {
        "dimensionless"
    } else {
        "units of the .fis file"
    }
}

pub fn run(cmd: FuzzyCommand) -> Result<()> {
    match cmd {
        FuzzyCommand::Eval {
            file,
            values,
            samples,
            json,
        } => {
            let (system, compiled) = compile(&file, samples)?;
            check_count(&system, &values)?;
            let warnings: Vec<String> = compiled
                .out_of_range(&values)
                .map(|w| w.to_string())
                .collect();
            let outputs = compiled.eval(&values)?;
            if json {
                let named: serde_json::Map<String, serde_json::Value> = system
                    .outputs
                    .iter()
                    .zip(&outputs)
                    .map(|(v, y)| (v.name.clone(), serde_json::json!(y)))
                    .collect();
                let reply = serde_json::json!({
                    "outputs": named,
                    "values": outputs,
                    "warnings": warnings,
                });
                say!("{reply}");
            } else {
                for w in &warnings {
                    eprintln!("warning: {w}");
                }
                for (v, y) in system.outputs.iter().zip(outputs) {
                    say!("{} = {}", v.name, number(y));
                }
            }
            Ok(())
        }
        FuzzyCommand::Rules {
            file,
            values,
            samples,
            json,
            out,
        } => {
            let (system, compiled) = compile(&file, samples)?;
            check_count(&system, &values)?;
            let view = rule_view(&compiled, &values, 0)?;
            if json {
                say!("{}", serde_json::to_string(&view)?);
            } else {
                for w in &view.out_of_range {
                    eprintln!("warning: {w}");
                }
                print!("{view}");
            }
            if let Some(dir) = out {
                for path in save_rule_view(&system, &view, &dir, units(&file))? {
                    eprintln!("wrote {}", path.display());
                }
            }
            Ok(())
        }
        FuzzyCommand::Show { file } => {
            print!("{}", load(&file)?.describe());
            Ok(())
        }
        FuzzyCommand::Plot { file, out, samples } => {
            let system = load(&file)?;
            let resolution = Resolution::from_samples(samples).context("--samples")?;
            for path in save_figures(&system, resolution, &out, units(&file))? {
                say!("wrote {}", path.display());
            }
            Ok(())
        }
        FuzzyCommand::Surface {
            file,
            out,
            grid,
            samples,
        } => {
            let (_, compiled) = compile(&file, samples)?;
            for path in save_surface(&compiled, grid, &out, units(&file))? {
                say!("wrote {}", path.display());
            }
            Ok(())
        }
    }
}
