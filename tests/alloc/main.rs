//! The allocation tests: hot paths (a fuzzy evaluation, a control step, a
//! reference evaluation, a step of the closed loop) allocate nothing. They
//! live in their own binary because its global allocator counts every
//! allocation (per thread, so parallel tests do not see each other's).
//!
//! A new hot path gets its test here, in the module of its `src/` module.

mod counting_allocator;

mod control;
mod fuzzy;
mod sim;
mod trajectory;
