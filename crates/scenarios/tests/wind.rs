//! The wind of `[wind]` (`rollnash_scenarios::wind`):
//! - Dryden turbulence: a Welch PSD estimate of a long sequence matches `dryden_psd` (aliased at
//!   the sampling rate) band by band, and each component's sample variance matches sigma^2, both
//!   within 4 standard errors derived from the estimator (stated at each check);
//! - the exact discretization's first samples equal the documented generator, rebuilt here;
//! - same seed -> same bits, another seed -> different bits; the disturbance's seed changes
//!   nothing; the heading rotates the horizontal components;
//! - the 1-cosine gust at t0, t0 + H (peak), t0 + 2H and outside; steady wind alone is constant;
//! - drag: a hand-computed value, zero relative velocity, direction; `Drag::forces` equals
//!   `drag_force` at each body's velocity, names bad input and allocates nothing;
//! - bad input to `air_velocity` names its field.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use rollnash_model::{Fleet, FleetError, FleetParams, Params};
use rollnash_scenarios::Scenario;
use rollnash_scenarios::ScenarioError;
use rollnash_scenarios::practical::{DragSpec, GustSpec, Intensity, TurbulenceSpec, WindSpec};
use rollnash_scenarios::wind::{
    Drag, DrydenScales, air_velocity, drag_force, dryden_psd, dryden_scales, gust_velocity,
};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::f64::consts::PI;

struct Counting;
thread_local! { static ALLOCS: Cell<usize> = const { Cell::new(0) }; }
// SAFETY: forwards to the system allocator; only counts.
#[allow(unsafe_code)]
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        ALLOCS.with(|c| c.set(c.get() + 1));
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) }
    }
}
#[global_allocator]
static GLOBAL: Counting = Counting;

const F_S: f64 = 50.0;

fn turbulence_only(t: TurbulenceSpec) -> WindSpec {
    WindSpec {
        turbulence: Some(t),
        ..WindSpec::default()
    }
}

/// In-place radix-2 complex FFT (forward, e^{-2 pi i k n / N}); `re.len()` a power of two.
fn fft(re: &mut [f64], im: &mut [f64]) {
    let n = re.len();
    assert!(n.is_power_of_two());
    let mut j = 0;
    for i in 1..n {
        let mut bit = n >> 1;
        while j & bit != 0 {
            j ^= bit;
            bit >>= 1;
        }
        j |= bit;
        if i < j {
            re.swap(i, j);
            im.swap(i, j);
        }
    }
    let mut len = 2;
    while len <= n {
        let ang = -2.0 * PI / len as f64;
        for start in (0..n).step_by(len) {
            for k in 0..len / 2 {
                let (s, c) = (ang * k as f64).sin_cos();
                let (a, b) = (start + k, start + k + len / 2);
                let (tr, ti) = (re[b] * c - im[b] * s, re[b] * s + im[b] * c);
                re[b] = re[a] - tr;
                im[b] = im[a] - ti;
                re[a] += tr;
                im[a] += ti;
            }
        }
        len <<= 1;
    }
}

/// Welch's one-sided PSD estimate per Hz at f_k = k f_s / seg, k = 0..seg/2: periodic Hann
/// window, 50 % overlap, P_k = 2 |sum_n w_n x_n e^{-2 pi i k n / seg}|^2 / (f_s sum_n w_n^2)
/// averaged over the segments (so that sum_k P_k f_s / seg ~ the variance). Returns (P, number
/// of segments).
fn welch(x: &[f64], seg: usize, f_s: f64) -> (Vec<f64>, usize) {
    let w: Vec<f64> = (0..seg)
        .map(|n| (PI * n as f64 / seg as f64).sin().powi(2))
        .collect();
    let u: f64 = w.iter().map(|v| v * v).sum();
    let step = seg / 2;
    let mut p = vec![0.0; seg / 2 + 1];
    let mut count = 0;
    let (mut re, mut im) = (vec![0.0; seg], vec![0.0; seg]);
    let mut start = 0;
    while start + seg <= x.len() {
        for n in 0..seg {
            re[n] = w[n] * x[start + n];
            im[n] = 0.0;
        }
        fft(&mut re, &mut im);
        for k in 0..p.len() {
            p[k] += re[k] * re[k] + im[k] * im[k];
        }
        count += 1;
        start += step;
    }
    for v in p.iter_mut() {
        *v *= 2.0 / (f_s * u * count as f64);
    }
    (p, count)
}

