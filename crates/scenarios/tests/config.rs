//! Scenario files: the shipped paper scenarios equal the built-in ones, and bad files give errors
//! that name the field.

use rollnash_scenarios::config::{DisturbanceSpec, ReferenceSpec, Scenario};
use rollnash_scenarios::{ScenarioError, paper_scenario1, paper_scenario2};
use std::path::{Path, PathBuf};

fn repo_file(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(rel)
}

fn tmp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!(
        "rollnash-scen-config-{name}-{}",
        std::process::id()
    ));
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn shipped_scenarios_equal_builtins() {
    let s1 = Scenario::from_path(&repo_file("scenarios/paper-scenario1.toml")).unwrap();
    let s2 = Scenario::from_path(&repo_file("scenarios/paper-scenario2.toml")).unwrap();
    assert_eq!(s1, paper_scenario1());
    assert_eq!(s2, paper_scenario2());
    assert_eq!(s1.samples(), 400);
    assert_eq!(s2.samples(), 1500);
    assert_ne!(s1, s2);
}

#[test]
fn toml_round_trip() {
    for s in [paper_scenario1(), paper_scenario2()] {
        let text = s.to_toml_string().unwrap();
        let back = Scenario::from_toml_str(&text, None).unwrap();
        assert_eq!(back, s);
    }
}

#[test]
fn defaults_fill_a_minimal_file() {
    let s = Scenario::from_toml_str(
        "name = \"min\"\nduration_s = 2\n[reference]\nkind = \"pentagram\"\n[disturbance]\nkind = \"generated\"\n[disturbance.square]\n[disturbance.noise]\n",
        None,
    )
    .unwrap();
    assert_eq!(s.alpha_f_deg, 0.0);
    assert_eq!(s.beta_deg, 45.0);
    assert_eq!(s.start.position_m, [0.0; 3]);
    assert_eq!(
        s.reference,
        ReferenceSpec::Pentagram {
            circumradius_m: 1.5,
            lap_s: 30.0
        }
    );
    // Defaults of the generated disturbance are the paper's.
    assert_eq!(
        s.disturbance,
        rollnash_scenarios::builtin::paper_disturbance()
    );
    assert_eq!(s.controller.horizon_steps, 100);
    assert_eq!(s.design, rollnash_model::ModelParams::default());
    assert!(s.plant.is_none());
    assert_eq!(s.samples(), 100);
}

fn parse_err(text: &str) -> String {
    match Scenario::from_toml_str(text, None) {
        Ok(_) => panic!("expected an error for:\n{text}"),
        Err(e) => e.to_string(),
    }
}

const BASE: &str = "name = \"t\"\nduration_s = 1.0\n";

#[test]
fn unknown_fields_are_named() {
    let e = parse_err(&format!(
        "{BASE}durations = 3\n[reference]\nkind = \"hover\"\n[disturbance]\nkind = \"none\"\n"
    ));
    assert!(e.contains("durations"), "{e}");
    let e = parse_err(&format!(
        "{BASE}[reference]\nkind = \"pentagram\"\nradius = 2\n[disturbance]\nkind = \"none\"\n"
    ));
    assert!(e.contains("radius"), "{e}");
    let e = parse_err(&format!(
        "{BASE}[reference]\nkind = \"hover\"\n[disturbance]\nkind = \"generated\"\n[disturbance.square]\namplitude = 1\n"
    ));
    assert!(e.contains("amplitude"), "{e}");
    let e = parse_err(&format!(
        "{BASE}[reference]\nkind = \"hover\"\n[disturbance]\nkind = \"none\"\n[controller]\nrho_w3 = 1\n"
    ));
    assert!(e.contains("rho_w3"), "{e}");
    let e = parse_err(&format!(
        "{BASE}[reference]\nkind = \"hover\"\n[disturbance]\nkind = \"none\"\n[plant]\nm_x = 1\n"
    ));
    assert!(e.contains("m_x"), "{e}");
    let e = parse_err(&format!(
        "{BASE}[reference]\nkind = \"spiral\"\n[disturbance]\nkind = \"none\"\n"
    ));
    assert!(e.contains("spiral"), "{e}");
    // A pentagram's field given to a circle is refused by name.
    let e = parse_err(&format!(
        "{BASE}[reference]\nkind = \"circle\"\ncircumradius_m = 2\n[disturbance]\nkind = \"none\"\n"
    ));
    assert!(
        e.contains("`reference.circumradius_m` is not a field of reference kind = \"circle\"")
            && e.contains("its fields: radius_m, lap_s"),
        "{e}"
    );
}

