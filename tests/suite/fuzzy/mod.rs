//! The fuzzy engine (`src/fuzzy`): membership functions, operators and
//! defuzzification against MATLAB's formulas, the `.fis` reader and writer,
//! the default self-tuning system, and `spw fuzzy` on the command line.
//! `support` is an independent plain re-implementation of MATLAB's
//! definitions that the other modules hold the engine against.

mod cli;
mod conformance;
pub(crate) mod continuous;
mod default;
mod fis;
mod matlab;
mod membership;
mod methods;
mod property;
mod support;
mod tolerance;
