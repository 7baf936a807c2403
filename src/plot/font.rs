//! The embedded font: DejaVu Sans, registered once with plotters' pure-Rust (ab_glyph) text
//! path, so rendering never depends on system fonts or fontconfig.

use std::sync::OnceLock;

use plotters::style::{register_font, FontStyle};

use super::error::PlotError;

/// Family name under which the embedded font is registered (plotters' default family).
pub(crate) const FAMILY: &str = "sans-serif";

static FONT_BYTES: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");

/// Registers the embedded font (first call only); later calls return the cached outcome.
pub(crate) fn ensure_font() -> Result<(), PlotError> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok =
        *REGISTERED.get_or_init(|| register_font(FAMILY, FontStyle::Normal, FONT_BYTES).is_ok());
    if ok {
        Ok(())
    } else {
        Err(PlotError::Render(
            "the embedded font DejaVuSans.ttf could not be parsed".into(),
        ))
    }
}