/// The correlation of two periodogram values of a locally white Gaussian sequence, Hann window
/// of length `seg`: rho(ds, dk) = |sum_n w_n w_{n + ds seg/2} e^{-2 pi i dk n / seg}|^2 /
/// (sum w^2)^2 for segments ds = 0 or 1 apart (50 % overlap; 2 apart they share nothing) and bins
/// dk apart (Welch 1967; Cov(|X|^2, |Y|^2) = |E[X Y*]|^2 for circular Gaussian X, Y).
fn periodogram_correlation(seg: usize, ds: usize, dk: usize) -> f64 {
    let w = |n: usize| (PI * n as f64 / seg as f64).sin().powi(2);
    let u: f64 = (0..seg).map(|n| w(n) * w(n)).sum();
    let shift = ds * seg / 2;
    let (mut re, mut im) = (0.0, 0.0);
    for n in 0..seg - shift {
        let (s, c) = (2.0 * PI * (dk * n) as f64 / seg as f64).sin_cos();
        let v = w(n) * w(n + shift);
        re += v * c;
        im -= v * s;
    }
    (re * re + im * im) / (u * u)
}

/// The PSD of the sequence sampled at f_s, one-sided per rad/s at f (Hz): the continuous one
/// folded onto [0, f_s/2], sum over m of Phi(2 pi |f + m f_s|) (the tail beyond |m| = 4000 is
/// below 1e-5 relative for f <= f_s/10, as Phi ~ 1/omega^2 there).
fn aliased_psd(s: &DrydenScales, c: usize, f: f64) -> f64 {
    let mut sum = dryden_psd(s, c, 2.0 * PI * f);
    for m in 1..=4000 {
        let m = m as f64;
        sum +=
            dryden_psd(s, c, 2.0 * PI * (m * F_S + f)) + dryden_psd(s, c, 2.0 * PI * (m * F_S - f));
    }
    sum
}

#[test]
fn dryden_psd_integrates_to_the_variance() {
    let s = dryden_scales(&TurbulenceSpec::of(Intensity::Light));
    println!("light at 10 m: {s:?}");
    // The scales of MIL-F-8785C at h = 32.81 ft: 0.177 + 0.000823 h = 0.20400.
    let d: f64 = 0.177 + 0.000823 * (10.0 / 0.3048);
    assert!((s.sigma_w - 0.1 * 15.0 * 1852.0 / 3600.0).abs() < 1e-15);
    assert!((s.sigma_u - s.sigma_w / d.powf(0.4)).abs() < 1e-15);
    assert!((s.l_u - 10.0 / d.powf(1.2)).abs() < 1e-12);
    assert!((s.l_w - 10.0).abs() < 1e-15 && s.l_v == s.l_u);
    assert!((s.airspeed - 15.0 * 1852.0 / 3600.0).abs() < 1e-15);
    for c in 0..3 {
        let (sigma, l) = s.component(c).unwrap();
        let tau = l / s.airspeed;
        // omega = tan(theta) / tau maps [0, pi/2) onto [0, inf): a smooth integrand in theta.
        let m = 200_000;
        let h = 0.5 * PI / m as f64;
        let mut integral = 0.0;
        for i in 0..m {
            let th = (i as f64 + 0.5) * h;
            let om = th.tan() / tau;
            integral += dryden_psd(&s, c, om) * h / (tau * th.cos().powi(2));
        }
        println!(
            "component {c}: int Phi = {integral:.12}, sigma^2 = {:.12}",
            sigma * sigma
        );
        // Midpoint rule, O(h^2) with h = 8e-6: far below 1e-8.
        assert!(
            (integral / (sigma * sigma) - 1.0).abs() < 1e-8,
            "component {c}"
        );
    }
    assert!(dryden_psd(&s, 3, 1.0).is_nan());
    assert_eq!(dryden_psd(&s, 1, -2.0), dryden_psd(&s, 1, 2.0));
}