/// `kind = "circle"`: defaults, bad values named, and the samples: the start is the top point,
/// every point is at the radius from the centre, the speed is 2 pi R / lap, a quarter lap is the
/// leftmost point, and a lap closes exactly; the velocity matches the positions' central
/// difference (a cross-check only).
#[test]
fn a_circle_reference_starts_at_its_top_and_runs_counter_clockwise() {
    let s = Scenario::from_toml_str(
        &format!("{BASE}[reference]\nkind = \"circle\"\n[disturbance]\nkind = \"none\"\n"),
        None,
    )
    .unwrap();
    assert_eq!(
        s.reference,
        ReferenceSpec::Circle {
            radius_m: 1.5,
            lap_s: 30.0
        }
    );
    let e = parse_err(&format!(
        "{BASE}[reference]\nkind = \"circle\"\nradius_m = -1\n[disturbance]\nkind = \"none\"\n"
    ));
    assert!(e.contains("reference.radius_m"), "{e}");
    let text = "name = \"c\"\nduration_s = 8.0\n[start]\nposition_m = [1.0, 2.0, 0.5]\n\
                [reference]\nkind = \"circle\"\nradius_m = 2.0\nlap_s = 4.0\n\
                [disturbance]\nkind = \"none\"\n";
    let s = Scenario::from_toml_str(text, None).unwrap();
    let files = s.load_files().unwrap();
    let l = s.leader_samples(&files).unwrap();
    let (r, lap, f_s) = (2.0, 4.0, s.f_s());
    let centre = [1.0, 0.0, 0.5];
    assert_eq!(l.refs[0].position_m, [1.0, 2.0, 0.5]);
    let speed = 2.0 * std::f64::consts::PI * r / lap;
    for (j, p) in l.refs.iter().enumerate().take(s.samples()) {
        let d = [
            p.position_m[0] - centre[0],
            p.position_m[1] - centre[1],
            p.position_m[2] - centre[2],
        ];
        assert!(
            (d[0].hypot(d[1]) - r).abs() < 1e-12 && d[2] == 0.0,
            "j = {j}"
        );
        let v = p.velocity_m_s;
        assert!((v[0].hypot(v[1]) - speed).abs() < 1e-12, "j = {j}");
        // Counter-clockwise: the velocity is the radius turned by +90 degrees.
        assert!((v[0] + d[1] * speed / r).abs() < 1e-12 && (v[1] - d[0] * speed / r).abs() < 1e-12);
    }
    let quarter = (lap * f_s / 4.0) as usize;
    let q = l.refs[quarter].position_m;
    assert!(
        (q[0] - (centre[0] - r)).abs() < 1e-12 && (q[1] - centre[1]).abs() < 1e-12,
        "{q:?}"
    );
    let one_lap = (lap * f_s) as usize;
    assert_eq!(l.refs[one_lap].position_m, l.refs[0].position_m);
    let dt = 1.0 / f_s;
    for j in [1, 37, 150] {
        let (a, b) = (l.refs[j - 1].position_m, l.refs[j + 1].position_m);
        let v = l.refs[j].velocity_m_s;
        for k in 0..2 {
            let fd = (b[k] - a[k]) / (2.0 * dt);
            assert!(
                (fd - v[k]).abs() < 1e-3 * speed,
                "j = {j}: {fd} vs {}",
                v[k]
            );
        }
    }
}

