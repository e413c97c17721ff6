//! Parameter files of either model (`ModelParams`): the two-drone keys read exactly as `Params`, a
//! `drones` array with its per-drone defaults, both inertia forms, every error naming its field, the
//! round trip, and the form embedded in another file's table.

use rollnash_model::{
    DroneParams, FleetError, FleetParams, MAX_DRONES, ModelParams, ModelParamsError, ParamError,
    Params,
};
use serde::Deserialize;

const TABLE1_INERTIA: [[f64; 3]; 3] = [[0.0023, 0.0, 0.0], [0.0, 0.0028, 0.0], [0.0, 0.0, 0.0046]];

fn fleet(p: ModelParams) -> FleetParams {
    match p {
        ModelParams::Fleet(f) => f,
        other => panic!("expected a fleet, got {other:?}"),
    }
}

/// The message of a parse error (panics on any other outcome).
fn parse_message(r: Result<ModelParams, ModelParamsError>, format: &str) -> String {
    match r {
        Err(ModelParamsError::Params(ParamError::Parse { format: f, message })) => {
            assert_eq!(f, format);
            message
        }
        other => panic!("expected a {format} parse error, got {other:?}"),
    }
}

fn assert_contains(text: &str, parts: &[&str]) {
    for p in parts {
        assert!(text.contains(p), "{text:?} lacks {p:?}");
    }
}

#[test]
fn default_is_table1_with_two_drones() {
    let p = ModelParams::default();
    assert_eq!(p, ModelParams::TwoDrone(Params::default()));
    assert_eq!(p.drones(), 2);
    assert_eq!(p.f_s(), 50.0);
    p.validate().unwrap();
    assert_eq!(
        p.fleet(None).unwrap(),
        FleetParams::regular(2, &Params::default())
    );
}