#[test]
fn welch_estimate_matches_the_dryden_psd() {
    let spec = TurbulenceSpec::of(Intensity::Light);
    let s = dryden_scales(&spec);
    let m = rollnash_scenarios::limits::MAX_SAMPLES;
    let v = air_velocity(&turbulence_only(spec), F_S, m).unwrap();
    let seg = 1 << 14;
    let df = F_S / seg as f64;
    // Periodogram correlations of the window, for the standard errors below.
    let rho0: Vec<f64> = (0..8)
        .map(|dk| periodogram_correlation(seg, 0, dk))
        .collect();
    println!(
        "Hann: rho(0, dk) = {rho0:.4?}, rho(1, 0) = {:.4}",
        periodogram_correlation(seg, 1, 0)
    );
    // Bands: geometric edges from 0.015 Hz (about the u corner V / (2 pi L_u) = 0.018 Hz; the
    // window's smoothing bias there is (1/6) |S''/S| df^2 < 1 %) to f_s / 10 = 5 Hz.
    let edges: Vec<f64> = (0..=10)
        .map(|i| 0.015 * (5.0_f64 / 0.015).powf(i as f64 / 10.0))
        .collect();
    let mut worst_z: f64 = 0.0;
    for c in 0..3 {
        let x: Vec<f64> = v.iter().map(|a| a[c]).collect();
        let (p, k_seg) = welch(&x, seg, F_S);
        for b in 0..edges.len() - 1 {
            let k0 = (edges[b] / df).ceil() as usize;
            let k1 = (edges[b + 1] / df).ceil() as usize;
            let bins = k1 - k0;
            // Welch per Hz -> per rad/s: divide by 2 pi.
            let est: f64 = (k0..k1).map(|k| p[k] / (2.0 * PI)).sum::<f64>() / bins as f64;
            let model: f64 = (k0..k1)
                .map(|k| aliased_psd(&s, c, k as f64 * df))
                .sum::<f64>()
                / bins as f64;
            let unaliased: f64 = (k0..k1)
                .map(|k| dryden_psd(&s, c, 2.0 * PI * k as f64 * df))
                .sum::<f64>()
                / bins as f64;
            // Variance of the band mean (relative, locally flat spectrum): over K segments and B
            // bins, (1 / (K B)^2) sum over pairs of rho(ds, dk): K pairs with ds = 0 and
            // 2 (K - 1) with ds = 1 for each bin pair; rho vanishes for ds >= 2.
            let (kk, bb) = (k_seg as f64, bins as f64);
            let mut pairs = 0.0;
            for dk in 0..bins.min(64) {
                let mult = if dk == 0 { bb } else { 2.0 * (bb - dk as f64) };
                let r0 = if dk < rho0.len() { rho0[dk] } else { 0.0 };
                pairs += mult * (kk * r0 + 2.0 * (kk - 1.0) * periodogram_correlation(seg, 1, dk));
            }
            let se = (pairs / (kk * kk * bb * bb)).sqrt();
            let z = (est / model - 1.0) / se;
            worst_z = worst_z.max(z.abs());
            println!(
                "component {c}, band {:.3}-{:.3} Hz ({bins} bins, {k_seg} segments): Welch {est:.4e}, Dryden (aliased) {model:.4e}, ratio {:.4}, SE {:.4}, z {z:+.2} (against the unaliased PSD: ratio {:.4})",
                edges[b],
                edges[b + 1],
                est / model,
                se,
                est / unaliased,
            );
            // 4 standard errors: a 6e-5 chance per band for a correct generator (30 bands:
            // 0.2 %); the seed is fixed, so this is a deterministic check at that level.
            assert!(z.abs() < 4.0, "component {c}, band {b}: z = {z}");
        }
    }
    println!("worst |z| = {worst_z:.2}");
}

/// sum over all lags m of rho(m dt)^2 for u (first order) or v, w (second order).
fn sum_rho_squared(tau: f64, dt: f64, second_order: bool) -> f64 {
    let mut sum = 1.0;
    let mut m = 1;
    loop {
        let t = m as f64 * dt / tau;
        let r = (-t).exp() * if second_order { 1.0 - 0.5 * t } else { 1.0 };
        sum += 2.0 * r * r;
        if t > 60.0 {
            break;
        }
        m += 1;
    }
    sum
}

