//! `import kit` end to end: a take becomes a scenario that `simulate` runs from another folder;
//! bad takes are refused with the file and the place (exit 2) and write nothing; an object no
//! class names warns once and still imports.

use super::*;

const STIR: &str = "tests/data/kit/Stir_files_motions_2941_Stir1_bc_s_right_03.csv";

#[test]
fn an_imported_take_runs_with_simulate_from_anywhere() {
    let out = tmp("import-stir/stir.toml");
    std::fs::create_dir_all(out.parent().unwrap()).unwrap();
    let o = bin("import", &["kit", STIR, "-o", out.to_str().unwrap()]);
    let (stdout, stderr) = text(&o);
    assert_eq!(o.status.code(), Some(0), "{stderr}");
    assert!(
        stdout.contains("demonstrating hand: right; tool `tablespoon`; target `cup_large`"),
        "{stdout}"
    );
    let toml = std::fs::read_to_string(&out).unwrap();
    assert!(toml.contains("stop_after_inference"), "{toml}");
    // simulate from a folder that is neither the repository nor the scenario's.
    let log = tmp("import-stir/elsewhere/stir.mcap");
    std::fs::create_dir_all(log.parent().unwrap()).unwrap();
    let sim = std::process::Command::new(env!("CARGO_BIN_EXE_simulate"))
        .current_dir(log.parent().unwrap())
        .args([out.to_str().unwrap(), "-o", "stir.mcap", "--quiet"])
        .output()
        .unwrap();
    assert_eq!(sim.status.code(), Some(0), "{}", text(&sim).1);
    assert!(log.exists());
}

#[test]
fn a_bad_take_names_the_file_and_the_place_and_writes_nothing() {
    let dir = tmp("import-bad");
    std::fs::create_dir_all(&dir).unwrap();
    let take = std::fs::read_to_string(repo().join(STIR)).unwrap();
    let cases: [(&str, String, &str); 4] = [
        (
            "knee.csv",
            take.replacen("L_wrist_x", "L_knee_x", 1),
            "knee.csv:1: column `L_knee_x`: unknown column",
        ),
        (
            "word.csv",
            take.replacen("\n1,0.100,", "\n1,zero,", 1),
            "word.csv:3: column `t_s`: `zero` is not a number",
        ),
        (
            "cells.csv",
            format!("{}\n1,2\n", take.trim_end()),
            ": 2 cells, the header has",
        ),
        ("empty.csv", String::new(), "empty.csv: empty file"),
    ];
    for (name, text_of, want) in cases {
        let path = dir.join(name);
        std::fs::write(&path, text_of).unwrap();
        let out = dir.join(format!("{name}.toml"));
        let o = bin(
            "import",
            &["kit", path.to_str().unwrap(), "-o", out.to_str().unwrap()],
        );
        let (_, stderr) = text(&o);
        assert_eq!(o.status.code(), Some(2), "{name}: {stderr}");
        assert!(stderr.contains(want), "{name}: {stderr}");
        assert!(!stderr.contains("panicked"), "{name}: {stderr}");
        assert!(
            !out.exists(),
            "{name}: a refused take wrote {}",
            out.display()
        );
    }
    let o = bin(
        "import",
        &[
            "kit",
            "no/such/take.csv",
            "-o",
            dir.join("x.toml").to_str().unwrap(),
        ],
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(
        text(&o)
            .1
            .contains("no/such/take.csv: cannot open the take"),
        "{}",
        text(&o).1
    );
}

#[test]
fn an_object_no_class_names_warns_once_and_imports() {
    let dir = tmp("import-generic");
    std::fs::create_dir_all(&dir).unwrap();
    let take = std::fs::read_to_string(repo().join(STIR))
        .unwrap()
        .replace("obj_cup_large_", "obj_draining_rack_");
    let path = dir.join("rack.csv");
    std::fs::write(&path, take).unwrap();
    let out = dir.join("rack.toml");
    let o = bin(
        "import",
        &["kit", path.to_str().unwrap(), "-o", out.to_str().unwrap()],
    );
    let (stdout, stderr) = text(&o);
    assert_eq!(o.status.code(), Some(0), "{stderr}");
    assert_eq!(
        stderr
            .matches("warning: object `draining_rack` has no class")
            .count(),
        1,
        "{stderr}"
    );
    assert!(
        stdout.contains("draining_rack            class generic"),
        "{stdout}"
    );
    let toml = std::fs::read_to_string(&out).unwrap();
    assert!(
        toml.contains("class = \"generic\"") && toml.contains("size_m = ["),
        "{toml}"
    );
}
