//! What a run leaves behind: files written whole or not at all, tables and figures.

pub mod compare;
pub mod figures;
pub mod font;
pub mod html;
pub mod metrics;
pub mod model_error;
pub mod output;
pub mod plot;
pub mod run;
pub mod surface;
pub mod workspace;