#[test]
fn sample_variance_matches_sigma_squared() {
    let base = TurbulenceSpec::of(Intensity::Light);
    let s = dryden_scales(&base);
    let m = rollnash_scenarios::limits::MAX_SAMPLES;
    let seeds = [4_u64, 5, 6, 7];
    let mut sums = [0.0; 3];
    for seed in seeds {
        let v = air_velocity(
            &turbulence_only(TurbulenceSpec {
                seed,
                ..base.clone()
            }),
            F_S,
            m,
        )
        .unwrap();
        for a in &v {
            for c in 0..3 {
                sums[c] += a[c] * a[c];
            }
        }
    }
    let n = (seeds.len() * m) as f64;
    for c in 0..3 {
        let (sigma, l) = s.component(c).unwrap();
        let var = sums[c] / n;
        // Zero-mean Gaussian: Var(mean of x^2) = (2 sigma^4 / n) sum_m rho(m)^2 (independent
        // seeds pool), so the relative standard error is sqrt(2 sum rho^2 / n).
        let se = (2.0 * sum_rho_squared(l / s.airspeed, 1.0 / F_S, c > 0) / n).sqrt();
        let z = (var / (sigma * sigma) - 1.0) / se;
        println!(
            "component {c}: sample variance {var:.5}, sigma^2 {:.5}, ratio {:.4}, SE {se:.4}, z {z:+.2}",
            sigma * sigma,
            var / (sigma * sigma)
        );
        assert!(z.abs() < 4.0, "component {c}: z = {z}");
    }
}

/// P(m, y) = 1 - e^{-y} sum_{k<m} y^k/k!, naively (cancellation about 1e-16 / P).
fn p_naive(m: u32, y: f64) -> f64 {
    let mut sum = 0.0;
    let mut term = 1.0;
    for k in 0..m {
        if k > 0 {
            term *= y / k as f64;
        }
        sum += term;
    }
    1.0 - (-y).exp() * sum
}

#[test]
fn first_samples_follow_the_documented_generator() {
    let spec = TurbulenceSpec {
        heading_deg: 30.0,
        seed: 11,
        ..TurbulenceSpec::of(Intensity::Moderate)
    };
    let s = dryden_scales(&spec);
    let v = air_velocity(&turbulence_only(spec), F_S, 3).unwrap();
    // Rebuilt from the module docs: draws u, v1, v2, w1, w2 for the stationary start, then the
    // same five per step.
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let normal = Normal::new(0.0, 1.0).unwrap();
    let mut n = || normal.sample(&mut rng);
    let dt = 1.0 / F_S;
    let r = 0.5_f64.sqrt();
    let mut u = n();
    let (a, b) = (n(), n());
    let mut zv = [a, r * a + r * b];
    let (a, b) = (n(), n());
    let mut zw = [a, r * a + r * b];
    let out = |u: f64, zv: [f64; 2], zw: [f64; 2]| {
        let c1 = 1.5_f64.sqrt();
        let c2 = (1.0 - 3.0_f64.sqrt()) / 2.0;
        let (tu, tv, tw) = (
            s.sigma_u * u,
            s.sigma_v * (c1 * zv[0] + c2 * zv[1]),
            s.sigma_w * (c1 * zw[0] + c2 * zw[1]),
        );
        let (sh, ch) = 30.0_f64.to_radians().sin_cos();
        [ch * tu - sh * tv, sh * tu + ch * tv, tw]
    };
    let step = |z: [f64; 2], l: f64, n1: f64, n2: f64| {
        let x = s.airspeed * dt / l;
        let e = (-x).exp();
        let (q11, q21, q22) = (
            p_naive(1, 2.0 * x),
            p_naive(2, 2.0 * x) / 2.0_f64.sqrt(),
            p_naive(3, 2.0 * x),
        );
        let l11 = q11.sqrt();
        let l21 = q21 / l11;
        let l22 = (q22 - l21 * l21).sqrt();
        [
            e * z[0] + l11 * n1,
            2.0_f64.sqrt() * x * e * z[0] + e * z[1] + l21 * n1 + l22 * n2,
        ]
    };
    let mut expect = vec![out(u, zv, zw)];
    for _ in 1..3 {
        let a = (-s.airspeed * dt / s.l_u).exp();
        u = a * u + (1.0 - a * a).sqrt() * n();
        let (a, b) = (n(), n());
        zv = step(zv, s.l_v, a, b);
        let (a, b) = (n(), n());
        zw = step(zw, s.l_w, a, b);
        expect.push(out(u, zv, zw));
    }
    for j in 0..3 {
        for c in 0..3 {
            let d = (v[j][c] - expect[j][c]).abs();
            println!(
                "sample {j}, axis {c}: {:.15} vs {:.15}",
                v[j][c], expect[j][c]
            );
            // The naive P_3(2x) at 2x = 0.03 loses ~1e-16 / 4.5e-6 = 2e-11 relative, which
            // reaches the third state's noise weight l22 ~ 1e-3: 1e-12 m/s is far above it.
            assert!(d < 1e-12, "sample {j}, axis {c}: {d:e}");
        }
    }
}

