//! Colours shared by the plots and the animation, and the axes' tick labels. The animation's
//! colours are on the GIF palette's 6x6x6 colour cube (multiples of 51), so that they come out
//! exact.

use plotters::style::RGBColor;

/// Drone j's colour (cycled): blue, orange, green-blue, purple, brown, pink, olive, grey.
pub(crate) const DRONES: [RGBColor; 8] = [
    RGBColor(0, 102, 204),
    RGBColor(255, 102, 0),
    RGBColor(0, 153, 153),
    RGBColor(153, 51, 204),
    RGBColor(153, 102, 51),
    RGBColor(204, 51, 153),
    RGBColor(102, 102, 0),
    RGBColor(102, 102, 102),
];
/// The payload.
pub(crate) const PAYLOAD: RGBColor = RGBColor(0, 153, 0);
/// The reference path.
pub(crate) const REFERENCE: RGBColor = RGBColor(153, 153, 153);
/// Slack cables, divergence, the slack line.
pub(crate) const ALARM: RGBColor = RGBColor(255, 0, 0);
/// Cables when taut.
pub(crate) const CABLE: RGBColor = RGBColor(51, 51, 51);
/// The ground grid of the 3-D view.
pub(crate) const GRID: RGBColor = RGBColor(204, 204, 204);

/// Drone j's colour (0-based).
pub(crate) fn drone(j: usize) -> RGBColor {
    DRONES[j % DRONES.len()]
}

/// An axis tick label: plotters' default for f64 axes (no scientific notation, 1 to 5 decimals),
/// except that a value that prints as zero prints without a sign (a tick at -1e-17, the rounding
/// of a range's step, printed "-0.0").
pub(crate) fn tick(v: &f64) -> String {
    let s = plotters::data::float::FloatPrettyPrinter {
        allow_scientific: false,
        min_decimal: 1,
        max_decimal: 5,
    }
    .print(*v);
    match s.strip_prefix('-') {
        Some(rest) if rest.chars().all(|c| c == '0' || c == '.') => rest.to_string(),
        _ => s,
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn a_tick_at_zero_has_no_sign() {
        assert_eq!(super::tick(&-1e-17), "0.0");
        assert_eq!(super::tick(&-0.0), "0.0");
        assert_eq!(super::tick(&0.0), "0.0");
        assert_eq!(super::tick(&-0.5), "-0.5");
        assert_eq!(super::tick(&-0.00004), "-0.00004");
        assert_eq!(super::tick(&2.25), "2.25");
    }
}
