//! Fuzz target: the scenario parser. The first byte picks the file under test, the rest is its
//! text: even → the scenario (with the real object database, URDF and skills of
//! `scenarios/`), odd → the object database (with the real `scenarios/cucumber.toml`). Runs
//! `references`, `Model::compile` and, when that succeeds, the demonstration's validation
//! against the scene, as `simulate` does before anything is simulated. Only a panic, a hang or
//! an unbounded allocation is a finding.

#![no_main]

use lfd_core::scenario::{references, SourceFile, Sources};
use lfd_core::Model;
use libfuzzer_sys::fuzz_target;

const SCENARIO: &str = include_str!("../../scenarios/cucumber.toml");
const DATABASE: &str = include_str!("../../scenarios/objects.toml");
const ROBOT: &str = include_str!("../../scenarios/robots/baxter_right_arm.urdf");
const SKILLS: &str = include_str!("../../scenarios/skills/skills.csv");
const DEMO: &str = include_str!("../../scenarios/demos/cucumber_mocap_60hz.csv");

fn file(path: &str, text: &str) -> SourceFile {
    SourceFile {
        path: path.into(),
        text: text.into(),
    }
}

fuzz_target!(|data: &[u8]| {
    let Some((&mode, rest)) = data.split_first() else {
        return;
    };
    let Ok(text) = std::str::from_utf8(rest) else {
        return;
    };
    let (scenario, database) = if mode % 2 == 0 {
        (text, DATABASE)
    } else {
        (SCENARIO, text)
    };
    let recorded = references("fuzz.toml", scenario)
        .ok()
        .and_then(|r| r.demo_csv)
        .is_some();
    let sources = Sources {
        scenario: file("fuzz.toml", scenario),
        database: file("objects.toml", database),
        robot: file("robots/baxter_right_arm.urdf", ROBOT),
        skills: file("skills/skills.csv", SKILLS),
        demo_csv: recorded.then(|| file("demos/cucumber_mocap_60hz.csv", DEMO)),
    };
    let Ok(model) = Model::compile(&sources, None) else {
        return;
    };
    let sf = &model.sources.scenario;
    let _ = model.spec.demo.validate(&sf.path, &sf.text, &model.objects);
});