#[test]
fn seeds_decide_the_bits_and_the_disturbance_does_not() {
    let spec = |seed: u64| {
        turbulence_only(TurbulenceSpec {
            seed,
            ..TurbulenceSpec::of(Intensity::Light)
        })
    };
    let bits = |v: &[[f64; 3]]| {
        v.iter()
            .flat_map(|a| a.map(f64::to_bits))
            .collect::<Vec<_>>()
    };
    let a = air_velocity(&spec(4), F_S, 2000).unwrap();
    let b = air_velocity(&spec(4), F_S, 2000).unwrap();
    let c = air_velocity(&spec(5), F_S, 2000).unwrap();
    assert_eq!(bits(&a), bits(&b));
    let differing = a.iter().zip(&c).filter(|(x, y)| x != y).count();
    assert_eq!(differing, 2000, "another seed changes every sample");
    // A prefix is the same sequence (the draws go sample by sample).
    let short = air_velocity(&spec(4), F_S, 100).unwrap();
    assert_eq!(bits(&short), bits(&a[..100]));
    // Two scenarios differing only in the disturbance's seed have the same wind.
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/paper-scenario2.toml"
    ))
    .unwrap();
    let with_wind = format!("{text}\n[wind.turbulence]\nintensity = \"light\"\n");
    let s1 = Scenario::from_toml_str(&with_wind, None).unwrap();
    let s2 = Scenario::from_toml_str(&with_wind.replace("seed = 1", "seed = 99"), None).unwrap();
    assert_ne!(s1.disturbance, s2.disturbance);
    let (w1, w2) = (s1.wind.clone().unwrap(), s2.wind.clone().unwrap());
    let v1 = air_velocity(&w1, s1.f_s(), s1.samples()).unwrap();
    let v2 = air_velocity(&w2, s2.f_s(), s2.samples()).unwrap();
    assert_eq!(v1.len(), 1500);
    assert_eq!(bits(&v1), bits(&v2));
    // And it is the default seed's (4) sequence.
    assert_eq!(bits(&v1), bits(&air_velocity(&spec(4), F_S, 1500).unwrap()));
}

#[test]
fn the_heading_turns_the_horizontal_components() {
    let at = |heading_deg: f64| {
        air_velocity(
            &turbulence_only(TurbulenceSpec {
                heading_deg,
                ..TurbulenceSpec::of(Intensity::Light)
            }),
            F_S,
            500,
        )
        .unwrap()
    };
    let (v0, v90, v30) = (at(0.0), at(90.0), at(30.0));
    let (s, c) = 30.0_f64.to_radians().sin_cos();
    for j in 0..500 {
        // u along +y and v along -x at 90 deg, exactly.
        assert_eq!(v90[j], [-v0[j][1], v0[j][0], v0[j][2]], "sample {j}");
        let r = [
            c * v0[j][0] - s * v0[j][1],
            s * v0[j][0] + c * v0[j][1],
            v0[j][2],
        ];
        for i in 0..3 {
            // One rotation's round-off.
            assert!((v30[j][i] - r[i]).abs() < 1e-14, "sample {j}");
        }
    }
}

