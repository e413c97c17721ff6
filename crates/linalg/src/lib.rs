//! # rollnash-linalg: where nalgebra and faer meet
//!
//! The model side of rollnash (`rollnash-model`, `rollnash-linearize`, `rollnash-baselines`) holds
//! its matrices in nalgebra's `DMatrix`; the game side (`dgame`, `rollnash-rhc`) in faer's `Mat`.
//! This crate is the one place where one becomes the other, and the one eigenvalue routine both
//! sides use:
//!
//! - [`convert`]: [`to_faer`], [`to_nalgebra`], [`diagonal`] (copies, entry by entry, so every bit
//!   is kept);
//! - [`eigen`]: [`eigenvalues`] and [`spectral_radius`] of a real square matrix, by faer's real
//!   Schur (QR) algorithm;
//! - [`sym`]: [`symmetrize`] (and [`symmetrize_dmatrix`]), the symmetric part of a matrix in place.
//!
//! ## What it does not do
//! No other linear algebra (beyond the symmetric part): solves, factorizations and the DARE stay in the crates whose job they
//! are (faer and nalgebra do the work). It knows nothing about drones or games.

#![cfg_attr(not(test), warn(unused_crate_dependencies))]

pub mod convert;
pub mod eigen;
pub mod sym;

pub use convert::{diagonal, to_faer, to_nalgebra};
pub use eigen::{EigenError, eigenvalues, spectral_radius};
pub use sym::{symmetrize, symmetrize_dmatrix};
