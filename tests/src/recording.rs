//! Recorded demonstrations in their own units, frame and marker names (`[demo]` of a recorded
//! scenario, `lfd_core::scenario::recording`): every real KIT take of `tests/data/kit/` loads
//! from its own CSV by its scenario alone, lands where the scenario puts it, and the same take
//! read wrongly (metres, swapped hands, a bad column map, a gap) is refused with a message naming the file.

use std::path::PathBuf;

use lfd_core::scenario::csv;
use lfd_core::scenario::Model;
use lfd_sim::demo::DemoPlan;

fn kit_scenarios() -> Vec<PathBuf> {
    let dir = lfd_tests::repo_root().join("tests/data/kit");
    let mut v: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    v.sort();
    assert!(v.len() >= 6, "the six KIT dev takes: {v:?}");
    v
}

fn model_of(path: &std::path::Path) -> Model {
    let sources =
        lfd_log::sources::load_sources(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    Model::compile(&sources, None).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn every_kit_take_loads_from_its_own_csv_into_the_base_frame() {
    for path in kit_scenarios() {
        let model = model_of(&path);
        let plan = DemoPlan::compile(&model).unwrap_or_else(|e| panic!("{e}"));
        let started = plan.started();
        assert!((started.rate_hz - 10.0).abs() < 1e-9, "{}", path.display());
        assert!(started.frame_count >= 70, "{}", path.display());
        // `import` puts the take into the base frame (rotate_z_deg, translate_m) so that the
        // task object's first centroid lies where the scene has it across the table (its
        // height is its support's: the markers' height above its centre is the inference's).
        let anchor = model.object(model.task_object);
        let f0 = plan.frame(0, 1, 0);
        let c = f0
            .objects
            .iter()
            .find(|d| d.object == anchor.id)
            .expect("the task object is detected in the first frame")
            .centroid_m;
        for a in 0..2 {
            // The scenario's position is written to 0.1 mm.
            assert!(
                (c[a] - anchor.position_m[a]).abs() < 1e-4,
                "{}: {c:?} vs {:?}",
                path.display(),
                anchor.position_m
            );
        }
        // The subject faced −x in the dataset; in the base frame it faces +x, so its right
        // shoulder is on the −y side of its left one.
        let joint = |name: &str| {
            let j = csv::joint_index(name).unwrap();
            f0.joints.iter().find(|s| s.joint == j).unwrap().position_m
        };
        let (r, l) = (joint("ShoulderRight"), joint("ShoulderLeft"));
        assert!(r[1] < l[1] - 0.2, "{}: {r:?} {l:?}", path.display());
        // Hands within an arm's reach of the table, metres.
        let h = joint("HandTipRight");
        assert!(h.iter().all(|v| v.abs() < 2.0), "{h:?}");
    }
}

/// The Stir take's scenario text with one replacement, compiled with its real sources.
fn stir_with(from: &str, to: &str, csv_edit: &dyn Fn(String) -> String) -> String {
    let path = kit_scenarios()
        .into_iter()
        .find(|p| p.ends_with("Stir.toml"))
        .unwrap();
    let mut sources = lfd_log::sources::load_sources(&path).unwrap();
    assert!(sources.scenario.text.contains(from), "{from}");
    sources.scenario.text = sources.scenario.text.replace(from, to);
    let demo = sources.demo_csv.as_mut().unwrap();
    demo.text = csv_edit(std::mem::take(&mut demo.text));
    let model = match Model::compile(&sources, None) {
        Ok(m) => m,
        Err(e) => return e.to_string(),
    };
    match DemoPlan::compile(&model) {
        Ok(_) => "ok".into(),
        Err(e) => e.to_string(),
    }
}

#[test]
fn a_take_read_wrongly_is_refused_with_what_to_do() {
    let same = |s: String| s;
    let e = stir_with("units = \"cm\"", "units = \"m\"", &same);
    assert!(e.contains("are these centimetres or millimetres"), "{e}");
    assert!(
        e.contains("Stir_files_motions_2941_Stir1_bc_s_right_03.csv:"),
        "{e}"
    );
    let swap = |s: String| {
        let mut lines: Vec<String> = s.lines().map(str::to_string).collect();
        lines[0] = lines[0]
            .replace("L_", "T_")
            .replace("R_", "L_")
            .replace("T_", "R_");
        lines.join("\n")
    };
    let e = stir_with("units = \"cm\"", "units = \"cm\"", &swap);
    assert!(e.contains("look swapped"), "{e}");
    let gap = |s: String| s.replacen("\n40,4.000,", "\n40,7.000,", 1);
    let e = stir_with("units = \"cm\"", "units = \"cm\"", &gap);
    assert!(
        e.contains(":42: column `t_s`: 3.10 s since the previous row"),
        "{e}"
    );
    let e = stir_with(
        "translate_m = [",
        "align_object = \"cup\"\n# translate_m = [",
        &same,
    );
    assert!(e.contains("demo.align_object: no object `cup`"), "{e}");
    let e = stir_with("R_hand = \"HandRight\"", "R_hand = \"Paw\"", &same);
    assert!(e.contains("`Paw` is neither a Kinect v2 joint"), "{e}");
}

#[test]
fn a_repeated_first_row_is_skipped_with_a_warning() {
    let path = kit_scenarios()
        .into_iter()
        .find(|p| p.ends_with("Stir.toml"))
        .unwrap();
    let sources = lfd_log::sources::load_sources(&path).unwrap();
    let model = Model::compile(&sources, None).unwrap();
    let file = sources.demo_csv.unwrap();
    let mut lines: Vec<&str> = file.text.lines().collect();
    lines.insert(1, lines[1]);
    let text = lines.join("\n");
    let fmt = model.spec.demo.recording_format().unwrap();
    let once = csv::parse_with(&file.path, &file.text, &model.objects, &fmt).unwrap();
    let twice = csv::parse_with(&file.path, &text, &model.objects, &fmt).unwrap();
    assert_eq!(once.frames.len(), twice.frames.len());
    assert!(
        twice
            .warnings
            .iter()
            .any(|w| w.contains(":3: the row repeats")),
        "{:?}",
        twice.warnings
    );
}
