//! Actuator limits (`rollnash_scenarios::actuators`): the default rotor model's numbers by hand at
//! the paper's trim, clamping and counting, explicit overrides, every error, and an apply that
//! allocates nothing (counted by a global allocator wrapper, per thread).

use rollnash_linearize::fleet_trim;
use rollnash_model::{Fleet, FleetParams, Params};
use rollnash_scenarios::ScenarioError;
use rollnash_scenarios::actuators::{ActuatorLimits, Saturation};
use rollnash_scenarios::practical::ActuatorSpec;
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

struct Counting;

thread_local! {
    // Const-initialized: reading it never allocates, so it is safe inside the allocator.
    static ALLOCS: Cell<usize> = const { Cell::new(0) };
}

fn note_allocation() {
    // try_with: the thread's locals may already be gone while it is being torn down.
    let _ = ALLOCS.try_with(|c| c.set(c.get() + 1));
}

fn allocations() -> usize {
    ALLOCS.with(Cell::get)
}

#[allow(unsafe_code)]
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        note_allocation();
        // SAFETY: forwarding to the system allocator with the caller's layout.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: ptr came from System.alloc with this layout.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        note_allocation();
        // SAFETY: forwarding to the system allocator.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// The paper's two-drone trim input (alpha_F = 0, beta = 45 deg).
fn paper_trim() -> Vec<f64> {
    let fleet = Fleet::new(FleetParams::regular(2, &Params::default()), 0.0).unwrap();
    fleet_trim(&fleet, 45f64.to_radians()).unwrap().u
}

fn field_and_message(e: ScenarioError) -> (String, String) {
    let msg = e.to_string();
    match e {
        ScenarioError::InvalidField { field, .. } => (field, msg),
        other => panic!("expected InvalidField, got {other:?}"),
    }
}

#[test]
fn default_rotor_model_at_the_paper_trim() {
    let u = paper_trim();
    assert_eq!(u.len(), 8);
    let lim = ActuatorLimits::from_spec(&ActuatorSpec::default(), &u).unwrap();
    println!("paper trim u = {u:?}");
    println!("limits lower = {:?}", lim.lower);
    println!("limits upper = {:?}", lim.upper);
    for j in 0..2 {
        let fz = u[4 * j];
        // The brief's hand numbers are given to 4-5 digits: 5e-5 is half a unit of their last.
        assert!((fz - 6.4515).abs() < 5e-5, "drone {j}: Fz_trim = {fz}");
        let f_h = fz / 4.0;
        assert!((f_h - 1.6129).abs() < 5e-5, "f_h = {f_h}");
        let delta = f_h; // f_min = 0 and f_h < f_max - f_h = 2.39 N: the lower side binds.
        let (lo, hi) = (&lim.lower[4 * j..4 * j + 4], &lim.upper[4 * j..4 * j + 4]);
        assert_eq!((lo[0], hi[0]), (0.0, 16.0));
        assert!((hi[1] - 0.5474).abs() < 5e-5, "Mx_max = {}", hi[1]);
        assert!((hi[3] - 0.1032).abs() < 5e-5, "Mz_max = {}", hi[3]);
        // And the formulas themselves to round-off (a few ulps of a product of three factors).
        let mxy = 4.0 * 0.12 / 2f64.sqrt() * delta;
        let mz = 4.0 * 0.016 * delta;
        for (got, want) in [(hi[1], mxy), (hi[2], mxy), (hi[3], mz)] {
            assert!(
                (got - want).abs() <= 4.0 * f64::EPSILON * want,
                "{got} vs {want}"
            );
        }
        assert_eq!([lo[1], lo[2], lo[3]], [-hi[1], -hi[2], -hi[3]]);
    }
}

#[test]
fn the_upper_headroom_binds_near_full_thrust() {
    // f_h = 3 N of f_max = 4 N: delta = 1 N from above, not 3 N from below.
    let lim = ActuatorLimits::from_spec(&ActuatorSpec::default(), &[12.0, 0.0, 0.0, 0.0]).unwrap();
    let mxy = 4.0 * 0.12 / 2f64.sqrt();
    assert!((lim.upper[1] - mxy).abs() < 1e-15, "{}", lim.upper[1]);
    assert!((lim.upper[3] - 0.064).abs() < 1e-15, "{}", lim.upper[3]);
}

