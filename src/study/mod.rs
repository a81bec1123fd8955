//! Studies of many runs: Monte Carlo draws of the plant and grids of
//! controller settings, for one or more controllers compared on the same
//! draws; run in parallel, resumable, splittable into shards; summarised as
//! percentiles and failure counts, drawn as distributions and heat maps; and
//! the tuning of controller settings against an objective over the draws.
//! `docs/studies.md` describes the study file and the outputs.

pub mod bench;
pub mod draw;
pub mod figures;
pub mod manifest;
pub mod merge;
pub mod output;
pub mod paths;
pub mod record;
pub mod run;
pub mod spec;
pub mod summary;
pub mod tune;

pub use manifest::Manifest;
pub use merge::merge;
pub use record::{RunRecord, Status};
pub use run::{PlannedRun, Subset, SweepOptions, SweepResult, sweep};
pub use spec::Study;
pub use summary::Summary;
pub use tune::{TuneResult, tune};
