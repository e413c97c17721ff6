//! Fixed-step classical Runge-Kutta integration (conventions, "Plant simulation": RK4 with 20
//! sub-steps per control period, inputs held by the caller).

/// Classical RK4 over [0, dt] in `substeps` equal steps of dt/substeps; `f` is the time-invariant
/// right-hand side (inputs held constant by the caller's closure). Allocation-free: works on
/// stack arrays of any length `N`. `substeps == 0` is treated as 1 so that the whole interval is
/// always covered. The first error returned by `f` stops the integration and is returned.
pub fn rk4<const N: usize, E>(
    mut f: impl FnMut(&[f64; N]) -> Result<[f64; N], E>,
    x: &[f64; N],
    dt: f64,
    substeps: usize,
) -> Result<[f64; N], E> {
    let n = substeps.max(1);
    let h = dt / n as f64;
    let mut x = *x;
    let mut tmp = [0.0; N];
    for _ in 0..n {
        let k1 = f(&x)?;
        for i in 0..N {
            tmp[i] = x[i] + 0.5 * h * k1[i];
        }
        let k2 = f(&tmp)?;
        for i in 0..N {
            tmp[i] = x[i] + 0.5 * h * k2[i];
        }
        let k3 = f(&tmp)?;
        for i in 0..N {
            tmp[i] = x[i] + h * k3[i];
        }
        let k4 = f(&tmp)?;
        for i in 0..N {
            x[i] += h / 6.0 * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]);
        }
    }
    Ok(x)
}

/// The stage buffers of [`rk4_slice`] for states of one length (made once, before a run): the
/// four stage derivatives and the stage state, in one allocation.
#[derive(Clone, Debug)]
pub struct Rk4Scratch {
    /// k1, k2, k3, k4, then the stage state, `len` values each.
    buf: Vec<f64>,
    len: usize,
}

impl Rk4Scratch {
    /// Buffers for states of length `n`.
    pub fn new(n: usize) -> Self {
        Self {
            buf: vec![0.0; 5 * n],
            len: n,
        }
    }

    /// The state length the buffers are for.
    pub fn len(&self) -> usize {
        self.len
    }

    /// True for buffers of length 0.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }
}

/// [`rk4`] on a state of run-time length, in place, with the same arithmetic (the same
/// operations in the same order, so the same bits): `f(x, dx)` writes the derivative at `x`.
/// Allocation-free with `scratch` of `x`'s length; a scratch of another length integrates the
/// common leading entries only (the caller sizes it, [`Rk4Scratch::new`]).
pub fn rk4_slice<E>(
    mut f: impl FnMut(&[f64], &mut [f64]) -> Result<(), E>,
    x: &mut [f64],
    dt: f64,
    substeps: usize,
    scratch: &mut Rk4Scratch,
) -> Result<(), E> {
    let n = substeps.max(1);
    let h = dt / n as f64;
    let len = scratch.len;
    let (k1, rest) = scratch.buf.split_at_mut(len);
    let (k2, rest) = rest.split_at_mut(len);
    let (k3, rest) = rest.split_at_mut(len);
    let (k4, tmp) = rest.split_at_mut(len);
    for _ in 0..n {
        f(x, k1)?;
        for ((t, xi), k) in tmp.iter_mut().zip(x.iter()).zip(k1.iter()) {
            *t = xi + 0.5 * h * k;
        }
        f(tmp, k2)?;
        for ((t, xi), k) in tmp.iter_mut().zip(x.iter()).zip(k2.iter()) {
            *t = xi + 0.5 * h * k;
        }
        f(tmp, k3)?;
        for ((t, xi), k) in tmp.iter_mut().zip(x.iter()).zip(k3.iter()) {
            *t = xi + h * k;
        }
        f(tmp, k4)?;
        for (i, xi) in x.iter_mut().enumerate().take(tmp.len()) {
            *xi += h / 6.0 * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]);
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rk4_is_fourth_order_on_harmonic_oscillator() {
        let f = |x: &[f64; 2]| -> Result<[f64; 2], ()> { Ok([x[1], -x[0]]) };
        let err = |n: usize| {
            let x = rk4(f, &[1.0, 0.0], 1.0, n).unwrap();
            ((x[0] - 1f64.cos()).powi(2) + (x[1] + 1f64.sin()).powi(2)).sqrt()
        };
        let (e1, e2) = (err(10), err(20));
        let ratio = e1 / e2;
        assert!((ratio - 16.0).abs() < 1.5, "ratio {ratio}");
        assert!(e2 < 1e-6);
    }

    #[test]
    fn rk4_slice_gives_rk4_bits() {
        let f = |x: &[f64; 3]| -> Result<[f64; 3], ()> {
            Ok([x[1], -x[0] + 0.3 * x[2], (x[0] * x[1]).sin()])
        };
        let x0 = [0.7, -0.2, 0.4];
        let a = rk4(f, &x0, 0.02, 20).unwrap();
        let mut b = x0.to_vec();
        let mut scratch = Rk4Scratch::new(3);
        rk4_slice(
            |x: &[f64], dx: &mut [f64]| {
                dx.copy_from_slice(&f(&[x[0], x[1], x[2]])?);
                Ok::<(), ()>(())
            },
            &mut b,
            0.02,
            20,
            &mut scratch,
        )
        .unwrap();
        assert_eq!(a.to_vec(), b);
    }

    #[test]
    fn rk4_propagates_errors() {
        let mut calls = 0;
        let r = rk4(
            |_x: &[f64; 1]| {
                calls += 1;
                if calls > 2 { Err("boom") } else { Ok([1.0]) }
            },
            &[0.0],
            1.0,
            3,
        );
        assert_eq!(r, Err("boom"));
    }
}
