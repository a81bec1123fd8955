//! spw: exact kinematics, dynamics, fuzzy computed-torque control and
//! simulation of the 3-RSR spheroid parallel wrist.
//!
//! The conventions (frames, angle sign, working mode, both dynamics models)
//! are those of `docs/model.md`. Units are SI and radians throughout.

pub mod control;
pub mod dynamics;
pub mod error;
pub mod eval;
pub mod export;
pub mod fuzzy;
pub mod kinematics;
pub mod mechanism;
pub mod report;
pub mod scenario;
pub mod sim;
pub mod study;
pub mod trajectory;

pub use error::{Error, Result};
pub use mechanism::{Mechanism, MechanismConfig, MechanismParams, Payload};
