//! [`symmetrize`]: a square matrix replaced by its symmetric part, the one kernel of the
//! workspace's Riccati and covariance updates, for faer and nalgebra storage.

use faer::MatMut;
use nalgebra::DMatrix;

/// Replaces the square matrix `m` by its symmetric part (M + M^T) / 2, in place: each pair
/// (r, c), r > c, set to 0.5 (m_rc + m_cr), column by column (so every caller rounds the same
/// way). A non-square `m` is left with its leading square block symmetrized.
pub fn symmetrize(mut m: MatMut<'_, f64>) {
    let n = m.nrows().min(m.ncols());
    for c in 0..n {
        for r in (c + 1)..n {
            let v = 0.5 * (m[(r, c)] + m[(c, r)]);
            m[(r, c)] = v;
            m[(c, r)] = v;
        }
    }
}

/// [`symmetrize`] on a nalgebra matrix (same arithmetic, same bits), through a faer view of its
/// column-major storage.
pub fn symmetrize_dmatrix(m: &mut DMatrix<f64>) {
    let (rows, cols) = m.shape();
    symmetrize(MatMut::from_column_major_slice_mut(
        m.as_mut_slice(),
        rows,
        cols,
    ));
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn both_storages_give_the_symmetric_part_bit_for_bit() {
        let f = |i: usize, j: usize| ((i * 7 + j * 3) % 5) as f64 * 0.1 + i as f64;
        let mut a = DMatrix::from_fn(4, 4, f);
        let mut b = faer::Mat::from_fn(4, 4, f);
        symmetrize_dmatrix(&mut a);
        symmetrize(b.as_mut());
        for c in 0..4 {
            for r in 0..4 {
                assert_eq!(a[(r, c)].to_bits(), b[(r, c)].to_bits());
                assert_eq!(a[(r, c)].to_bits(), a[(c, r)].to_bits());
                assert_eq!(a[(r, c)], 0.5 * (f(r, c) + f(c, r)));
            }
        }
    }
}
