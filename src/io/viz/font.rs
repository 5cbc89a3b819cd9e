//! The bundled font: DejaVu Sans (Bitstream Vera licence, in
//! `assets/fonts/DejaVu-LICENSE`), compiled into the binary, so that
//! plots carry text on a machine without system fonts.

/// The family name plots ask for.
pub const FAMILY: &str = "sans-serif";

static DEJAVU_SANS: &[u8] = include_bytes!("../../../assets/fonts/DejaVuSans.ttf");

/// Registers the bundled font with plotters (once; later calls do nothing).
pub fn register() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        // The bytes are a valid TrueType file compiled in; a failure would
        // be a broken build, which the chart tests catch.
        let _ =
            plotters::style::register_font(FAMILY, plotters::style::FontStyle::Normal, DEJAVU_SANS);
    });
}
