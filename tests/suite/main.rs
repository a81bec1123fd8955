//! The integration tests, in one binary (one link instead of twenty on a
//! 2-core machine). Each module mirrors a module of `src/` and says in its
//! header what it proves; a new test goes into the module of the code it
//! checks. Tests that pin a defect found once go into `regression`, named
//! after the defect. The allocation tests are a binary of their own
//! (`tests/alloc`), since they replace the global allocator.

mod adaptive;
mod cli;
mod control;
mod dynamics;
mod eval;
mod export;
mod fast_path;
mod fuzz;
mod fuzzy;
mod kinematics;
mod readme;
mod regression;
mod regressor;
mod report;
mod scenario;
mod sim;
mod study;
mod trajectory;
