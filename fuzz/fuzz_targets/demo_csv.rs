//! Fuzz target: the recorded-demonstration CSV reader (`lfd_core::scenario::csv::parse`) on
//! arbitrary text, against the scene of the real `scenarios/cucumber_recorded.toml`. Only a
//! panic, a hang or an unbounded allocation is a finding.

#![no_main]

use std::sync::OnceLock;

use lfd_core::scenario::{csv, SceneObject, SourceFile, Sources};
use lfd_core::Model;
use libfuzzer_sys::fuzz_target;

fn file(path: &str, text: &str) -> SourceFile {
    SourceFile {
        path: path.into(),
        text: text.into(),
    }
}

fn scene() -> &'static [SceneObject] {
    static SCENE: OnceLock<Vec<SceneObject>> = OnceLock::new();
    SCENE.get_or_init(|| {
        let sources = Sources {
            scenario: file(
                "cucumber_recorded.toml",
                include_str!("../../scenarios/cucumber_recorded.toml"),
            ),
            database: file("objects.toml", include_str!("../../scenarios/objects.toml")),
            robot: file("robots/baxter_right_arm.urdf", ""),
            skills: file("skills/skills.csv", ""),
            demo_csv: None,
        };
        match Model::compile(&sources, None) {
            Ok(m) => m.objects,
            Err(e) => panic!("scenarios/cucumber_recorded.toml does not compile: {e}"),
        }
    })
}

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let _ = csv::parse("demo.csv", text, scene());
});
