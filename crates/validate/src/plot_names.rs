//! The names of the plot files a spec yields, and which blocks, axes and metrics each plot covers:
//! what a run directory will hold (its planned files, [`crate::manifest::output_files`]) without
//! drawing anything. `rollnash_viz::matrix` draws the plots under exactly these names.
//!
//! - `heatmap_<block>_<scenario>.{svg,png}`: a block that varies rho_w1 and rho_w2, per scenario;
//! - `box_<block>_<scenario>_<metric>.{svg,png}`: a block that varies one axis besides
//!   controller, scenario and seed ([`is_other`]), per scenario and metric of [`BOX_METRICS`];
//! - `line_<axis>_<scenario>_<metric>.{svg,png}`: each axis of [`LINE_AXES`] that some block
//!   varies, per scenario of those blocks ([`line_blocks`], [`line_scenarios`]) and metric of
//!   [`LINE_METRICS`].
//!
//! Block and scenario names enter a file name through [`file_part`] (anything but ASCII letters,
//! digits, `-` and `.` becomes `_`).

use crate::spec::{Axis, AxisValue, Spec};
use rollnash_scenarios::Metric;

/// The metrics a block varying one axis gets a box plot of.
pub const BOX_METRICS: [Metric; 2] = [Metric::PosRmse, Metric::SwingRmse];

/// The axes that get line plots against their value (docs/robustness.md).
pub const LINE_AXES: [Axis; 4] = [Axis::Delay, Axis::Loss, Axis::NoiseScale, Axis::Turbulence];

/// The metrics of the line plots: Table 2's.
pub const LINE_METRICS: [Metric; 4] = [
    Metric::PosRmse,
    Metric::SwingRmse,
    Metric::FormationRmse,
    Metric::EffortDelta,
];

/// `s` as part of a file name: ASCII letters, digits, `-` and `.` kept, anything else `_`.
pub fn file_part(s: &str) -> String {
    s.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '.' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// An axis that counts for the plots' choice: not the controller, the scenario or the seed, over
/// which every plot is drawn or pooled.
pub fn is_other(a: Axis) -> bool {
    !matches!(a, Axis::Controller | Axis::Scenario | Axis::Seed)
}

/// The blocks whose runs a line plot of `axis` shows: those that vary it.
pub fn line_blocks(spec: &Spec, axis: Axis) -> Vec<String> {
    spec.blocks
        .iter()
        .filter(|b| spec.varied_axes(&b.name).contains(&axis))
        .map(|b| b.name.clone())
        .collect()
}

/// The scenarios of `blocks` (those of [`line_blocks`]), in first-appearance order.
pub fn line_scenarios(spec: &Spec, blocks: &[String]) -> Vec<AxisValue> {
    let mut v: Vec<AxisValue> = Vec::new();
    for b in blocks {
        for sc in spec.block_values(b, Axis::Scenario) {
            if !v.contains(&sc) {
                v.push(sc);
            }
        }
    }
    v
}

/// The file stem of a heat map: `heatmap_<block>_<scenario>`.
pub fn heatmap_base(block: &str, sc: &AxisValue) -> String {
    format!(
        "heatmap_{}_{}",
        file_part(block),
        file_part(&sc.to_string())
    )
}

/// The file stem of a box plot: `box_<block>_<scenario>_<metric>`.
pub fn box_base(block: &str, sc: &AxisValue, m: Metric) -> String {
    format!(
        "box_{}_{}_{m}",
        file_part(block),
        file_part(&sc.to_string())
    )
}

/// The file stem of a line plot: `line_<axis>_<scenario>_<metric>`.
pub fn line_base(axis: Axis, sc: &AxisValue, m: Metric) -> String {
    format!("line_{axis}_{}_{m}", file_part(&sc.to_string()))
}

/// The names of every plot file the spec can give (`rollnash_viz::matrix::draw_all` draws those
/// whose data exist): a heat map per scenario of a block varying rho_w1 and rho_w2, two box plots
/// per scenario of a block varying one other axis, and a line plot per robustness axis some block
/// varies ([`LINE_AXES`]), scenario of those blocks and metric ([`LINE_METRICS`]); each as SVG
/// and PNG.
pub fn file_names(spec: &Spec) -> Vec<String> {
    let mut v = Vec::new();
    for b in &spec.blocks {
        let varied = spec.varied_axes(&b.name);
        let others = varied.iter().filter(|a| is_other(**a)).count();
        for sc in spec.block_values(&b.name, Axis::Scenario) {
            let mut bases = Vec::new();
            if varied.contains(&Axis::RhoW1) && varied.contains(&Axis::RhoW2) {
                bases.push(heatmap_base(&b.name, &sc));
            }
            if others == 1 {
                for m in BOX_METRICS {
                    bases.push(box_base(&b.name, &sc, m));
                }
            }
            for base in bases {
                v.push(format!("{base}.svg"));
                v.push(format!("{base}.png"));
            }
        }
    }
    for axis in LINE_AXES {
        let blocks = line_blocks(spec, axis);
        for sc in line_scenarios(spec, &blocks) {
            for m in LINE_METRICS {
                let base = line_base(axis, &sc, m);
                v.push(format!("{base}.svg"));
                v.push(format!("{base}.png"));
            }
        }
    }
    v
}