#[test]
fn invalid_values_are_named() {
    let tail = "[reference]\nkind = \"hover\"\n[disturbance]\nkind = \"none\"\n";
    let cases: &[(&str, &str)] = &[
        ("name = \"t\"\nduration_s = -1.0\n", "duration_s"),
        ("name = \"t\"\nduration_s = 0.001\n", "duration_s"),
        ("name = \"\"\nduration_s = 1.0\n", "name"),
        (
            "name = \"t\"\nduration_s = 1.0\nbeta_deg = 90.0\n",
            "beta_deg",
        ),
        (
            "name = \"t\"\nduration_s = 1.0\nalpha_f_deg = nan\n",
            "alpha_f_deg",
        ),
    ];
    for (head, field) in cases {
        let e = parse_err(&format!("{head}{tail}"));
        assert!(e.contains(&format!("`{field}`")), "{field}: {e}");
    }
    let e = parse_err(&format!(
        "{BASE}[reference]\nkind = \"pentagram\"\ncircumradius_m = -1\n[disturbance]\nkind = \"none\"\n"
    ));
    assert!(e.contains("reference.circumradius_m"), "{e}");
    let e = parse_err(&format!(
        "{BASE}[reference]\nkind = \"hover\"\n[disturbance]\nkind = \"generated\"\n[disturbance.square]\nduty = 1.5\n"
    ));
    assert!(e.contains("disturbance.square.duty"), "{e}");
    let e = parse_err(&format!(
        "{BASE}[reference]\nkind = \"hover\"\n[disturbance]\nkind = \"generated\"\n[disturbance.noise]\nsigma_n = -0.1\n"
    ));
    assert!(e.contains("disturbance.noise.sigma_n"), "{e}");
    let e = parse_err(&format!("{BASE}{tail}[controller]\nrho_w1 = 0\n"));
    assert!(e.contains("controller.rho_w1"), "{e}");
    let e = parse_err(&format!("{BASE}{tail}[controller]\nhorizon_steps = 0\n"));
    assert!(e.contains("controller.horizon_steps"), "{e}");
    let e = parse_err(&format!("{BASE}{tail}[plant]\nm_p = -0.2\n"));
    assert!(e.contains("plant") && e.contains("m_p"), "{e}");
    let e = parse_err(&format!("{BASE}{tail}[plant]\nf_s = 100.0\n"));
    assert!(e.contains("plant.f_s"), "{e}");
    let e = parse_err(&format!("{BASE}{tail}[design]\nl_r = 0\n"));
    assert!(e.contains("design") && e.contains("l_r"), "{e}");
}

#[test]
fn bad_csv_paths_are_named() {
    let text = format!(
        "{BASE}[reference]\nkind = \"hover\"\n[disturbance]\nkind = \"csv\"\nfile = \"missing-disturbance.csv\"\n"
    );
    // Parsing is pure; the files are read (and their errors named) by load_files.
    let s = Scenario::from_toml_str(&text, Some(Path::new("/nonexistent-dir"))).unwrap();
    match s.load_files() {
        Err(ScenarioError::Io { field, path, .. }) => {
            assert_eq!(field, "disturbance.file");
            assert_eq!(path, Path::new("/nonexistent-dir/missing-disturbance.csv"));
        }
        other => panic!("expected an Io error, got {other:?}"),
    }
    let text = format!(
        "{BASE}[reference]\nkind = \"waypoints\"\nfile = \"nope.csv\"\n[disturbance]\nkind = \"none\"\n"
    );
    let e = Scenario::from_toml_str(&text, None)
        .unwrap()
        .load_files()
        .unwrap_err();
    assert!(
        matches!(
            e,
            ScenarioError::Io {
                field: "reference.file",
                ..
            }
        ),
        "{e:?}"
    );
    assert!(e.to_string().contains("nope.csv"), "{e}");
}

