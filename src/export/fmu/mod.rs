//! FMI 2.0 co-simulation units of the wrist (the plant) and of its
//! controller, as the paper's ADAMS + Simulink workflow exchanges them:
//! torques one way, joint states the other, every control period.
//!
//! An FMU is a zip of `modelDescription.xml`, the shared library
//! `binaries/linux64/<modelIdentifier>.so` (the `spw-fmu` crate: one library
//! for both parts, thin C functions over [`unit::Unit`]) and `resources/`:
//! `spw.toml` (the part, the scenario's sections it needs, the reference's
//! start) and the controller's `.fis` file. The unit rebuilds its variable
//! list from `spw.toml` with the same code that wrote the description, and
//! refuses a GUID that is not the hash of that description.
//!
//! docs/cosimulation.md shows how to run them.

pub mod description;
pub mod unit;
pub mod variables;

use std::io::Write as _;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use toml::{Table, Value as Toml};

pub use description::{Experiment, ModelDescription};
pub use unit::{Phase, Snapshot, Unit};
pub use variables::{Initial, Part, Variable, variables};

use crate::control::config::ControllerConfig;
use crate::error::{Error, Result};
use crate::fuzzy::{default_self_tuning, write_fis};
use crate::report::output::atomic_write;
use crate::scenario::Scenario;

/// The unit's own file in `resources/`.
pub const PACKAGE_FILE: &str = "spw.toml";

/// The file name of the default tuning system when the scenario names none.
pub const DEFAULT_FIS: &str = "default_self_tuning.fis";

/// The scenario sections a unit keeps (the reference and the output folder
/// are the master's business).
const SECTIONS: [&str; 6] = [
    "name",
    "mechanism",
    "plant",
    "estimate",
    "controller",
    "sim",
];

/// A file packed in `resources/`: its name and bytes.
pub type PackedFile = (String, Vec<u8>);

/// What `resources/spw.toml` holds.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Package {
    pub part: Part,
    /// The spw version that wrote it.
    pub spw: String,
    pub initial: Initial,
    /// The scenario's sections the unit needs, every key resolved; its
    /// `controller.fis` names a file in `resources/`.
    pub scenario: Table,
}

impl Package {
    /// The package of one part of a scenario; with the `.fis` file it needs
    /// packed beside it (its name in `resources/` and its text).
    pub fn new(scenario: &Scenario, part: Part) -> Result<(Package, Option<PackedFile>)> {
        let initial = Initial::from_scenario(scenario)?;
        let mut table = scenario.resolved_table()?;
        table.retain(|k, _| SECTIONS.contains(&k));
        let mut fis = None;
        if let (Part::Controller, ControllerConfig::FuzzyComputedTorque(c)) =
            (part, &scenario.controller)
        {
            let (name, bytes) = match &c.fis {
                Some(rel) => {
                    let path = scenario.base_dir.join(rel);
                    let bytes = std::fs::read(&path).map_err(|e| {
                        Error::invalid(
                            "controller.fis",
                            rel.display(),
                            format!("cannot read {}: {e}", path.display()),
                        )
                    })?;
                    let name = rel
                        .file_name()
                        .map(|n| n.to_string_lossy().into_owned())
                        .filter(|n| n != PACKAGE_FILE)
                        .unwrap_or_else(|| "controller.fis".into());
                    (name, bytes)
                }
                None => (
                    DEFAULT_FIS.to_string(),
                    write_fis(&default_self_tuning()).into_bytes(),
                ),
            };
            if let Some(Toml::Table(ctrl)) = table.get_mut("controller") {
                ctrl.insert("fis".into(), Toml::String(name.clone()));
            }
            fis = Some((name, bytes));
        }
        Ok((
            Package {
                part,
                spw: env!("CARGO_PKG_VERSION").to_string(),
                initial,
                scenario: table,
            },
            fis,
        ))
    }

    /// The scenario the package describes, its files in `resources`.
    pub fn scenario(&self, resources: &Path) -> Result<Scenario> {
        Scenario::from_table(&self.scenario, resources)
    }

    /// The unit's model description (variables, XML, GUID).
    pub fn description(&self, resources: &Path) -> Result<ModelDescription> {
        let scenario = self.scenario(resources)?;
        let vars = variables(&scenario, self.part, &self.initial)?;
        Ok(ModelDescription::new(
            self.part,
            vars,
            &Experiment {
                scenario: scenario.name.clone(),
                stop_time: self.initial.duration,
                step: 1.0 / scenario.sim.control_rate,
            },
        ))
    }

    pub fn to_toml_string(&self) -> Result<String> {
        toml::to_string(self).map_err(|e| Error::Input(format!("cannot write {PACKAGE_FILE}: {e}")))
    }
}

