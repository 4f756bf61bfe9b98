//! `robot` against Pinocchio: the independent rigid-body check that issue 3 promises.
//!
//! `tools/interop/check_robot.py` runs the real `robot` binary on the bare arm for q = 0, both
//! joint-limit corners and seeded random states, and compares FK, the Jacobian, M, g, RNEA and
//! ABA with Pinocchio (the pinned PyPI `pin`) loaded from the same URDF. The venv is the one
//! `tools/interop/venv.sh` makes from `tools/interop/requirements.txt` (under the target
//! directory, or at `$LFD_INTEROP_VENV` when CI made it first); if it cannot be made the test
//! fails with pip's message — it never skips. This module owns only these tests; it must not
//! judge the numbers itself (the script holds the tolerances and their reasons).

use std::process::{Command, Output};

use super::{repo, text, tmp};

const URDF: &str = "scenarios/robots/baxter_right_arm.urdf";

/// Runs check_robot.py with the built `robot` binary; `extra` are further arguments.
fn check_robot(extra: &[&str]) -> Output {
    let python = super::interop_venv().join("bin/python");
    Command::new(&python)
        .current_dir(repo())
        .arg(repo().join("tools/interop/check_robot.py"))
        .arg("--robot")
        .arg(env!("CARGO_BIN_EXE_robot"))
        .arg("--urdf")
        .arg(repo().join(URDF))
        .args(extra)
        .output()
        .unwrap_or_else(|e| panic!("run {}: {e}", python.display()))
}

#[test]
fn robot_agrees_with_pinocchio_on_the_bare_arm() {
    let report = tmp("robot-pinocchio.json");
    let o = check_robot(&[
        "--n",
        "32",
        "--seed",
        "1",
        "--json",
        report.to_str().unwrap(),
    ]);
    let (stdout, stderr) = text(&o);
    assert_eq!(
        o.status.code(),
        Some(0),
        "robot disagrees with Pinocchio (or the check could not run):\n{stdout}\n{stderr}"
    );
    println!("{stdout}");
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&report).unwrap()).unwrap();
    assert_eq!(v["failures"], serde_json::json!([]));
    assert_eq!(v["states"], 32);
    for q in ["fk", "jacobian", "mass_matrix", "gravity", "rnea", "aba"] {
        let w = &v["worst"][q];
        let rel = w["rel"].as_f64().unwrap();
        let tol = v["tolerances"][q].as_f64().unwrap();
        assert!(rel <= tol, "{q}: worst relative |Δ| {rel:e} > {tol:e}");
        assert!(
            stdout.contains(q),
            "the report has no line for {q}:\n{stdout}"
        );
    }
}

#[test]
fn robot_pinocchio_check_catches_a_one_digit_mass_change() {
    // The same arm with the lower forearm 0.01 g heavier (1.60979 -> 1.60980 kg, one unit in
    // the last published digit), given to `robot` only: the check must fail on M, g, RNEA and ABA
    // and name them, and must leave FK and the Jacobian alone. Without this, a check that
    // compared nothing would pass too.
    let text_urdf = std::fs::read_to_string(repo().join(URDF)).unwrap();
    let needle = "<mass value=\"1.60979\"/>";
    assert_eq!(
        text_urdf.matches(needle).count(),
        1,
        "{URDF} no longer has exactly one {needle}"
    );
    let changed = tmp("baxter-heavier-forearm.urdf");
    std::fs::write(
        &changed,
        text_urdf.replace(needle, "<mass value=\"1.60980\"/>"),
    )
    .unwrap();
    let o = check_robot(&["--robot-urdf", changed.to_str().unwrap()]);
    let (stdout, stderr) = text(&o);
    assert_eq!(
        o.status.code(),
        Some(1),
        "the check did not fail on a changed mass:\n{stdout}\n{stderr}"
    );
    for q in ["mass_matrix", "gravity", "rnea", "aba"] {
        assert!(
            stderr.contains(&format!("- {q}: ")),
            "no failure reported for {q}:\n{stderr}"
        );
    }
    for q in ["fk", "jacobian"] {
        assert!(
            !stderr.contains(&format!("- {q}: ")),
            "a mass change must not move {q}:\n{stderr}"
        );
    }
}
