//! Parameter validation names the failing field; files round-trip; nothing panics on bad input.

use rollnash_model::{Model, ModelError, NQ, NW, NX, ParamError, Params, join_state};

fn field_of(e: &ParamError) -> String {
    match e {
        ParamError::NonFinite { field, .. } => field.clone(),
        ParamError::NonPositive { field, .. } => field.to_string(),
        ParamError::InertiaNotSymmetric { field, .. } => field.to_string(),
        ParamError::InertiaNotPositiveDefinite { field, .. } => field.to_string(),
        other => format!("{other}"),
    }
}

#[test]
fn table1_defaults_are_valid() {
    let p = Params::default();
    p.validate().unwrap();
    assert_eq!(p.m_q1, 0.55);
    assert_eq!(p.m_q2, 0.55);
    assert_eq!(p.m_p, 0.2);
    assert_eq!(p.l_r, 1.0);
    assert_eq!(
        p.inertia_q1,
        [[0.0023, 0.0, 0.0], [0.0, 0.0028, 0.0], [0.0, 0.0, 0.0046]]
    );
    assert_eq!(p.inertia_q2, p.inertia_q1);
    assert_eq!(p.g, 9.81);
    assert_eq!(p.f_s, 50.0);
}

#[test]
fn bad_scalars_name_their_field() {
    type Edit = fn(&mut Params);
    let cases: [(Edit, &str, &str); 12] = [
        (|p| p.m_q1 = -0.1, "m_q1", "NonPositive"),
        (|p| p.m_q2 = 0.0, "m_q2", "NonPositive"),
        (|p| p.m_p = f64::NAN, "m_p", "NonFinite"),
        (|p| p.l_r = 0.0, "l_r", "NonPositive"),
        (|p| p.l_r = f64::INFINITY, "l_r", "NonFinite"),
        (|p| p.g = 0.0, "g", "NonPositive"),
        (|p| p.g = -9.81, "g", "NonPositive"),
        (|p| p.f_s = 0.0, "f_s", "NonPositive"),
        (|p| p.f_s = -50.0, "f_s", "NonPositive"),
        (
            |p| p.inertia_q1[1][1] = f64::NAN,
            "inertia_q1[1][1]",
            "NonFinite",
        ),
        (
            |p| p.inertia_q2[0][2] = 0.001,
            "inertia_q2",
            "InertiaNotSymmetric",
        ),
        (
            |p| p.inertia_q2[2][2] = 0.0,
            "inertia_q2",
            "InertiaNotPositiveDefinite",
        ),
    ];
    for (edit, field, kind) in cases {
        let mut p = Params::default();
        edit(&mut p);
        let e = p.validate().unwrap_err();
        assert_eq!(field_of(&e), field, "{e}");
        assert!(format!("{e:?}").starts_with(kind), "{e:?}");
        assert!(
            e.to_string().contains(field.split('[').next().unwrap()),
            "{e}"
        );
        // Model::new validates too.
        assert!(Model::new(p, 0.0).is_err());
    }
}

#[test]
fn singular_and_indefinite_inertia_are_rejected() {
    let singular = [[1e-3, 1e-3, 0.0], [1e-3, 1e-3, 0.0], [0.0, 0.0, 4e-3]]; // rank 2
    let indefinite = [[2e-3, 3e-3, 0.0], [3e-3, 2e-3, 0.0], [0.0, 0.0, 4e-3]]; // eigenvalue -1e-3
    let negative = [[-2e-3, 0.0, 0.0], [0.0, 2e-3, 0.0], [0.0, 0.0, 4e-3]];
    for m in [singular, indefinite, negative] {
        let p = Params {
            inertia_q1: m,
            ..Params::default()
        };
        match p.validate() {
            Err(ParamError::InertiaNotPositiveDefinite { field, .. }) => {
                assert_eq!(field, "inertia_q1")
            }
            other => panic!("expected InertiaNotPositiveDefinite, got {other:?}"),
        }
    }
}

#[test]
fn nonfinite_formation_angle_is_rejected() {
    assert!(matches!(
        Model::new(Params::default(), f64::NAN),
        Err(ParamError::NonFiniteFormationAngle { .. })
    ));
}