#[test]
fn gust_is_one_minus_cosine() {
    let g = GustSpec {
        start_s: 1.0,
        gradient_s: 0.5,
        amplitude_m_s: [1.0, -3.0, 0.5],
    };
    assert_eq!(gust_velocity(&g, 1.0), [0.0; 3]);
    assert_eq!(gust_velocity(&g, 1.5), [1.0, -3.0, 0.5], "peak A at t0 + H");
    let end = gust_velocity(&g, 2.0);
    assert!(end.iter().all(|v| v.abs() < 1e-15), "{end:?}");
    assert_eq!(gust_velocity(&g, 0.999), [0.0; 3]);
    assert_eq!(gust_velocity(&g, 2.001), [0.0; 3]);
    assert_eq!(gust_velocity(&g, -5.0), [0.0; 3]);
    // A quarter of the way: A/2 (1 - cos(pi/2)) = A/2.
    let q = gust_velocity(&g, 1.25);
    for i in 0..3 {
        assert!((q[i] - 0.5 * g.amplitude_m_s[i]).abs() < 1e-15);
    }
    // Sampled at t_j = j / f_s on top of a steady wind.
    let spec = WindSpec {
        steady_m_s: [2.0, 0.0, 0.0],
        gust: Some(g.clone()),
        ..WindSpec::default()
    };
    let v = air_velocity(&spec, F_S, 150).unwrap();
    assert_eq!(v[49], [2.0, 0.0, 0.0]);
    assert_eq!(v[50], [2.0, 0.0, 0.0]);
    assert_eq!(v[75], [3.0, -3.0, 0.5]);
    assert!((v[100][1]).abs() < 1e-15 && (v[100][0] - 2.0).abs() < 1e-15);
    assert_eq!(v[101], [2.0, 0.0, 0.0]);
    for (j, a) in v.iter().enumerate() {
        let e = gust_velocity(&g, j as f64 / F_S);
        assert_eq!(*a, [2.0 + e[0], e[1], e[2]], "sample {j}");
    }
}

#[test]
fn steady_wind_alone_is_constant() {
    let spec = WindSpec {
        steady_m_s: [1.5, -0.25, 0.1],
        ..WindSpec::default()
    };
    let v = air_velocity(&spec, F_S, 777).unwrap();
    assert_eq!(v.len(), 777);
    assert!(v.iter().all(|a| *a == [1.5, -0.25, 0.1]));
    assert!(air_velocity(&spec, F_S, 0).unwrap().is_empty());
}

#[test]
fn bad_input_names_the_field() {
    let field = |e: ScenarioError| match e {
        ScenarioError::InvalidField { field, .. } => field,
        e => panic!("{e}"),
    };
    let spec = WindSpec {
        steady_m_s: [0.0, f64::NAN, 0.0],
        ..WindSpec::default()
    };
    assert_eq!(
        field(air_velocity(&spec, F_S, 10).unwrap_err()),
        "wind.steady_m_s[1]"
    );
    let spec = turbulence_only(TurbulenceSpec {
        airspeed_m_s: Some(-1.0),
        ..TurbulenceSpec::of(Intensity::Light)
    });
    assert_eq!(
        field(air_velocity(&spec, F_S, 10).unwrap_err()),
        "wind.turbulence.airspeed_m_s"
    );
    for f_s in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        assert_eq!(
            field(air_velocity(&WindSpec::default(), f_s, 10).unwrap_err()),
            "f_s"
        );
    }
    let e = air_velocity(
        &WindSpec::default(),
        F_S,
        rollnash_scenarios::limits::MAX_SAMPLES + 1,
    )
    .unwrap_err();
    println!("{e}");
    assert!(e.to_string().contains("MAX_SAMPLES"), "{e}");
    let spec = WindSpec {
        steady_m_s: [f64::MAX, 0.0, 0.0],
        gust: Some(GustSpec {
            amplitude_m_s: [f64::MAX, 0.0, 0.0],
            ..GustSpec::default()
        }),
        ..WindSpec::default()
    };
    let e = air_velocity(&spec, F_S, 100).unwrap_err();
    println!("{e}");
    // The gust starts at t = 1 s (sample 50, where it is 0); at sample 51 MAX + 1e-3 MAX
    // overflows.
    assert!(e.to_string().contains("sample 51 "), "{e}");
    assert_eq!(field(e), "wind");
    // Extreme but valid scales generate finite values: a tiny altitude (white in effect) and a
    // huge one-step ratio dt V / L.
    let spec = turbulence_only(TurbulenceSpec {
        altitude_m: 1e-200,
        ..TurbulenceSpec::of(Intensity::Severe)
    });
    let v = air_velocity(&spec, F_S, 100).unwrap();
    assert!(v.iter().flatten().all(|x| x.is_finite()));
    let spec = turbulence_only(TurbulenceSpec {
        airspeed_m_s: Some(1e-300),
        ..TurbulenceSpec::of(Intensity::Light)
    });
    let v = air_velocity(&spec, F_S, 100).unwrap();
    assert!(v.iter().flatten().all(|x| x.is_finite()));
}