#[test]
fn clamping_and_counting() {
    let lim = ActuatorLimits {
        lower: vec![0.0, -1.0, -2.0, -0.5],
        upper: vec![10.0, 1.0, 2.0, 0.5],
    };
    let mut s = Saturation::new(lim.clone());
    assert_eq!(s.samples(), 0);
    assert_eq!(s.fractions(), vec![0.0; 4]);
    let mut a = [0.0; 4];
    // In range, and exactly on the bounds: not clamped.
    s.apply(&[5.0, -1.0, 2.0, 0.0], &mut a);
    assert_eq!(a, [5.0, -1.0, 2.0, 0.0]);
    // Above and below.
    s.apply(&[11.0, -1.5, 2.5, 0.1], &mut a);
    assert_eq!(a, [10.0, -1.0, 2.0, 0.1]);
    // NaN passes through and is not counted; infinities are clamped and counted.
    s.apply(&[f64::NAN, f64::INFINITY, f64::NEG_INFINITY, -0.6], &mut a);
    assert!(a[0].is_nan());
    assert_eq!(&a[1..], &[1.0, -2.0, -0.5]);
    s.apply(&[-0.1, 0.0, 0.0, 0.0], &mut a);
    assert_eq!(a, [0.0, 0.0, 0.0, 0.0]);
    assert_eq!(s.samples(), 4);
    assert_eq!(s.counts(), &[2, 2, 2, 1]);
    assert_eq!(s.fractions(), vec![0.5, 0.5, 0.5, 0.25]);
    assert_eq!(s.limits(), &lim);
    // Lengths that do not match the limits neither panic nor write past the slices: the extra
    // inputs are passed through unclamped and uncounted.
    let mut long = [0.0; 6];
    s.apply(&[20.0, 0.0, 0.0, 0.0, 99.0, -99.0], &mut long);
    assert_eq!(long, [10.0, 0.0, 0.0, 0.0, 99.0, -99.0]);
    let mut short = [0.0; 2];
    s.apply(&[20.0, 5.0, 1.0, 1.0], &mut short);
    assert_eq!(short, [10.0, 1.0]);
    assert_eq!(s.counts(), &[4, 3, 2, 1]);
}

#[test]
fn apply_allocates_nothing() {
    let mut s = Saturation::new(
        ActuatorLimits::from_spec(&ActuatorSpec::default(), &paper_trim()).unwrap(),
    );
    let mut a = vec![0.0; 8];
    let cmd: Vec<f64> = (0..8).map(|i| 3.0 * i as f64 - 10.0).collect();
    let before = allocations();
    for _ in 0..1000 {
        s.apply(&cmd, &mut a);
    }
    assert_eq!(allocations() - before, 0);
    assert_eq!(s.samples(), 1000);
}

#[test]
fn explicit_overrides() {
    let spec = ActuatorSpec {
        fz_min_n: Some(2.0),
        fz_max_n: Some(12.0),
        moment_max_nm: Some([0.3, 0.4, 0.05]),
        ..ActuatorSpec::default()
    };
    let lim = ActuatorLimits::from_spec(&spec, &paper_trim()).unwrap();
    for j in 0..2 {
        assert_eq!(&lim.lower[4 * j..4 * j + 4], &[2.0, -0.3, -0.4, -0.05]);
        assert_eq!(&lim.upper[4 * j..4 * j + 4], &[12.0, 0.3, 0.4, 0.05]);
    }
    // Only the thrust range given: the moments still come from the rotors.
    let spec = ActuatorSpec {
        fz_max_n: Some(12.0),
        ..ActuatorSpec::default()
    };
    let lim = ActuatorLimits::from_spec(&spec, &[8.0, 0.0, 0.0, 0.0]).unwrap();
    assert_eq!((lim.lower[0], lim.upper[0]), (0.0, 12.0));
    assert!((lim.upper[3] - 4.0 * 0.016 * 2.0).abs() < 1e-15);
}

