//! A general fuzzy inference engine, compatible with MATLAB's Fuzzy Logic
//! Toolbox: Mamdani and Sugeno systems with any number of inputs and outputs,
//! MATLAB's membership functions, operators and defuzzification methods, and
//! its `.fis` text files (read and written). The paper's self-adaption PD
//! controller (section III, Fig. 6) runs on this engine; the controller
//! itself lives elsewhere.
//!
//! - [`FuzzySystem`]: the definition (what a `.fis` file holds);
//! - [`CompiledSystem`]: validated and precomputed, evaluated into a caller's
//!   slice with a reusable [`Workspace`], without allocating;
//! - [`read_fis`] / [`write_fis`]: the MATLAB text format;
//! - [`default_self_tuning`]: the default self-tuning system of docs/control.md.
//!
//! Semantics, with the MathWorks pages they follow, are in docs/fuzzy.md.

mod defuzz;
mod engine;
mod exact;
mod figures;
mod fis;
mod membership;
mod poly;
mod quadrature;
mod rule_view;
mod self_tuning;
mod system;
mod viewers;

pub use defuzz::{defuzz_sampled, linspace_into};
pub use engine::{CompiledSystem, MATLAB_SAMPLES, MAX_SAMPLES, Resolution, Workspace};
pub use figures::{control_surface, membership_curves, save_figures};
pub use fis::{
    FisError, FisWarning, load_fis, load_fis_with_warnings, read_fis, read_fis_with_warnings,
    save_fis, write_fis,
};
pub use membership::{MembershipFunction, SHAPE_NAMES, Shape};
pub use rule_view::{OutOfRange, OutputView, RangeWarnings, RuleFiring, RuleView, rule_view};
pub use self_tuning::{TERM_NAMES, default_self_tuning};
pub use system::{
    AggMethod, AndMethod, Connection, DefuzzMethod, FisKind, FuzzySystem, ImpMethod, OrMethod,
    Rule, Term, Variable,
};
pub use viewers::{save_rule_view, save_surface};