#[test]
fn drag_force_is_quadratic_along_the_relative_velocity() {
    // v_rel = [3, 4, 0] - [0, 0, 0]: |v_rel| = 5, F = 0.5 * 1.2 * 0.02 * 5 * [3, 4, 0] = [0.18, 0.24, 0].
    let f = drag_force(1.2, 0.02, &[3.0, 4.0, 0.0], &[0.0; 3]);
    for (a, b) in f.iter().zip([0.18, 0.24, 0.0]) {
        assert!((a - b).abs() < 1e-16, "{f:?}");
    }
    // Moving with the air: no drag.
    assert_eq!(
        drag_force(1.225, 0.02, &[1.0, -2.0, 0.5], &[1.0, -2.0, 0.5]),
        [0.0; 3]
    );
    // A body moving through still air is pushed back along its velocity, |F| = k |v|^2.
    let v = [0.3, -1.1, 0.7];
    let f = drag_force(1.225, 0.0037, &[0.0; 3], &v);
    let speed2: f64 = v.iter().map(|x| x * x).sum();
    let fn2: f64 = f.iter().map(|x| x * x).sum();
    assert!((fn2.sqrt() - 0.5 * 1.225 * 0.0037 * speed2).abs() < 1e-16);
    let cross = [
        f[1] * v[2] - f[2] * v[1],
        f[2] * v[0] - f[0] * v[2],
        f[0] * v[1] - f[1] * v[0],
    ];
    assert!(cross.iter().all(|c| c.abs() < 1e-18), "{cross:?}");
    assert!(f.iter().zip(&v).map(|(a, b)| a * b).sum::<f64>() < 0.0);
}

#[test]
fn drag_on_the_fleet_uses_each_bodys_velocity() {
    for n in [2, 3, 4] {
        let fleet = Fleet::new(FleetParams::regular(n, &Params::default()), 0.2).unwrap();
        let lay = fleet.layout();
        let x: Vec<f64> = (0..lay.nx())
            .map(|i| {
                if i % 2 == 0 {
                    0.1 * ((i * 7) % 5) as f64
                } else {
                    0.3 - 0.05 * (i % 13) as f64
                }
            })
            .collect();
        let spec = DragSpec::default();
        let mut drag = Drag::new(&spec, n);
        let v_air = [2.0, -1.0, 0.3];
        let mut fp = [f64::NAN; 3];
        let mut fd = vec![[f64::NAN; 3]; n];
        drag.forces(&fleet, &x, &v_air, &mut fp, &mut fd).unwrap();
        let vel = fleet.velocities(&x).unwrap();
        let rho = spec.air_density_kg_m3;
        assert_eq!(
            fp,
            drag_force(rho, spec.payload_cd_area_m2, &v_air, &vel.payload)
        );
        for j in 0..n {
            assert_eq!(
                fd[j],
                drag_force(rho, spec.drone_cd_area_m2, &v_air, &vel.drones[j])
            );
        }
        // Allocation-free once built.
        let before = ALLOCS.with(Cell::get);
        for _ in 0..10 {
            drag.forces(&fleet, &x, &v_air, &mut fp, &mut fd).unwrap();
        }
        assert_eq!(ALLOCS.with(Cell::get) - before, 0);
        // Bad input: wrong lengths, a fleet of another size, a non-finite air velocity.
        let e = drag
            .forces(&fleet, &x, &v_air, &mut fp, &mut fd[..n - 1])
            .unwrap_err();
        assert!(
            matches!(
                e,
                FleetError::Length {
                    what: "drone forces",
                    ..
                }
            ),
            "{e}"
        );
        let e = drag
            .forces(&fleet, &x[1..], &v_air, &mut fp, &mut fd)
            .unwrap_err();
        assert!(matches!(e, FleetError::Length { what: "x", .. }), "{e}");
        let e = Drag::new(&spec, n + 1)
            .forces(&fleet, &x, &v_air, &mut fp, &mut fd)
            .unwrap_err();
        assert!(
            matches!(
                e,
                FleetError::Length {
                    what: "drag buffers",
                    ..
                }
            ),
            "{e}"
        );
        let e = drag
            .forces(&fleet, &x, &[0.0, f64::NAN, 0.0], &mut fp, &mut fd)
            .unwrap_err();
        assert!(e.to_string().contains("v_air.y"), "{e}");
    }
}

