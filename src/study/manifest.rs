//! `study.json`: what a study output holds, enough to summarise and draw it
//! again without the study file (`spw sweep merge` works from it). It holds
//! nothing about which part of the study a folder has, so the shards of a
//! study and the whole study write the same manifest.

use crate::error::{Context, Result};
use serde::{Deserialize, Serialize};
use toml::Value;

use super::draw::Variation;
use super::spec::{GridAxis, ReportSettings, Study, grid_values};

/// One compared controller.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ControllerInfo {
    pub label: String,
    /// The controller's own short name.
    pub name: String,
    /// Units of `K_P` and `K_D`.
    pub gain_units: [String; 2],
    /// Its resolved `[controller]` table: kind and every setting.
    pub controller: toml::Table,
}

/// The description of a study's output.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    pub study: String,
    pub description: Option<String>,
    /// [`Study::fingerprint`].
    pub fingerprint: String,
    pub spw_version: String,
    pub seed: u64,
    pub draws: Option<usize>,
    /// Runs of the whole study.
    pub runs: usize,
    pub controllers: Vec<ControllerInfo>,
    pub grid: Vec<GridAxis>,
    pub vary: Vec<Variation>,
    pub report: ReportSettings,
}

impl Manifest {
    pub fn of(study: &Study) -> Result<Manifest> {
        Ok(Manifest {
            study: study.name.clone(),
            description: study.description.clone(),
            fingerprint: study.fingerprint()?,
            spw_version: env!("CARGO_PKG_VERSION").to_string(),
            seed: study.seed,
            draws: study.draws,
            runs: study.run_count(),
            controllers: study
                .controllers
                .iter()
                .map(|c| ControllerInfo {
                    label: c.label.clone(),
                    name: c.name.clone(),
                    gain_units: [c.gain_units.0.clone(), c.gain_units.1.clone()],
                    controller: c.table.clone(),
                })
                .collect(),
            grid: study.grid.clone(),
            vary: study.vary.clone(),
            report: study.report.clone(),
        })
    }

    /// Reads a `study.json`.
    pub fn from_json(text: &str) -> Result<Manifest> {
        serde_json::from_str(text).context("not a study manifest (study.json)")
    }

    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("a manifest serialises") + "\n"
    }

    pub fn grid_size(&self) -> usize {
        self.grid.iter().map(|g| g.values.len()).product()
    }

    /// Cases: grid points x controllers, numbered `g C + c`.
    pub fn case_count(&self) -> usize {
        self.grid_size() * self.controllers.len()
    }

    /// The value of each grid at grid point `g` (the first grid varies slowest).
    pub fn grid_values(&self, g: usize) -> Vec<&Value> {
        grid_values(&self.grid, g)
    }

    /// The `runs.csv` columns of the varied values.
    pub fn varied_columns(&self) -> Vec<String> {
        self.vary.iter().flat_map(Variation::columns).collect()
    }
}