#[test]
fn two_drone_files_read_exactly_as_params() {
    let tomls = [
        "",
        "m_p = 0.3\n",
        "m_q1 = 0.6\nm_q2 = 0.5\nl_r = 1.5\ng = 9.8\nf_s = 100\n",
        "inertia_q2 = [[0.003, 1e-4, 0], [1e-4, 0.004, 0], [0, 0, 0.005]]\nm_p = 1\n",
    ];
    for t in tomls {
        let p = Params::from_toml_str(t).unwrap();
        let m = ModelParams::from_toml_str(t).unwrap();
        assert_eq!(m, ModelParams::TwoDrone(p.clone()), "{t:?}");
        // Byte for byte: the serialized forms agree too.
        assert_eq!(m.to_toml_string(), p.to_toml_string());
        assert_eq!(m.to_json_string(), p.to_json_string());
        let j = p.to_json_string();
        assert_eq!(
            ModelParams::from_json_str(&j).unwrap(),
            ModelParams::TwoDrone(Params::from_json_str(&j).unwrap())
        );
    }
    // The same validation errors, unchanged.
    for t in [
        "m_q1 = -1.0\n",
        "f_s = 1e9\n",
        "inertia_q2 = [[nan, 0, 0], [0, 1, 0], [0, 0, 1]]\n",
    ] {
        let a = Params::from_toml_str(t).unwrap_err().to_string();
        let b = ModelParams::from_toml_str(t).unwrap_err().to_string();
        assert_eq!(a, b);
    }
    // The same wrong-type message (line, column, field).
    let t = "m_q1 = 0.55\nm_p = \"heavy\"\n";
    let a = Params::from_toml_str(t).unwrap_err().to_string();
    let b = ModelParams::from_toml_str(t).unwrap_err().to_string();
    assert_eq!(a, b);
    assert_contains(&b, &["line 2, column 7", "field `m_p`", "expected f64"]);
    let j = "{\"m_q1\": 0.55,\n \"m_p\": \"heavy\"}";
    assert_eq!(
        Params::from_json_str(j).unwrap_err().to_string(),
        ModelParams::from_json_str(j).unwrap_err().to_string()
    );
    // JSON null is refused as Params refuses it.
    let m = parse_message(ModelParams::from_json_str(r#"{"m_p": null}"#), "JSON");
    assert_contains(&m, &["field `m_p`", "expected f64"]);
    assert!(Params::from_json_str(r#"{"m_p": null}"#).is_err());
}

#[test]
fn fleet_files_in_toml_and_json_with_defaults_per_drone() {
    let toml = "m_p = 0.3\n\n[[drones]]\nm_q = 0.7\n\n[[drones]]\nl_r = 1.2\n\n[[drones]]\nazimuth_deg = 200\ninertia_q = [0.001, 0.002, 0.003]\n";
    let json = r#"{"m_p": 0.3, "drones": [{"m_q": 0.7}, {"l_r": 1.2}, {"azimuth_deg": 200, "inertia_q": [0.001, 0.002, 0.003]}]}"#;
    let inline = "m_p = 0.3\ndrones = [{ m_q = 0.7 }, { l_r = 1.2 }, { azimuth_deg = 200.0, inertia_q = [0.001, 0.002, 0.003] }]\n";
    let t1 = Params::default();
    let expected = FleetParams {
        m_p: 0.3,
        g: t1.g,
        f_s: t1.f_s,
        drones: vec![
            DroneParams {
                m_q: 0.7,
                inertia_q: t1.inertia_q1,
                l_r: 1.0,
                azimuth_deg: 0.0,
            },
            DroneParams {
                m_q: t1.m_q2,
                inertia_q: t1.inertia_q2,
                l_r: 1.2,
                azimuth_deg: 120.0,
            },
            DroneParams {
                m_q: t1.m_q2,
                inertia_q: [[0.001, 0.0, 0.0], [0.0, 0.002, 0.0], [0.0, 0.0, 0.003]],
                l_r: 1.0,
                azimuth_deg: 200.0,
            },
        ],
    };
    for m in [
        ModelParams::from_toml_str(toml).unwrap(),
        ModelParams::from_toml_str(inline).unwrap(),
        ModelParams::from_json_str(json).unwrap(),
    ] {
        assert_eq!(m.drones(), 3);
        assert_eq!(m.fleet(None).unwrap(), expected);
        assert_eq!(m.fleet(Some(3)).unwrap(), expected);
        assert_eq!(fleet(m), expected);
    }
}

#[test]
fn a_fleet_file_without_keys_is_the_regular_polygon_of_table1() {
    for n in 2..=MAX_DRONES {
        let toml = "[[drones]]\n".repeat(n);
        let f = fleet(ModelParams::from_toml_str(&toml).unwrap());
        assert_eq!(f, FleetParams::regular(n, &Params::default()), "N = {n}");
        for (j, d) in f.drones.iter().enumerate() {
            assert_eq!(d.azimuth_deg, 360.0 * j as f64 / n as f64);
        }
    }
    let f = fleet(ModelParams::from_json_str(r#"{"drones": [{}, {}, {}, {}]}"#).unwrap());
    let az: Vec<f64> = f.drones.iter().map(|d| d.azimuth_deg).collect();
    assert_eq!(az, [0.0, 90.0, 180.0, 270.0]);
    // A given azimuth leaves the others on the polygon of N.
    let f =
        fleet(ModelParams::from_json_str(r#"{"drones": [{}, {"azimuth_deg": -45}, {}]}"#).unwrap());
    let az: Vec<f64> = f.drones.iter().map(|d| d.azimuth_deg).collect();
    assert_eq!(az, [0.0, -45.0, 240.0]);
}

#[test]
fn inertia_takes_the_diagonal_or_the_full_matrix() {
    let full = [[0.003, 1e-4, 0.0], [1e-4, 0.004, 0.0], [0.0, 0.0, 0.005]];
    let toml = "[[drones]]\ninertia_q = [1, 2, 3]\n\n[[drones]]\ninertia_q = [[0.003, 1e-4, 0], [1e-4, 0.004, 0], [0, 0, 0.005]]\n";
    let f = fleet(ModelParams::from_toml_str(toml).unwrap());
    assert_eq!(
        f.drones[0].inertia_q,
        [[1.0, 0.0, 0.0], [0.0, 2.0, 0.0], [0.0, 0.0, 3.0]]
    );
    assert_eq!(f.drones[1].inertia_q, full);
    let json = r#"{"drones": [{"inertia_q": [0.0023, 0.0028, 0.0046]}, {"inertia_q": [[0.003, 1e-4, 0], [1e-4, 0.004, 0], [0, 0, 0.005]]}]}"#;
    let f = fleet(ModelParams::from_json_str(json).unwrap());
    assert_eq!(f.drones[0].inertia_q, TABLE1_INERTIA);
    assert_eq!(f.drones[1].inertia_q, full);

    // Malformed inertias name the drone's field (0-based index, as serde paths count).
    let bad: [(&str, &[&str]); 5] = [
        (
            "[[drones]]\n[[drones]]\ninertia_q = [1, 2]\n",
            &[
                "line 3",
                "field `drones[1].inertia_q`",
                "invalid length 2",
                "diagonal [Ixx, Iyy, Izz]",
            ],
        ),
        (
            "[[drones]]\ninertia_q = [1, 2, 3, 4]\n[[drones]]\n",
            &["field `drones[0].inertia_q`", "invalid length 4"],
        ),
        (
            "[[drones]]\ninertia_q = [1, [0, 1, 0], 3]\n[[drones]]\n",
            &["field `drones[0].inertia_q`", "mixes numbers and rows"],
        ),
        (
            "[[drones]]\ninertia_q = [[1, 0, 0], [0, 1], [0, 0, 1]]\n[[drones]]\n",
            &[
                "field `drones[0].inertia_q[1]`",
                "invalid length 2",
                "row of three numbers",
            ],
        ),
        (
            "[[drones]]\ninertia_q = [1, \"x\", 3]\n[[drones]]\n",
            &[
                "field `drones[0].inertia_q[1]`",
                "invalid type: string \"x\"",
                "a number",
            ],
        ),
    ];
    for (t, parts) in bad {
        let m = parse_message(ModelParams::from_toml_str(t), "TOML");
        assert_contains(&m, parts);
    }
    let m = parse_message(
        ModelParams::from_json_str(
            r#"{"drones": [{}, {"inertia_q": [[1, 0, 0, 0], [0, 1, 0], [0, 0, 1]]}]}"#,
        ),
        "JSON",
    );
    assert_contains(&m, &["field `drones[1].inertia_q[0]`", "invalid length 4"]);
    // A diagonal that is not positive definite is validation's, naming the drone.
    let e =
        ModelParams::from_toml_str("[[drones]]\n[[drones]]\ninertia_q = [1, 0, 1]\n").unwrap_err();
    assert_contains(
        &e.to_string(),
        &["drone 2", "inertia `inertia_q` is not positive definite"],
    );
}

#[test]
fn unknown_keys_are_errors_at_the_top_and_in_a_drone() {
    let m = parse_message(
        ModelParams::from_toml_str("m_p = 0.2\ncable = 1.0\n"),
        "TOML",
    );
    assert_contains(&m, &["line 2", "unknown field `cable`", "`drones`"]);
    let m = parse_message(
        ModelParams::from_toml_str("[[drones]]\nm_q = 0.5\n\n[[drones]]\nmass = 0.5\n"),
        "TOML",
    );
    assert_contains(
        &m,
        &[
            "line 5",
            "drones[1]",
            "unknown field `mass`",
            "expected one of `m_q`, `inertia_q`, `l_r`, `azimuth_deg`",
        ],
    );
    let m = parse_message(
        ModelParams::from_json_str(r#"{"drones": [{"m_q": 0.5}, {"mass": 0.5}]}"#),
        "JSON",
    );
    assert_contains(&m, &["drones[1]", "unknown field `mass`", "line 1"]);
}

#[test]
fn two_drone_keys_beside_drones_are_errors_naming_the_key() {
    let cases = [
        ("m_q1", "m_q1 = 0.6\n", "m_q"),
        ("m_q2", "m_q2 = 0.6\n", "m_q"),
        ("l_r", "l_r = 2\n", "l_r"),
        (
            "inertia_q1",
            "inertia_q1 = [[1, 0, 0], [0, 1, 0], [0, 0, 1]]\n",
            "inertia_q",
        ),
        (
            "inertia_q2",
            "inertia_q2 = [[1, 0, 0], [0, 1, 0], [0, 0, 1]]\n",
            "inertia_q",
        ),
    ];
    for (key, line, per_drone) in cases {
        let t = format!("{line}[[drones]]\n[[drones]]\n");
        let m = parse_message(ModelParams::from_toml_str(&t), "TOML");
        let want =
            format!("`{key}` is a two-drone key; with `drones` give each drone's `{per_drone}`");
        assert_contains(&m, &[&want]);
    }
    let m = parse_message(
        ModelParams::from_json_str(r#"{"drones": [{}, {}], "m_q1": 0.6}"#),
        "JSON",
    );
    assert_contains(&m, &["`m_q1` is a two-drone key"]);
}

#[test]
fn wrong_types_name_line_column_and_field() {
    let t = "m_p = 0.2\n\n[[drones]]\nm_q = 0.5\n\n[[drones]]\nm_q = \"heavy\"\n";
    let m = parse_message(ModelParams::from_toml_str(t), "TOML");
    assert_contains(
        &m,
        &["line 7, column 7", "field `drones[1].m_q`", "expected f64"],
    );
    let m = parse_message(ModelParams::from_toml_str("drones = 3\n"), "TOML");
    assert_contains(&m, &["line 1", "field `drones`", "expected a sequence"]);
    let j = "{\"drones\": [\n  {\"m_q\": 0.5},\n  {\"azimuth_deg\": true}\n]}";
    let m = parse_message(ModelParams::from_json_str(j), "JSON");
    assert_contains(
        &m,
        &["field `drones[1].azimuth_deg`", "expected f64", "line 3"],
    );
    // Trailing text after a JSON object.
    let m = parse_message(
        ModelParams::from_json_str(r#"{"drones": [{}, {}]} x"#),
        "JSON",
    );
    assert_contains(&m, &["trailing characters"]);
}

#[test]
fn drone_counts_outside_2_to_16_are_errors_naming_drones() {
    for n in [0, 1, MAX_DRONES + 1] {
        let t = "[[drones]]\n".repeat(n) + if n == 0 { "drones = []\n" } else { "" };
        let e = ModelParams::from_toml_str(&t).unwrap_err();
        assert!(
            matches!(e, ModelParamsError::DroneCount { drones } if drones == n),
            "{e:?}"
        );
        assert_contains(
            &e.to_string(),
            &[&format!(
                "`drones` must have 2 to 16 entries (rollnash_model::MAX_DRONES), got {n}"
            )],
        );
    }
}

#[test]
fn invalid_drone_values_name_the_drone_and_the_field() {
    let cases: [(&str, &[&str]); 5] = [
        (
            "[[drones]]\n[[drones]]\n[[drones]]\nm_q = 0\n",
            &["drone 3: parameter `m_q` must be > 0 (got 0)"],
        ),
        (
            "[[drones]]\nm_q = -0.5\n[[drones]]\n",
            &["drone 1: parameter `m_q` must be > 0 (got -0.5)"],
        ),
        (
            "[[drones]]\n[[drones]]\nl_r = 0\n",
            &["drone 2: parameter `l_r` must be > 0"],
        ),
        (
            "[[drones]]\n[[drones]]\nazimuth_deg = nan\n",
            &["drone 2: parameter `azimuth_deg` is not finite"],
        ),
        (
            "m_p = 0\n[[drones]]\n[[drones]]\n",
            &["parameter `m_p` must be > 0"],
        ),
    ];
    for (t, parts) in cases {
        let e = ModelParams::from_toml_str(t).unwrap_err();
        assert!(
            matches!(e, ModelParamsError::Fleet(FleetError::Param { .. })),
            "{e:?}"
        );
        assert_contains(&e.to_string(), parts);
    }
    let e = ModelParams::from_toml_str("f_s = 1e9\n[[drones]]\n[[drones]]\n").unwrap_err();
    assert_contains(&e.to_string(), &["parameter `f_s`", "[1, 100000] Hz"]);
}

#[test]
fn fleet_checks_the_number_of_drones_asked_for() {
    let two = ModelParams::default();
    assert_eq!(
        two.fleet(Some(5)).unwrap(),
        FleetParams::regular(5, &Params::default())
    );
    let three = ModelParams::from_toml_str("[[drones]]\n[[drones]]\n[[drones]]\n").unwrap();
    let e = three.fleet(Some(4)).unwrap_err();
    assert!(
        matches!(
            e,
            ModelParamsError::DroneCountMismatch { file: 3, asked: 4 }
        ),
        "{e:?}"
    );
    assert_contains(
        &e.to_string(),
        &["`drones` gives N = 3 but N = 4 was asked for: the two must agree"],
    );
    // f_s is set in both forms.
    let mut m = three.clone();
    m.set_f_s(100.0);
    assert_eq!(m.f_s(), 100.0);
    assert_eq!(m.fleet(None).unwrap().f_s, 100.0);
    let mut m = two.clone();
    m.set_f_s(25.0);
    assert_eq!(
        m,
        ModelParams::TwoDrone(Params {
            f_s: 25.0,
            ..Params::default()
        })
    );
}

#[test]
fn fleet_files_round_trip_through_toml_and_json() {
    let f = FleetParams {
        m_p: 0.123456789012345,
        g: 9.80665,
        f_s: 40.0,
        drones: vec![
            DroneParams {
                m_q: 0.61,
                inertia_q: [[0.0023, 1e-4, 0.0], [1e-4, 0.0028, 0.0], [0.0, 0.0, 0.0046]],
                l_r: 1.1,
                azimuth_deg: 0.0,
            },
            DroneParams {
                m_q: 0.5,
                inertia_q: TABLE1_INERTIA,
                l_r: 0.9,
                azimuth_deg: 100.0 / 3.0,
            },
            DroneParams {
                m_q: 0.55,
                inertia_q: TABLE1_INERTIA,
                l_r: 1.0,
                azimuth_deg: -170.0,
            },
        ],
    };
    let m = ModelParams::Fleet(f);
    let t = m.to_toml_string();
    assert!(t.contains("[[drones]]"), "{t}");
    assert_eq!(ModelParams::from_toml_str(&t).unwrap(), m, "{t}");
    let j = m.to_json_string();
    assert_eq!(ModelParams::from_json_str(&j).unwrap(), m, "{j}");

    let dir =
        std::env::temp_dir().join(format!("rollnash-model-params-file-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("f.toml"), &t).unwrap();
    std::fs::write(dir.join("f.Json"), &j).unwrap();
    assert_eq!(ModelParams::from_path(&dir.join("f.toml")).unwrap(), m);
    assert_eq!(ModelParams::from_path(&dir.join("f.Json")).unwrap(), m);
    std::fs::write(dir.join("f.yaml"), "m_p: 1").unwrap();
    assert!(matches!(
        ModelParams::from_path(&dir.join("f.yaml")),
        Err(ModelParamsError::Params(
            ParamError::UnsupportedExtension { .. }
        ))
    ));
    assert!(matches!(
        ModelParams::from_path(&dir.join("missing.toml")),
        Err(ModelParamsError::Params(ParamError::Io { .. }))
    ));
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A file that embeds the parameters as tables, as scenario files do with `[design]` and `[plant]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Outer {
    name: String,
    #[serde(default)]
    design: ModelParams,
    #[serde(default)]
    plant: Option<ModelParams>,
}

fn outer(text: &str) -> Result<Outer, String> {
    let de = toml::Deserializer::parse(text)
        .map_err(|e| rollnash_model::toml_error_message(text, "", &e))?;
    serde_path_to_error::deserialize(de)
        .map_err(|e| rollnash_model::toml_error_message(text, &e.path().to_string(), e.inner()))
}

#[test]
fn embedded_as_tables_of_another_file() {
    let o = outer("name = \"a\"\n").unwrap();
    assert_eq!(o.design, ModelParams::default());
    assert!(o.plant.is_none());

    let o = outer("name = \"a\"\n[design]\nm_p = 0.3\n[plant]\nm_q2 = 0.6\n").unwrap();
    assert_eq!(
        o.design,
        ModelParams::TwoDrone(Params {
            m_p: 0.3,
            ..Params::default()
        })
    );
    assert_eq!(
        o.plant,
        Some(ModelParams::TwoDrone(Params {
            m_q2: 0.6,
            ..Params::default()
        }))
    );

    let t = "name = \"a\"\n\n[design]\nm_p = 0.3\n\n[[design.drones]]\nm_q = 0.6\n\n[[design.drones]]\n\n[[design.drones]]\nazimuth_deg = 90\n\n[[plant.drones]]\n[[plant.drones]]\n";
    let o = outer(t).unwrap();
    assert_eq!(o.name, "a");
    let d = fleet(o.design);
    assert_eq!(d.m_p, 0.3);
    assert_eq!(d.drones.len(), 3);
    assert_eq!(d.drones[0].m_q, 0.6);
    assert_eq!(d.drones[1].azimuth_deg, 120.0);
    assert_eq!(d.drones[2].azimuth_deg, 90.0);
    assert_eq!(
        fleet(o.plant.unwrap()),
        FleetParams::regular(2, &Params::default())
    );

    // Errors keep their field path below the outer table.
    let e = outer("name = \"a\"\n[design]\n[[design.drones]]\n[[design.drones]]\nm_q = \"x\"\n")
        .unwrap_err();
    assert_contains(
        &e,
        &["line 5", "field `design.drones[1].m_q`", "expected f64"],
    );
    let e = outer("name = \"a\"\n[[design.drones]]\n[[design.drones]]\nmass = 1\n").unwrap_err();
    assert_contains(&e, &["line 4", "design.drones[1]", "unknown field `mass`"]);
    let e = outer("name = \"a\"\n[design]\nm_q1 = 0.5\n[[design.drones]]\n[[design.drones]]\n")
        .unwrap_err();
    assert_contains(&e, &["field `design`", "`m_q1` is a two-drone key"]);
    let e = outer("name = \"a\"\n[plant]\nm_p = \"x\"\n").unwrap_err();
    assert_contains(&e, &["line 3", "field `plant.m_p`", "expected f64"]);
}
