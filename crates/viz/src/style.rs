//! Colours shared by the plots and the animation. The animation's colours are on the GIF
//! palette's 6x6x6 colour cube (multiples of 51), so that they come out exact.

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
