//! The `spw` command end to end (the binary run as a user runs it): the
//! kinematics commands and `spw eval`, and `spw simulate` with its files.
//! Commands whose logic has its own module (fuzzy, study) test their CLI there.

mod kinematics;
mod simulate;