#[test]
fn toml_and_json_round_trip() {
    let p = Params {
        m_q2: 0.61,
        m_p: 0.123456789012345,
        inertia_q1: [[0.0023, 1e-4, 0.0], [1e-4, 0.0028, 0.0], [0.0, 0.0, 0.0046]],
        ..Params::default()
    };
    let t = p.to_toml_string();
    assert_eq!(Params::from_toml_str(&t).unwrap(), p, "{t}");
    let j = p.to_json_string();
    assert_eq!(Params::from_json_str(&j).unwrap(), p, "{j}");
    let dir = std::env::temp_dir().join(format!("rollnash-model-params-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("p.toml"), &t).unwrap();
    std::fs::write(dir.join("p.JSON"), &j).unwrap();
    assert_eq!(Params::from_path(&dir.join("p.toml")).unwrap(), p);
    assert_eq!(Params::from_path(&dir.join("p.JSON")).unwrap(), p);
    std::fs::write(dir.join("p.yaml"), "m_p: 1").unwrap();
    assert!(matches!(
        Params::from_path(&dir.join("p.yaml")),
        Err(ParamError::UnsupportedExtension { .. })
    ));
    assert!(matches!(
        Params::from_path(&dir.join("missing.toml")),
        Err(ParamError::Io { .. })
    ));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn partial_files_take_table1_for_missing_fields() {
    let p = Params::from_toml_str("m_p = 0.3\n").unwrap();
    assert_eq!(
        p,
        Params {
            m_p: 0.3,
            ..Params::default()
        }
    );
    let p = Params::from_json_str(r#"{"l_r": 1.5}"#).unwrap();
    assert_eq!(p.l_r, 1.5);
}

#[test]
fn unknown_and_malformed_files_give_parse_errors() {
    let cases: [(&str, bool, &str); 6] = [
        ("m_p = 0.2\nmass_payload = 0.3\n", true, "mass_payload"),
        ("m_p = \n", true, ""),
        ("m_p = \"heavy\"\n", true, "m_p"),
        (
            "inertia_q1 = [[1.0, 0.0], [0.0, 1.0]]\n",
            true,
            "inertia_q1",
        ),
        (r#"{"m_p": 0.2, "cable": 1.0}"#, false, "cable"),
        (r#"{"m_p": 0.2"#, false, ""),
    ];
    for (text, is_toml, needle) in cases {
        let r = if is_toml {
            Params::from_toml_str(text)
        } else {
            Params::from_json_str(text)
        };
        match r {
            Err(ParamError::Parse { format, message }) => {
                assert_eq!(format, if is_toml { "TOML" } else { "JSON" });
                assert!(message.contains(needle), "{message:?} lacks {needle:?}");
            }
            other => panic!("{text:?}: expected Parse error, got {other:?}"),
        }
    }
    // Values that parse but are invalid are reported by validation, named.
    match Params::from_toml_str("m_q1 = -1.0\n") {
        Err(ParamError::NonPositive { field, .. }) => assert_eq!(field, "m_q1"),
        other => panic!("{other:?}"),
    }
    match Params::from_toml_str("inertia_q2 = [[nan, 0, 0], [0, 1, 0], [0, 0, 1]]\n") {
        Err(ParamError::NonFinite { field, .. }) => assert_eq!(field, "inertia_q2[0][0]"),
        other => panic!("{other:?}"),
    }
}

#[test]
fn nonfinite_states_inputs_disturbances_are_errors_not_panics() {
    let model = Model::new(Params::default(), 0.0).unwrap();
    let mut x = [0.0; NX];
    x[rollnash_model::index::pos(rollnash_model::index::BETA1)] = 0.7;
    x[rollnash_model::index::pos(rollnash_model::index::BETA2)] = 0.7;
    let mut bad = x;
    bad[5] = f64::NAN;
    assert!(matches!(
        model.dynamics(&bad, &[0.0; 8], &[0.0; NW]),
        Err(ModelError::NonFiniteState {
            index: 5,
            name: "dz1"
        })
    ));
    let mut u = [0.0; 8];
    u[6] = f64::INFINITY;
    assert!(matches!(
        model.dynamics(&x, &u, &[0.0; NW]),
        Err(ModelError::NonFiniteInput {
            index: 6,
            name: "My2"
        })
    ));
    assert!(matches!(
        model.cable_tensions(&x, &[0.0; 8], &[0.0, f64::NAN, 0.0]),
        Err(ModelError::NonFiniteDisturbance {
            index: 1,
            name: "FyP"
        })
    ));
    // Vertical cable: G singular, reported with the coordinate.
    let mut q = [0.0; NQ];
    q[rollnash_model::index::BETA1] = std::f64::consts::FRAC_PI_2;
    let e = model
        .dynamics(&join_state(&q, &[0.0; NQ]), &[0.0; 8], &[0.0; NW])
        .unwrap_err();
    assert!(
        matches!(e, ModelError::MassMatrixNotPositiveDefinite { .. }),
        "{e}"
    );
}
