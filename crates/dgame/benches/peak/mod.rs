//! One core's measured floating-point peak: independent chains of fused multiply-adds in the
//! widest vector registers the CPU has (AVX-512 when detected, else AVX2 + FMA), enough chains to
//! hide the FMA latency on every x86-64 core of the project's machines (12: latency 4-5 cycles
//! times 2 FMA pipes, with room). A multiply-add counts 2 flops. The figure to hold a kernel
//! against: `flops / seconds / peak` is its fraction of what the core can do, measured in the same
//! command.
//!
//! `unsafe` is confined to this module: the intrinsics need `#[target_feature]` functions, which
//! are called only after `is_x86_feature_detected!` confirmed the features.
#![allow(unsafe_code)]

use std::time::Instant;

/// The measured peak: GFLOP/s of one thread, and what was measured.
pub struct Peak {
    /// Billions of flops per second (the best of the repeats).
    pub gflops: f64,
    /// The instruction set and the chain count, e.g. `AVX2 + FMA, 12 chains of 4 f64`.
    pub what: &'static str,
}

const CHAINS: usize = 12;

/// The peak of this core: the best of 5 runs of about 50 ms each. `None` off x86-64 or without
/// FMA.
pub fn measure() -> Option<Peak> {
    #[cfg(target_arch = "x86_64")]
    {
        let run: fn(u64) -> f64;
        let (lanes, what) = if is_x86_feature_detected!("avx512f") {
            // SAFETY: AVX-512F is detected on this CPU.
            run = |n| unsafe { avx512(n) };
            (8.0, "AVX-512, 12 chains of 8 f64")
        } else if is_x86_feature_detected!("avx2") && is_x86_feature_detected!("fma") {
            // SAFETY: AVX2 and FMA are detected on this CPU.
            run = |n| unsafe { avx2(n) };
            (4.0, "AVX2 + FMA, 12 chains of 4 f64")
        } else {
            return None;
        };
        // Calibrate to about 50 ms a run, then keep the best of five.
        let mut iters = 1_000_000u64;
        loop {
            let t = Instant::now();
            std::hint::black_box(run(iters));
            if t.elapsed().as_secs_f64() > 0.02 {
                break;
            }
            iters *= 2;
        }
        let mut best = f64::INFINITY;
        for _ in 0..5 {
            let t = Instant::now();
            std::hint::black_box(run(iters));
            best = best.min(t.elapsed().as_secs_f64());
        }
        let flops = iters as f64 * CHAINS as f64 * lanes * 2.0;
        Some(Peak {
            gflops: flops / best * 1e-9,
            what,
        })
    }
    #[cfg(not(target_arch = "x86_64"))]
    None
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn avx2(iters: u64) -> f64 {
    use std::arch::x86_64::*;
    let a = _mm256_set1_pd(0.999_999_9);
    let b = _mm256_set1_pd(1e-9);
    let mut acc = [_mm256_set1_pd(1.0); CHAINS];
    for _ in 0..iters {
        for x in &mut acc {
            *x = _mm256_fmadd_pd(*x, a, b);
        }
    }
    let mut s = _mm256_setzero_pd();
    for x in acc {
        s = _mm256_add_pd(s, x);
    }
    let mut out = [0.0; 4];
    unsafe { _mm256_storeu_pd(out.as_mut_ptr(), s) };
    out.iter().sum()
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn avx512(iters: u64) -> f64 {
    use std::arch::x86_64::*;
    let a = _mm512_set1_pd(0.999_999_9);
    let b = _mm512_set1_pd(1e-9);
    let mut acc = [_mm512_set1_pd(1.0); CHAINS];
    for _ in 0..iters {
        for x in &mut acc {
            *x = _mm512_fmadd_pd(*x, a, b);
        }
    }
    let mut s = _mm512_setzero_pd();
    for x in acc {
        s = _mm512_add_pd(s, x);
    }
    _mm512_reduce_add_pd(s)
}
