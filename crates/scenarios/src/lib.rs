//! rollnash-scenarios: the paper's scenarios, the closed-loop nonlinear simulation and Table 2 metrics.
//!
//! (Being filled by issue 4.)

pub mod controller;
pub use controller::{Controller, ControllerError};