/// The model's own air drag (`FleetWork::set_air_drag`, what the closed loop uses) equals the
/// drag of `Drag::forces` at the bodies' velocities applied as external forces (drones) and added
/// to w (payload), in the accelerations and the tensions, for 2 to 4 drones at moving states.
#[test]
fn model_air_drag_equals_external_drag_forces() {
    let spec = DragSpec::default();
    let air = [2.0, -5.0, 1.0];
    let k = |cda: f64| 0.5 * spec.air_density_kg_m3 * cda;
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let normal = Normal::new(0.0, 0.3).unwrap();
    for n in 2..=4 {
        let fleet = Fleet::new(FleetParams::regular(n, &Params::default()), 0.3).unwrap();
        let lay = fleet.layout();
        let mut x: Vec<f64> = (0..lay.nx()).map(|_| normal.sample(&mut rng)).collect();
        // Elevations near the trim's 45 deg.
        for j in 0..n {
            let c = lay.cable(j);
            x[2 * (c + 1)] += std::f64::consts::FRAC_PI_4;
        }
        let u: Vec<f64> = (0..lay.nu())
            .map(|r| if r % 4 == 0 { 6.5 } else { 0.01 })
            .collect();
        let w = [0.1, 0.2, -0.1];
        // (a) inside the model.
        let mut wa = fleet.workspace::<f64>();
        wa.set_air_drag(air, k(spec.payload_cd_area_m2), k(spec.drone_cd_area_m2))
            .unwrap();
        let (mut da, mut ta) = (vec![0.0; lay.nx()], vec![0.0; n]);
        fleet.dynamics(&x, &u, &w, &mut wa, &mut da).unwrap();
        fleet
            .cable_tensions_into(&x, &u, &w, &mut wa, &mut ta)
            .unwrap();
        // (b) the external forces of Drag::forces.
        let mut drag = Drag::new(&spec, n);
        let (mut fp, mut fd) = ([0.0; 3], vec![[0.0; 3]; n]);
        drag.forces(&fleet, &x, &air, &mut fp, &mut fd).unwrap();
        let mut wb = fleet.workspace::<f64>();
        wb.set_drone_forces(&fd).unwrap();
        let w2: Vec<f64> = (0..3).map(|i| w[i] + fp[i]).collect();
        let (mut db, mut tb) = (vec![0.0; lay.nx()], vec![0.0; n]);
        fleet.dynamics(&x, &u, &w2, &mut wb, &mut db).unwrap();
        fleet
            .cable_tensions_into(&x, &u, &w2, &mut wb, &mut tb)
            .unwrap();
        // Round-off of a few products in another order: 1e-12 relative.
        for (a, b) in da.iter().zip(&db).chain(ta.iter().zip(&tb)) {
            assert!(
                (a - b).abs() <= 1e-12 * (1.0 + b.abs()),
                "N = {n}: {a} vs {b}"
            );
        }
        let g = wa.drag().unwrap();
        assert!((g[0][1] - fp[1]).abs() < 1e-15 && (g[n][0] - fd[n - 1][0]).abs() < 1e-15);
        // Cleared: the plain model again, bit for bit.
        wa.clear_air_drag();
        let mut dc = vec![0.0; lay.nx()];
        fleet.dynamics(&x, &u, &w, &mut wa, &mut dc).unwrap();
        let mut dp = vec![0.0; lay.nx()];
        fleet
            .dynamics(&x, &u, &w, &mut fleet.workspace(), &mut dp)
            .unwrap();
        assert_eq!(dc, dp);
    }
}