#[test]
fn csv_paths_resolve_relative_to_the_scenario_file() {
    let dir = tmp_dir("relative");
    std::fs::create_dir_all(dir.join("data")).unwrap();
    std::fs::write(dir.join("data/wp.csv"), "t,x,y,z\n0,0,0,0\n1,1,0,0\n").unwrap();
    let mut d = String::from("t,Fx,Fy,Fz\n");
    for j in 0..50 {
        d.push_str(&format!("{},0,0.1,0\n", j as f64 / 50.0));
    }
    std::fs::write(dir.join("data/w.csv"), d).unwrap();
    let toml = format!(
        "{BASE}[reference]\nkind = \"waypoints\"\nfile = \"data/wp.csv\"\n[disturbance]\nkind = \"csv\"\nfile = \"data/w.csv\"\n"
    );
    let path = dir.join("s.toml");
    std::fs::write(&path, toml).unwrap();
    let s = Scenario::from_path(&path).unwrap();
    let files = s.load_files().unwrap();
    assert_eq!(files.waypoints.as_ref().map(|w| w.times().len()), Some(2));
    assert_eq!(files.disturbance.as_ref().map(Vec::len), Some(50));
    match (&s.reference, &s.disturbance) {
        (ReferenceSpec::Waypoints { file }, DisturbanceSpec::Csv { file: f2 }) => {
            assert_eq!(file, &dir.join("data/wp.csv"));
            assert_eq!(f2, &dir.join("data/w.csv"));
        }
        other => panic!("unexpected {other:?}"),
    }
    // A disturbance CSV with the wrong number of rows is rejected when the files are loaded.
    let toml = "name = \"t\"\nduration_s = 2.0\n[reference]\nkind = \"hover\"\n[disturbance]\nkind = \"csv\"\nfile = \"data/w.csv\"\n";
    std::fs::write(&path, toml).unwrap();
    let e = Scenario::from_path(&path)
        .unwrap()
        .load_files()
        .unwrap_err();
    assert!(
        matches!(
            e,
            ScenarioError::Csv {
                field: "disturbance.file",
                ..
            }
        ),
        "{e:?}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// A long coalition list in an error is cut to its first 20 drones and its length, so the message
/// stays readable (a 2999-drone list made a 15 kB one).
#[test]
fn long_coalitions_are_cut_in_errors() {
    let list: Vec<String> = (1..3000).map(|d| d.to_string()).collect();
    let text = format!(
        "name = \"t\"\ndrones = 3\nduration_s = 1\n[reference]\nkind = \"hover\"\n[disturbance]\nkind = \"none\"\n[controller]\ncoalitions = [[{}]]\n",
        list.join(", ")
    );
    let e = rollnash_scenarios::Scenario::from_toml_str(&text, None)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("controller.coalitions[0]") && e.contains("(2999 drones)"),
        "{e}"
    );
    assert!(e.len() < 400, "{} bytes: {e}", e.len());
}

#[test]
fn q_scaling_is_read_validated_and_round_trips() {
    let base = std::fs::read_to_string(repo_file("scenarios/paper-scenario2.toml")).unwrap();
    let text = format!(
        "{base}\n[controller.q_scaling.q1]\nposition = 2.5\ncables = 0.5\n[controller.q_scaling.q2]\nothers_attitude = 3.0\n"
    );
    let s = Scenario::from_toml_str(&text, None).unwrap();
    let q = s.controller.q_scaling;
    assert_eq!((q.q1.position, q.q1.cables, q.q1.velocity), (2.5, 0.5, 1.0));
    assert_eq!(q.q2.others_attitude, 3.0);
    let back = Scenario::from_toml_str(&s.to_toml_string().unwrap(), None).unwrap();
    assert_eq!(back, s);
    // The default scaling is not written, so existing files keep their text.
    assert!(
        !paper_scenario2()
            .to_toml_string()
            .unwrap()
            .contains("q_scaling")
    );

    let bad = format!("{base}\n[controller.q_scaling.q2]\ncables = -1.0\n");
    let e = Scenario::from_toml_str(&bad, None).unwrap_err().to_string();
    assert!(e.contains("controller.q_scaling.q2.cables"), "{e}");
    assert!(e.contains("must be in [1e-6, 1000000]"), "{e}");
    // Beyond the weight range the game's stages are singular: refused naming the field.
    let huge = format!("{base}\n[controller.q_scaling.q1]\nposition = 1e300\n");
    let e = Scenario::from_toml_str(&huge, None)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("controller.q_scaling.q1.position` = 1e300: must be in [1e-6, 1000000]"),
        "{e}"
    );
    let unknown = format!("{base}\n[controller.q_scaling.q1]\nyaw = 1.0\n");
    let e = Scenario::from_toml_str(&unknown, None)
        .unwrap_err()
        .to_string();
    assert!(e.contains("yaw"), "{e}");
}
