//! The one typeface of every figure, compiled into the binary.
//!
//! plotters' `ab_glyph` text path looks fonts up by family name in a
//! process-wide table and never falls back to system fonts, so a figure drawn
//! with an unregistered family comes out with no text at all. Embedding DejaVu
//! Sans (licence: `assets/fonts/LICENSE-DejaVu.txt`) makes figures identical on
//! every machine, including ones with no fonts installed.

use std::sync::OnceLock;

use crate::error::Result;
use plotters::style::{FontStyle, register_font};

/// The family name figures ask for. SVG viewers resolve the same generic
/// name to their own sans-serif face, which keeps SVG text selectable.
pub const FAMILY: &str = "sans-serif";

static DEJAVU_SANS: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");

/// Registers the embedded face for [`FAMILY`] (every style falls back to it),
/// once per process; later calls only report the outcome of the first.
pub fn ensure_registered() -> Result<()> {
    static REGISTERED: OnceLock<Result<(), String>> = OnceLock::new();
    REGISTERED
        .get_or_init(|| {
            register_font(FAMILY, FontStyle::Normal, DEJAVU_SANS)
                .map_err(|_| "the embedded DejaVu Sans font could not be parsed".to_string())
        })
        .clone()
        .map_err(|e| crate::Error::Drawing(format!("font: {e}")))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn embedded_font_registers_and_is_usable() {
        ensure_registered().unwrap();
        ensure_registered().unwrap();
        let font = plotters::style::FontDesc::new(FAMILY.into(), 20.0, FontStyle::Normal);
        let (w, h) = font
            .box_size("Hello")
            .expect("registered family must lay out");
        assert!(w > 20 && h > 5, "layout {w}x{h}");
    }
}
