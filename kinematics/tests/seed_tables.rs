//! Loading the seed's data files: every embedded table parses, and invalid fixtures
//! (`tests/data/invalid-*.toml`) produce errors that name the bad field.

use kinematics::maneuver::{Appendix, Maneuver, TableStatus, TrendFile};
use kinematics::seed::{SeedError, parse_global_wingbeat, parse_trend_table};
use kinematics::wingbeat::{Angle, Stroke};

fn fixture(name: &str) -> (String, String) {
    let path = format!("{}/tests/data/{name}", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).expect("fixture exists");
    (path, text)
}

fn config(rel: &str) -> (String, String) {
    let path = format!("{}/../config/seed/{rel}", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).expect("config file exists");
    (path, text)
}

#[test]
fn every_config_table_parses_with_expected_status() {
    for app in ["d", "e"] {
        for m in Maneuver::ALL {
            let (path, text) = config(&format!("appendix_{app}/{}.toml", m.name()));
            let f = parse_trend_table(&text, &path).unwrap_or_else(|e| panic!("{e}"));
            let damaged_e = matches!(
                m,
                Maneuver::FxForward | Maneuver::Mx | Maneuver::MyDown | Maneuver::MyUp
            );
            match f {
                TrendFile::Usable(t) => {
                    assert!(!(app == "e" && damaged_e), "{path} should be damaged");
                    assert_eq!(t.maneuver, m);
                    assert_eq!(
                        t.appendix,
                        if app == "d" { Appendix::D } else { Appendix::E }
                    );
                    assert_eq!(t.provenance.seed_lines.len(), 2);
                    // Repairs are listed whenever the status says so.
                    assert_eq!(
                        t.status == TableStatus::Repaired,
                        !t.repairs.is_empty(),
                        "{path}"
                    );
                }
                TrendFile::Damaged(d) => {
                    assert!(app == "e" && damaged_e, "{path} unexpectedly damaged");
                    assert_eq!(d.substitute, Appendix::D);
                    assert!(!d.defect.is_empty());
                    // M_x has complete arrays (a copy defect), the others do not.
                    assert_eq!(d.table.is_some(), m == Maneuver::Mx, "{path}");
                }
            }
        }
    }
}

#[test]
fn repaired_entries_and_scales() {
    let (p, t) = config("appendix_d/mx.toml");
    let TrendFile::Usable(t) = parse_trend_table(&t, &p).unwrap() else {
        panic!("App. D M_x usable")
    };
    // "-1.1.294" read as -1.1294 (right rotation, upstroke row 1), header ·10⁴.
    assert_eq!(t.printed.right.rotation.up[1], -1.1294);
    assert_eq!(t.b.right.rotation.up[1], -1.1294e4);
    let (p, t) = config("appendix_e/mz.toml");
    let TrendFile::Usable(t) = parse_trend_table(&t, &p).unwrap() else {
        panic!("App. E M_z usable")
    };
    // Right-wing header printed ·10⁴, used ·10³.
    assert_eq!(t.scale_printed.right.stroke, 1e4);
    assert_eq!(t.scale.right.stroke, 1e3);
    assert_eq!(t.scale.left.stroke, 1e3);
    assert_eq!(t.repairs.len(), 3);
}

#[test]
fn invalid_count_names_maneuver_angle_stroke() {
    let (p, t) = fixture("invalid-count.toml");
    let e = parse_trend_table(&t, &p).unwrap_err();
    match &e {
        SeedError::WrongCount {
            file,
            maneuver,
            wing,
            angle,
            stroke,
            expected,
            found,
        } => {
            assert!(file.ends_with("invalid-count.toml"));
            assert_eq!(maneuver, "fz_up");
            assert_eq!(wing, "both");
            assert_eq!(*angle, Angle::Deviation);
            assert_eq!(*stroke, Stroke::Down);
            assert_eq!((*expected, *found), (13, 12));
        }
        other => panic!("unexpected {other}"),
    }
    let msg = e.to_string();
    assert!(
        msg.contains("fz_up") && msg.contains("deviation") && msg.contains("down"),
        "{msg}"
    );
}

#[test]
fn invalid_nan_names_row() {
    let (p, t) = fixture("invalid-nan.toml");
    let e = parse_trend_table(&t, &p).unwrap_err();
    assert!(
        matches!(&e, SeedError::NonFinite { maneuver, wing, angle: Angle::Rotation, stroke: Stroke::Up, row: 3, .. }
            if maneuver == "mz" && wing == "right"),
        "{e}"
    );
    assert!(e.to_string().contains("row 3"));
}

#[test]
fn invalid_string_names_row_and_value() {
    let (p, t) = fixture("invalid-string.toml");
    let e = parse_trend_table(&t, &p).unwrap_err();
    assert!(
        matches!(&e, SeedError::NotANumber { angle: Angle::Stroke, stroke: Stroke::Down, row: 2, value, .. }
            if value.contains("0.23 33")),
        "{e}"
    );
}

#[test]
fn invalid_maneuver_sign_and_key() {
    let (p, t) = fixture("invalid-maneuver.toml");
    let e = parse_trend_table(&t, &p).unwrap_err();
    assert!(
        matches!(&e, SeedError::BadChoice { key, value, .. } if key == "maneuver" && value == "fz_down"),
        "{e}"
    );
    let (p, t) = fixture("invalid-sign.toml");
    let e = parse_trend_table(&t, &p).unwrap_err();
    assert!(
        matches!(&e, SeedError::OutOfRange { table, key, .. } if table == "range" && key == "max_printed"),
        "{e}"
    );
    let (p, t) = fixture("invalid-unknown-key.toml");
    let e = parse_trend_table(&t, &p).unwrap_err();
    assert!(
        matches!(&e, SeedError::UnknownKey { table, key, .. } if table == "range" && key == "factor_unlimted"),
        "{e}"
    );
}

#[test]
fn invalid_global_count() {
    let (p, t) = fixture("invalid-global-count.toml");
    let e = parse_global_wingbeat(&t, &p).unwrap_err();
    assert!(
        matches!(&e, SeedError::WrongCount { maneuver, wing, angle: Angle::Stroke, stroke: Stroke::Up, expected: 11, found: 12, .. }
            if maneuver == "global" && wing == "left"),
        "{e}"
    );
}
