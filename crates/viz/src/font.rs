//! The one font loader of the plots and figures: the shipped DejaVu Sans
//! (`assets/fonts/DejaVuSans.ttf`, Bitstream Vera license in `assets/fonts/DejaVuSans-LICENSE.txt`),
//! embedded in the binary and registered once per process as plotters' `sans-serif` family
//! (normal and bold), so no system font and no file at run time is needed.

use plotters::style::FontStyle;
use std::sync::OnceLock;

/// The family name every plot and figure draws its text with.
pub const FAMILY: &str = "sans-serif";

/// The shipped font (DejaVu Sans).
static FONT: &[u8] = include_bytes!("../../../assets/fonts/DejaVuSans.ttf");

/// Why the shipped font cannot be used: plotters does not take it as a font (a damaged asset).
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
#[error("the shipped font assets/fonts/DejaVuSans.ttf is not a valid font")]
pub struct FontError;

/// Registers the shipped font for [`FAMILY`] (once per process; later calls return the first
/// result).
pub fn register() -> Result<(), FontError> {
    static DONE: OnceLock<Result<(), FontError>> = OnceLock::new();
    *DONE.get_or_init(|| {
        for style in [FontStyle::Normal, FontStyle::Bold] {
            plotters::style::register_font(FAMILY, style, FONT).map_err(|_| FontError)?;
        }
        Ok(())
    })
}
