//! serde helpers that write a `DMatrix<f64>` as an array of rows (`[[a00, a01, ...], [a10, ...]]`),
//! the project's JSON convention (nalgebra's own serde format is a flat column-major array plus the
//! shape, which is not that). Use as `#[serde(with = "rollnash_linearize::serde_rows")]`.

use nalgebra::DMatrix;
use serde::de::Error as _;
use serde::{Deserialize, Deserializer, Serialize, Serializer};

/// The rows of `m` as vectors.
pub fn to_rows(m: &DMatrix<f64>) -> Vec<Vec<f64>> {
    (0..m.nrows())
        .map(|i| (0..m.ncols()).map(|j| m[(i, j)]).collect())
        .collect()
}

/// A matrix from rows; `None` if the rows have different lengths.
/// An empty list gives a 0 x 0 matrix.
pub fn from_rows(rows: &[Vec<f64>]) -> Option<DMatrix<f64>> {
    let nr = rows.len();
    let nc = rows.first().map_or(0, Vec::len);
    if rows.iter().any(|r| r.len() != nc) {
        return None;
    }
    Some(DMatrix::from_fn(nr, nc, |i, j| rows[i][j]))
}

/// Serializes `m` as an array of rows.
///
/// # Errors
/// The serializer's errors.
pub fn serialize<S: Serializer>(m: &DMatrix<f64>, s: S) -> Result<S::Ok, S::Error> {
    to_rows(m).serialize(s)
}

/// Deserializes an array of rows of equal length.
///
/// # Errors
/// The deserializer's errors, or a custom error naming the first row whose length differs.
pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<DMatrix<f64>, D::Error> {
    let rows = Vec::<Vec<f64>>::deserialize(d)?;
    from_rows(&rows).ok_or_else(|| {
        let nc = rows.first().map_or(0, Vec::len);
        let bad = rows.iter().position(|r| r.len() != nc).unwrap_or(0);
        D::Error::custom(format!(
            "matrix row {bad} has {} entries, row 0 has {nc}",
            rows.get(bad).map_or(0, Vec::len)
        ))
    })
}