/// Reads `resources/spw.toml`.
pub fn read_package(resources: &Path) -> Result<Package> {
    let path = resources.join(PACKAGE_FILE);
    let text = std::fs::read_to_string(&path).map_err(|e| {
        Error::Input(format!(
            "cannot read {} (is the resource location that of an spw FMU?): {e}",
            path.display()
        ))
    })?;
    toml::from_str(&text).map_err(|e| Error::Input(format!("{}: {e}", path.display())))
}

/// The shared library of the `spw-fmu` crate as cargo names it.
pub const LIBRARY_NAME: &str = "libspw_fmu.so";

/// Where `spw export fmu` looks for the shared library when not told:
/// beside the running executable (cargo puts both in `target/release/`).
pub fn default_library() -> Option<PathBuf> {
    let exe = std::env::current_exe().ok()?;
    let candidate = exe.parent()?.join(LIBRARY_NAME);
    candidate.is_file().then_some(candidate)
}

/// Writes the FMU of one part of a scenario to `out` (through a temporary
/// file beside it, renamed at the end), with the shared library `library`.
pub fn write_fmu(
    scenario: &Scenario,
    part: Part,
    library: &Path,
    out: &Path,
) -> Result<ModelDescription> {
    let (package, fis) = Package::new(scenario, part)?;
    let io = |what: &str, e: std::io::Error| Error::Input(format!("{what}: {e}"));
    let binary = std::fs::read(library).map_err(|e| {
        io(
            &format!("cannot read the FMU library {}", library.display()),
            e,
        )
    })?;
    if !binary.starts_with(b"\x7fELF") {
        return Err(Error::Input(format!(
            "{} is not a shared library (ELF)",
            library.display()
        )));
    }
    // The description is computed as the unit will compute it: from the
    // package, with the .fis file in place (a scratch resources folder).
    let scratch = scratch_dir()?;
    let result = (|| {
        std::fs::write(scratch.join(PACKAGE_FILE), package.to_toml_string()?)
            .map_err(|e| io("writing a scratch copy of the resources", e))?;
        if let Some((name, bytes)) = &fis {
            std::fs::write(scratch.join(name), bytes)
                .map_err(|e| io("writing a scratch copy of the resources", e))?;
        }
        package.description(&scratch)
    })();
    let _ = std::fs::remove_dir_all(&scratch);
    let description = result?;

    let bytes = zip_fmu(
        &description,
        part,
        &binary,
        &package.to_toml_string()?,
        fis.as_ref(),
    )
    .map_err(|e| Error::Input(format!("writing {}: {e}", out.display())))?;
    atomic_write(out, &bytes).map_err(|e| Error::Input(format!("{e:#}")))?;
    Ok(description)
}

/// The FMU's bytes: the description, the library under its model
/// identifier's name, and the resources.
fn zip_fmu(
    description: &ModelDescription,
    part: Part,
    binary: &[u8],
    package: &str,
    fis: Option<&PackedFile>,
) -> zip::result::ZipResult<Vec<u8>> {
    let mut buf = std::io::Cursor::new(Vec::with_capacity(binary.len() / 2));
    let mut zip = zip::ZipWriter::new(&mut buf);
    let options = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated);
    let mut add = |name: &str, bytes: &[u8], mode: u32| -> zip::result::ZipResult<()> {
        zip.start_file(name, options.unix_permissions(mode))?;
        zip.write_all(bytes)?;
        Ok(())
    };
    add("modelDescription.xml", description.xml.as_bytes(), 0o644)?;
    add(
        &format!("binaries/linux64/{}.so", part.model_identifier()),
        binary,
        0o755,
    )?;
    add(
        &format!("resources/{PACKAGE_FILE}"),
        package.as_bytes(),
        0o644,
    )?;
    if let Some((name, bytes)) = fis {
        add(&format!("resources/{name}"), bytes, 0o644)?;
    }
    zip.finish()?;
    Ok(buf.into_inner())
}

/// A fresh private folder under the system's temporary folder.
fn scratch_dir() -> Result<PathBuf> {
    let base = std::env::temp_dir();
    for n in 0..1000u32 {
        let dir = base.join(format!("spw-fmu-{}-{n}", std::process::id()));
        match std::fs::create_dir(&dir) {
            Ok(()) => return Ok(dir),
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => continue,
            Err(e) => {
                return Err(Error::Input(format!(
                    "cannot create a scratch folder in {}: {e}",
                    base.display()
                )));
            }
        }
    }
    Err(Error::Input(format!(
        "cannot create a scratch folder in {}",
        base.display()
    )))
}
