//! The disturbance generator: the square wave in samples, the seeded noise, CSV disturbances.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use rollnash_scenarios::ScenarioError;
use rollnash_scenarios::config::{NoiseSpec, SquareWaveSpec};
use rollnash_scenarios::disturbance::{SquareWaveSamples, generated_scalar};
use rollnash_scenarios::inputs::{read_disturbance_csv, write_disturbance_csv};
use std::path::PathBuf;

fn tmp(name: &str) -> PathBuf {
    std::env::temp_dir().join(format!(
        "rollnash-scen-dist-{name}-{}.csv",
        std::process::id()
    ))
}

#[test]
fn paper_square_wave_in_samples() {
    let s = SquareWaveSamples::from_spec(&SquareWaveSpec::default(), 50.0);
    assert_eq!(
        s,
        SquareWaveSamples {
            j_on: 50,
            j_period: 200,
            j_on_len: 100
        }
    );
    for j in 0..1500 {
        let expected = (50..150).contains(&j)
            || (250..350).contains(&j)
            || (450..550).contains(&j)
            || (j >= 650 && (j - 50) % 200 < 100);
        assert_eq!(s.is_on(j), expected, "sample {j}");
    }
    assert!(!s.is_on(49) && s.is_on(50) && s.is_on(149) && !s.is_on(150));
    assert!(!s.is_on(249) && s.is_on(250) && s.is_on(349) && !s.is_on(350));
    let d = generated_scalar(Some(&SquareWaveSpec::default()), None, 50.0, 400).unwrap();
    assert_eq!(d.len(), 400);
    assert!(d[..50].iter().all(|&v| v == 0.0));
    assert!(d[50..150].iter().all(|&v| v == 0.5));
    assert!(d[150..250].iter().all(|&v| v == 0.0));
    assert!(d[250..350].iter().all(|&v| v == 0.5));
    assert!(d[350..].iter().all(|&v| v == 0.0));
}

#[test]
fn noise_is_deterministic_per_seed_and_matches_the_documented_generator() {
    let n1 = NoiseSpec {
        sigma_n: 0.1,
        seed: 1,
    };
    let a = generated_scalar(None, Some(&n1), 50.0, 1500).unwrap();
    let b = generated_scalar(None, Some(&n1), 50.0, 1500).unwrap();
    assert_eq!(a, b);
    let c = generated_scalar(
        None,
        Some(&NoiseSpec {
            sigma_n: 0.1,
            seed: 2,
        }),
        50.0,
        1500,
    )
    .unwrap();
    assert_ne!(a, c);
    assert!(a.iter().zip(&c).filter(|(x, y)| x == y).count() < 5);
    // The documented generator, spelled out independently.
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let normal = Normal::new(0.0_f64, 0.1).unwrap();
    for (j, &v) in a.iter().enumerate() {
        assert_eq!(v.to_bits(), normal.sample(&mut rng).to_bits(), "sample {j}");
    }
    // A prefix of a longer run is the shorter run (one draw per sample, in order).
    let short = generated_scalar(None, Some(&n1), 50.0, 400).unwrap();
    assert_eq!(&a[..400], &short[..]);
    // Sample statistics: 1500 draws, sigma 0.1 -> the sample std within 10 %.
    let mean = a.iter().sum::<f64>() / a.len() as f64;
    let sd = (a.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (a.len() - 1) as f64).sqrt();
    assert!(mean.abs() < 0.01, "mean {mean}");
    assert!((sd - 0.1).abs() < 0.01, "sd {sd}");
    // Square wave plus noise is the sum of the two.
    let sq = generated_scalar(Some(&SquareWaveSpec::default()), None, 50.0, 1500).unwrap();
    let both = generated_scalar(Some(&SquareWaveSpec::default()), Some(&n1), 50.0, 1500).unwrap();
    for j in 0..1500 {
        assert_eq!(both[j], sq[j] + a[j]);
    }
}

#[test]
fn zero_sigma_gives_zero_noise() {
    let d = generated_scalar(
        None,
        Some(&NoiseSpec {
            sigma_n: 0.0,
            seed: 7,
        }),
        50.0,
        100,
    )
    .unwrap();
    assert!(d.iter().all(|&v| v == 0.0));
}

#[test]
fn csv_round_trip() {
    let m = 123;
    let w: Vec<[f64; 3]> = (0..m)
        .map(|j| {
            let t = j as f64;
            [0.1 * t.sin(), -1.0 / (t + 3.0), 1e-17 * t]
        })
        .collect();
    let p = tmp("roundtrip");
    write_disturbance_csv(&p, 50.0, &w).unwrap();
    let back = read_disturbance_csv(&p, m, 50.0).unwrap();
    assert_eq!(back, w, "bit-exact round trip");
    // The wrong sample count is rejected both ways.
    let e = read_disturbance_csv(&p, m + 1, 50.0).unwrap_err();
    assert!(matches!(e, ScenarioError::Csv { row: 0, .. }), "{e:?}");
    let e = read_disturbance_csv(&p, m - 1, 50.0).unwrap_err();
    assert!(
        matches!(e, ScenarioError::Csv { row, .. } if row == m),
        "{e:?}"
    );
    // The time column must match the sampling rate.
    let e = read_disturbance_csv(&p, m, 100.0).unwrap_err();
    assert!(matches!(e, ScenarioError::Csv { row: 2, .. }), "{e:?}");
    std::fs::remove_file(&p).ok();
}

#[test]
fn bad_csv_errors_name_the_row() {
    let cases: &[(&str, usize, &str)] = &[
        ("t,Fx,Fy\n0,0,0\n", 0, "header"),
        ("t,Fx,Fy,Fz\n0,0,0,0\n0.02,0,abc,0\n", 2, "Fy"),
        ("t,Fx,Fy,Fz\n0,0,0,0\n0.02,0,0\n", 2, "columns"),
        ("t,Fx,Fy,Fz\n0,0,0,0\n0.03,0,0,0\n", 2, "t = 0.03"),
        ("t,Fx,Fy,Fz\n0,0,0,0\n0.02,inf,0,0\n", 2, "Fx"),
    ];
    for (i, (text, row, needle)) in cases.iter().enumerate() {
        let p = tmp(&format!("bad{i}"));
        std::fs::write(&p, text).unwrap();
        match read_disturbance_csv(&p, 2, 50.0) {
            Err(ScenarioError::Csv {
                row: r,
                reason,
                field,
                ..
            }) => {
                assert_eq!(field, "disturbance.file");
                assert_eq!(r, *row, "case {i}: {reason}");
                assert!(reason.contains(needle), "case {i}: {reason}");
            }
            other => panic!("case {i}: expected a CSV error, got {other:?}"),
        }
        std::fs::remove_file(&p).ok();
    }
    let e = read_disturbance_csv(&tmp("does-not-exist"), 2, 50.0).unwrap_err();
    assert!(matches!(
        e,
        ScenarioError::Io {
            field: "disturbance.file",
            ..
        }
    ));
}
