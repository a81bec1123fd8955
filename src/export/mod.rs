//! The wrist in other tools' standards, built from a scenario:
//!
//! - [`fmu`]: FMI 2.0 co-simulation units, the plant (the full model with its
//!   actuator limits, friction and integrator) and the controller (any of
//!   spw's laws on its estimate), run by FMPy, Simulink's FMU Import block,
//!   OpenModelica and other masters (docs/cosimulation.md);
//! - [`mjcf`]: the wrist as a MuJoCo model, its ten bodies with the full
//!   model's masses and inertias and its three loops closed by equality
//!   constraints.
//!
//! These add no physics: the FMUs step spw's own models, the MJCF writes
//! spw's own geometry and inertias.

pub mod fmu;
pub mod mjcf;
