//! Defects found once, each pinned by a test named after it (what went
//! wrong, not the fix), so that it cannot come back unseen. One file per
//! area of `src/`; a new regression test goes into the file of its area.

mod eval;
mod fuzzy;
mod kinematics;
mod output;
mod scenario;
mod sim;
mod study;
mod trajectory;
mod workspace;
