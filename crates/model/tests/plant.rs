//! The one plant interface ([`Plant`]): the closed-form two-drone model and the N-drone model
//! for two drones give the same derivative, tensions and positions through it (to round-off),
//! wrong lengths and drag on the closed form are errors, and [`two_drone_params`] accepts exactly
//! the regular two-drone formation.

use rollnash_model::{Fleet, FleetParams, Model, ModelError, NX, Params, Plant, two_drone_params};

/// A state away from any trim: every coordinate and rate non-zero.
fn state() -> [f64; NX] {
    std::array::from_fn(|i| 0.05 * (i as f64 + 1.0) * if i % 3 == 0 { -1.0 } else { 1.0 })
}

#[test]
fn both_models_agree_through_the_interface() {
    let p = Params::default();
    for alpha_f in [0.0, 0.7] {
        let fleet = Fleet::new(FleetParams::regular(2, &p), alpha_f).unwrap();
        let closed = Model::new(two_drone_params(fleet.params()).unwrap(), alpha_f).unwrap();
        assert_eq!(Plant::layout(&closed), Plant::layout(&fleet));
        let x = state();
        let u = [9.0, 0.01, -0.02, 0.003, 8.5, -0.01, 0.02, -0.004];
        let w = [0.3, -0.2, 0.1];
        let (mut wc, mut wf) = (Plant::workspace(&closed), Plant::workspace(&fleet));
        let (mut dc, mut df) = ([0.0; NX], [0.0; NX]);
        Plant::dynamics(&closed, &x, &u, &w, &mut wc, &mut dc).unwrap();
        Plant::dynamics(&fleet, &x, &u, &w, &mut wf, &mut df).unwrap();
        let scale = df.iter().fold(1.0f64, |m, v| m.max(v.abs()));
        for i in 0..NX {
            assert!(
                (dc[i] - df[i]).abs() <= 1e-12 * scale,
                "dx[{i}]: {} vs {}",
                dc[i],
                df[i]
            );
        }
        let (mut tc, mut tf) = ([0.0; 2], [0.0; 2]);
        Plant::cable_tensions(&closed, &x, &u, &w, &mut wc, &mut tc).unwrap();
        Plant::cable_tensions(&fleet, &x, &u, &w, &mut wf, &mut tf).unwrap();
        for c in 0..2 {
            assert!(
                (tc[c] - tf[c]).abs() <= 1e-9 * tf[c].abs().max(1.0),
                "T_{c}: {tc:?} vs {tf:?}"
            );
        }
        let q: Vec<f64> = (0..13).map(|i| x[2 * i]).collect();
        let (mut bc, mut bf) = ([[0.0; 3]; 2], [[0.0; 3]; 2]);
        let pc = Plant::positions(&closed, &q, &mut bc).unwrap();
        let pf = Plant::positions(&fleet, &q, &mut bf).unwrap();
        for k in 0..3 {
            assert!((pc[k] - pf[k]).abs() <= 1e-12);
            for d in 0..2 {
                assert!((bc[d][k] - bf[d][k]).abs() <= 1e-12, "drone {d} axis {k}");
            }
        }
    }
}

#[test]
fn payload_mass_changes_alike() {
    let p = Params::default();
    let mut fleet = Fleet::new(FleetParams::regular(2, &p), 0.0).unwrap();
    let mut closed = Model::new(p.clone(), 0.0).unwrap();
    Plant::set_payload_mass(&mut fleet, 0.35).unwrap();
    Plant::set_payload_mass(&mut closed, 0.35).unwrap();
    assert_eq!(Plant::payload_mass(&closed), 0.35);
    let fresh = Model::new(Params { m_p: 0.35, ..p }, 0.0).unwrap();
    let (x, u, w) = (state(), [9.0; 8], [0.0; 3]);
    let (mut d1, mut d2) = ([0.0; NX], [0.0; NX]);
    Plant::dynamics(&closed, &x, &u, &w, &mut (), &mut d1).unwrap();
    Plant::dynamics(&fresh, &x, &u, &w, &mut (), &mut d2).unwrap();
    assert_eq!(
        d1, d2,
        "set_payload_mass equals a model built with that mass"
    );
    for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        assert!(matches!(
            Plant::set_payload_mass(&mut closed, bad),
            Err(ModelError::Param(_))
        ));
        assert!(Plant::set_payload_mass(&mut fleet, bad).is_err());
    }
    assert_eq!(
        Plant::payload_mass(&closed),
        0.35,
        "a refused mass changes nothing"
    );
}

#[test]
fn the_closed_form_names_wrong_lengths_and_has_no_drag() {
    let closed = Model::new(Params::default(), 0.0).unwrap();
    let w = [0.0; 3];
    let e =
        Plant::dynamics(&closed, &[0.0; 25], &[0.0; 8], &w, &mut (), &mut [0.0; NX]).unwrap_err();
    assert!(
        matches!(
            e,
            ModelError::Length {
                what: "state",
                expected: 26,
                found: 25
            }
        ),
        "{e}"
    );
    let e = Plant::cable_tensions(&closed, &state(), &[0.0; 8], &w, &mut (), &mut [0.0; 3])
        .unwrap_err();
    assert!(
        matches!(
            e,
            ModelError::Length {
                what: "tensions",
                expected: 2,
                found: 3
            }
        ),
        "{e}"
    );
    let e = Plant::positions(&closed, &[0.0; 12], &mut [[0.0; 3]; 2]).unwrap_err();
    assert!(
        matches!(
            e,
            ModelError::Length {
                what: "coordinates",
                ..
            }
        ),
        "{e}"
    );
    let e = Plant::set_air_drag(&closed, &mut (), [1.0, 0.0, 0.0], 0.1, 0.1).unwrap_err();
    assert!(matches!(e, ModelError::NoAirDrag), "{e}");
    assert!(<Model as Plant>::drag(&()).is_none());
}

#[test]
fn only_the_regular_two_drone_formation_has_a_closed_form() {
    let p = Params::default();
    assert_eq!(
        two_drone_params(&FleetParams::regular(2, &p)),
        Some(p.clone())
    );
    assert_eq!(two_drone_params(&FleetParams::regular(3, &p)), None);
    let mut turned = FleetParams::regular(2, &p);
    turned.drones[1].azimuth_deg = 170.0;
    assert_eq!(two_drone_params(&turned), None);
    let mut uneven = FleetParams::regular(2, &p);
    uneven.drones[1].l_r *= 1.5;
    assert_eq!(two_drone_params(&uneven), None);
}