#[test]
fn each_error_names_its_field() {
    let def = ActuatorSpec::default();
    // Drone 2's trim thrust above 4 f_max = 6.4 N (drone 1's 5 N is fine).
    let spec = ActuatorSpec {
        rotor_thrust_max_n: 1.6,
        ..def.clone()
    };
    let (f, m) = field_and_message(
        ActuatorLimits::from_spec(&spec, &[5.0, 0.0, 0.0, 0.0, 6.45, 0.0, 0.0, 0.0]).unwrap_err(),
    );
    println!("{m}");
    assert_eq!(f, "actuators.rotor_thrust_max_n");
    assert!(
        m.contains("drone 2's trim thrust 6.45 N is above actuators Fz_max = 6.4 N"),
        "{m}"
    );
    assert!(m.contains("cannot hover"), "{m}");
    // Above an explicit fz_max_n.
    let spec = ActuatorSpec {
        fz_max_n: Some(6.0),
        ..def.clone()
    };
    let (f, m) = field_and_message(ActuatorLimits::from_spec(&spec, &paper_trim()).unwrap_err());
    println!("{m}");
    assert_eq!(f, "actuators.fz_max_n");
    assert!(m.contains("drone 1's trim thrust"), "{m}");
    // Below the thrust range.
    let spec = ActuatorSpec {
        rotor_thrust_min_n: 2.0,
        ..def.clone()
    };
    let (f, m) = field_and_message(ActuatorLimits::from_spec(&spec, &paper_trim()).unwrap_err());
    println!("{m}");
    assert_eq!(f, "actuators.rotor_thrust_min_n");
    assert!(m.contains("is below actuators Fz_min = 8 N"), "{m}");
    // delta <= 0: the trim is in an explicit thrust range but beyond the rotors' (f_max = 1.5 N,
    // f_h = 1.6129 N).
    let spec = ActuatorSpec {
        rotor_thrust_max_n: 1.5,
        fz_max_n: Some(10.0),
        ..def.clone()
    };
    let (f, m) = field_and_message(ActuatorLimits::from_spec(&spec, &paper_trim()).unwrap_err());
    println!("{m}");
    assert_eq!(f, "actuators.rotor_thrust_max_n");
    assert!(m.contains("no headroom"), "{m}");
    // delta = 0 exactly: hover on the rotors' upper limit.
    let (f, m) =
        field_and_message(ActuatorLimits::from_spec(&def, &[16.0, 0.0, 0.0, 0.0]).unwrap_err());
    assert_eq!(f, "actuators.rotor_thrust_max_n");
    assert!(
        m.contains("delta = min(f_h - f_min, f_max - f_h) = 0 N"),
        "{m}"
    );
    // A trim moment beyond the limit.
    let (f, m) =
        field_and_message(ActuatorLimits::from_spec(&def, &[6.0, 0.0, 0.0, 0.2]).unwrap_err());
    println!("{m}");
    assert_eq!(f, "actuators.rotor_thrust_min_n");
    assert!(m.contains("trim Mz = 0.2 N m is outside"), "{m}");
    let spec = ActuatorSpec {
        moment_max_nm: Some([0.3, 0.3, 0.01]),
        ..def.clone()
    };
    let (f, _) =
        field_and_message(ActuatorLimits::from_spec(&spec, &[6.0, 0.0, -0.31, 0.0]).unwrap_err());
    assert_eq!(f, "actuators.moment_max_nm[1]");
    // Trim lengths.
    for bad in [&[6.0, 0.0, 0.0][..], &[], &[6.0, 0.0, 0.0, 0.0, 6.0]] {
        let (f, m) = field_and_message(ActuatorLimits::from_spec(&def, bad).unwrap_err());
        assert_eq!(f, "actuators");
        assert!(m.contains(&format!("{} entries", bad.len())), "{m}");
    }
    let (f, m) =
        field_and_message(ActuatorLimits::from_spec(&def, &[f64::NAN, 0.0, 0.0, 0.0]).unwrap_err());
    assert_eq!(f, "actuators");
    assert!(m.contains("entry 0 = NaN"), "{m}");
    // An invalid spec is rejected by its own validation.
    let spec = ActuatorSpec { arm_m: -0.1, ..def };
    let (f, _) = field_and_message(ActuatorLimits::from_spec(&spec, &paper_trim()).unwrap_err());
    assert_eq!(f, "actuators.arm_m");
}
