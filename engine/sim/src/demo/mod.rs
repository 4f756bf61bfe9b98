//! The demonstration (paper §IV-A, DESIGN §8): a [`DemoPlan`] compiled once from the model —
//! the synthetic demonstrator's script (rendered through the Kinect v2 model, [`kinect`]) or a
//! recorded CSV (parsed by `lfd_core::scenario::csv`) — that yields the demonstration frame by
//! frame as a pure function of the frame index, the seed and the demo stream's position, plus
//! the synthetic demonstration's ground truth (contact flips and labelled segments) for the
//! evaluation of the inference. It owns the demonstrator; it must not infer anything, and it
//! reads no file: the CSV arrives as text in `model.sources.demo_csv`.

pub mod contents;
pub mod kinect;
pub mod script;

use lfd_core::event::{
    DemoFramePerceived, DemoSource, DemoStarted, ObjectDetection, SkeletonJoint,
};
use lfd_core::scenario::csv::{self, CsvError, RecordedDemo};
use lfd_core::scenario::demo::{DemoSpec, KinectNoise};
use lfd_core::scenario::{Model, ScenarioError};
use lfd_core::types::CAMERA_HZ;

pub use script::{GroundTruthContact, GroundTruthSegment, Script, Truth};

use crate::infer::geometry::V3;

/// Why a demonstration cannot be compiled.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DemoError {
    #[error("{0}")]
    Scenario(#[from] ScenarioError),
    #[error("{0}")]
    Csv(#[from] CsvError),
    #[error("{scenario}: the demonstration is recorded (demo.csv = \"{csv}\") but the caller loaded no CSV text for it")]
    MissingCsv { scenario: String, csv: String },
    #[error("{scenario}: demo.steps: the script lasts {seconds:.1} s; a demonstration lasts at most {max_s} s")]
    TooLong {
        scenario: String,
        seconds: f64,
        max_s: f64,
    },
}

/// The synthetic source.
#[derive(Debug, Clone, PartialEq)]
struct Synthetic {
    script: Script,
    noise: KinectNoise,
    camera: V3,
}

#[derive(Debug, Clone, PartialEq)]
enum Source {
    Synthetic(Box<Synthetic>),
    Recorded(Vec<DemoFramePerceived>),
}

/// The compiled demonstration.
#[derive(Debug, Clone, PartialEq)]
pub struct DemoPlan {
    started: DemoStarted,
    source: Source,
    ground_truth: Vec<GroundTruthContact>,
    ground_truth_segments: Vec<GroundTruthSegment>,
    /// What reading a recording skipped or assumed (each names the file and line).
    warnings: Vec<String>,
    /// The granular contents every object holds at the demonstration's start and end (a
    /// synthetic demonstration in a scene with contents), and the laws the camera reads them by.
    final_volumes: Option<(Vec<f64>, Vec<f64>, crate::world::contents::ContentsModel)>,
}

impl DemoPlan {
    /// What reading the recording skipped or assumed (empty for a synthetic demonstration).
    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }

    /// Validates the scenario's demonstration against the scene and compiles it.
    pub fn compile(model: &Model) -> Result<DemoPlan, DemoError> {
        let sf = &model.sources.scenario;
        model
            .spec
            .demo
            .validate(&sf.path, &sf.text, &model.objects)?;
        match &model.spec.demo {
            DemoSpec::Synthetic(demo) => {
                let total_s: f64 = demo.steps.iter().map(|s| s.duration_s).sum();
                if total_s > script::MAX_DEMO_S {
                    return Err(DemoError::TooLong {
                        scenario: sf.path.clone(),
                        seconds: total_s,
                        max_s: script::MAX_DEMO_S,
                    });
                }
                let script = Script::compile(model, demo);
                let (ground_truth, ground_truth_segments) = script.ground_truth();
                let final_volumes = contents::final_volumes(model, &script).map(|end| {
                    let start = contents::initial_volumes(model);
                    (
                        start,
                        end,
                        crate::world::contents::ContentsModel::compile(model),
                    )
                });
                let started = DemoStarted {
                    source: DemoSource::Synthetic,
                    frame_count: script.frame_count(),
                    rate_hz: CAMERA_HZ as f64,
                };
                Ok(DemoPlan {
                    started,
                    source: Source::Synthetic(Box::new(Synthetic {
                        script,
                        noise: demo.noise.clone(),
                        camera: V3::from(model.spec.camera.position_m),
                    })),
                    ground_truth,
                    ground_truth_segments,
                    warnings: Vec::new(),
                    final_volumes,
                })
            }
            DemoSpec::Recorded { csv, .. } => {
                let Some(file) = &model.sources.demo_csv else {
                    return Err(DemoError::MissingCsv {
                        scenario: sf.path.clone(),
                        csv: csv.clone(),
                    });
                };
                let fmt = model.spec.demo.recording_format().unwrap_or_default();
                let rec = csv::parse_with(&file.path, &file.text, &model.objects, &fmt)?;
                Ok(DemoPlan::recorded(file.path.clone(), &rec))
            }
        }
    }

    /// The plan of a parsed recording named `path` (a partial demonstration's, `coach::partial`).
    pub fn from_recording(path: String, rec: &RecordedDemo) -> DemoPlan {
        Self::recorded(path, rec)
    }

    fn recorded(path: String, rec: &RecordedDemo) -> DemoPlan {
        let frames: Vec<DemoFramePerceived> = rec
            .frames
            .iter()
            .enumerate()
            .map(|(k, f)| DemoFramePerceived {
                frame: k as u32,
                frame_time_ns: f.t_ns,
                joints: f
                    .joints
                    .iter()
                    .map(|(j, p)| SkeletonJoint {
                        joint: *j,
                        position_m: *p,
                    })
                    .collect(),
                objects: f
                    .objects
                    .iter()
                    .filter_map(|o| {
                        o.centroid_m.map(|c| ObjectDetection {
                            object: o.object,
                            centroid_m: c,
                            state: o.state.clone().unwrap_or_default(),
                            confidence: 1.0,
                        })
                    })
                    .collect(),
                rng_demo_word_pos: 0,
            })
            .collect();
        DemoPlan {
            started: DemoStarted {
                source: DemoSource::Recorded { path },
                frame_count: frames.len() as u32,
                rate_hz: rec.rate_hz,
            },
            source: Source::Recorded(frames),
            ground_truth: Vec::new(),
            ground_truth_segments: Vec::new(),
            warnings: rec.warnings.clone(),
            final_volumes: None,
        }
    }

    /// The volume the demonstration truly added to `object` (its script's truth; None without
    /// contents): only the house's check of the goal reads it.
    pub fn demonstrated_m3(&self, object: lfd_core::types::ObjectId) -> Option<f64> {
        let (start, end, _) = self.final_volumes.as_ref()?;
        Some(end.get(object as usize)? - start.get(object as usize)?)
    }

    /// The demonstration camera's view of the contents at frame `frame` (its first and its
    /// last have one; None for the others and without contents), its noise drawn from the
    /// Sensor stream at `rng_sensor_word_pos` (the execution's sensors have not drawn yet).
    pub fn contents_seen(
        &self,
        frame: u32,
        seed: u64,
        rng_sensor_word_pos: u128,
    ) -> Option<lfd_core::event::ContentsPerceived> {
        let (start, end, cm) = self.final_volumes.as_ref()?;
        let last = self.started.frame_count.saturating_sub(1);
        let vols = match frame {
            0 => start,
            f if f == last => end,
            _ => return None,
        };
        let mut rng =
            crate::rng::StreamRng::at(seed, crate::rng::Stream::Sensor, rng_sensor_word_pos);
        Some(crate::world::contents::perceive_volumes(
            cm,
            vols,
            0.0,
            lfd_core::event::ContentsCamera::Demonstration,
            frame,
            &mut rng,
        ))
    }

    /// The `DemoStarted` event: source, frame count and rate.
    pub fn started(&self) -> DemoStarted {
        self.started.clone()
    }

    /// Every frame in order, perceived as the reducer folds them (the demo stream advanced
    /// frame by frame from position 0): what the inference sees, for tools and tests that infer
    /// without running the whole pipeline.
    pub fn perceive_all(&self, seed: u64) -> lfd_core::state::DemoState {
        let started = self.started();
        let mut pos = 0u128;
        let mut frames = Vec::with_capacity(started.frame_count as usize);
        for k in 0..started.frame_count {
            let f = self.frame(k, seed, pos);
            debug_assert!(f.rng_demo_word_pos >= pos, "the demo stream went back");
            pos = f.rng_demo_word_pos;
            frames.push(lfd_core::state::DemoFrame {
                frame_time_ns: f.frame_time_ns,
                joints: f.joints,
                objects: f.objects,
            });
        }
        lfd_core::state::DemoState {
            source: Some(started.source),
            frame_count: started.frame_count,
            rate_hz: started.rate_hz,
            frames,
        }
    }

    /// Frame `k` (0-based). Pure in (k, seed, rng_demo_word_pos): the synthetic source draws
    /// only from the demo stream at that position and returns the position after its draws; a
    /// recording draws nothing and returns the position unchanged. Past the last frame the
    /// synthetic demonstrator holds its final pose and a recording repeats its last row.
    pub fn frame(&self, k: u32, seed: u64, rng_demo_word_pos: u128) -> DemoFramePerceived {
        match &self.source {
            Source::Synthetic(s) => {
                kinect::render(&s.script, &s.noise, s.camera, k, seed, rng_demo_word_pos)
            }
            Source::Recorded(frames) => {
                let mut f = frames.get(k as usize).or(frames.last()).cloned().unwrap_or(
                    DemoFramePerceived {
                        frame: k,
                        frame_time_ns: 0,
                        joints: Vec::new(),
                        objects: Vec::new(),
                        rng_demo_word_pos: 0,
                    },
                );
                f.frame = k;
                f.rng_demo_word_pos = rng_demo_word_pos;
                f
            }
        }
    }

    /// Ground-truth contact flips of a synthetic demonstration (empty for a recording).
    pub fn ground_truth(&self) -> Vec<GroundTruthContact> {
        self.ground_truth.clone()
    }

    /// Ground-truth segments with the script's skill labels (empty for a recording).
    pub fn ground_truth_segments(&self) -> Vec<GroundTruthSegment> {
        self.ground_truth_segments.clone()
    }

    /// The synthetic demonstrator's script (None for a recording).
    pub fn script(&self) -> Option<&Script> {
        match &self.source {
            Source::Synthetic(s) => Some(&s.script),
            Source::Recorded(_) => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use lfd_core::scenario::{Model, SourceFile, Sources};
    use lfd_core::types::ContactFeature;

    use super::*;

    /// The paper's one-stroke protocol (the peeler in the hand from the start).
    fn cucumber() -> Model {
        scene(
            "paper_one_stroke.toml",
            include_str!("../../../../scenarios/paper_one_stroke.toml"),
        )
    }

    /// The default scene: the whole demonstration.
    fn whole() -> Model {
        scene(
            "cucumber.toml",
            include_str!("../../../../scenarios/cucumber.toml"),
        )
    }

    fn scene(name: &str, text: &str) -> Model {
        let f = |path: &str, text: &str| SourceFile {
            path: path.into(),
            text: text.into(),
        };
        let sources = Sources {
            scenario: f(name, text),
            database: f(
                "objects.toml",
                include_str!("../../../../scenarios/objects.toml"),
            ),
            robot: f("robots/baxter_right_arm.urdf", ""),
            skills: f(
                "skills/skills.csv",
                include_str!("../../../../scenarios/skills/skills.csv"),
            ),
            demo_csv: None,
        };
        Model::compile(&sources, None).unwrap()
    }

    #[test]
    fn cucumber_truth_touches_strokes_peels_and_lifts() {
        let m = cucumber();
        let plan = DemoPlan::compile(&m).unwrap();
        let gt = plan.ground_truth();
        let cuc = m.object_by_name("cucumber").unwrap().id;
        let peeler = m.object_by_name("peeler").unwrap().id;
        // Exactly the touch and the lift-off of the held peeler's blade on the cucumber (φ: the
        // peeler, in the hand from the start, stays an object).
        assert_eq!(gt.len(), 2, "{gt:?}");
        assert!(gt.iter().all(|g| g.feature == ContactFeature::Phi
            && g.objects.contains(&cuc)
            && g.objects.contains(&peeler)));
        assert!(gt[0].value && !gt[1].value);
        // The stroke's strip passes 10% of the visible surface before it ends.
        let script = plan.script().unwrap();
        let end_of_stroke = gt[1].t_ns;
        assert_eq!(script.states_at(end_of_stroke)[cuc as usize], "peeled");
        assert_eq!(script.states_at(gt[0].t_ns)[cuc as usize], "unpeeled");
        let labels: Vec<_> = plan
            .ground_truth_segments()
            .iter()
            .map(|s| s.skill)
            .collect();
        use lfd_core::types::Skill::*;
        assert_eq!(
            labels,
            vec![Some(Approach), Some(MoveWithContact), Some(Retract)]
        );
    }

    /// The whole demonstration's truth: the hand touches the lying peeler and takes it (ψ), the
    /// peeler leaves the board, touches and leaves the cucumber three times, comes down on the
    /// board, and the hand lets go (φ, ψ); the bare hand touches nothing else on the way; the
    /// other hand steadies the cucumber during the strokes only.
    #[test]
    fn the_whole_demonstrations_truth_takes_strokes_thrice_and_puts_down() {
        let m = whole();
        let plan = DemoPlan::compile(&m).unwrap();
        let gt = plan.ground_truth();
        let id = |n: &str| m.object_by_name(n).unwrap().id;
        let (board, cuc, peeler) = (id("cutting_board"), id("cucumber"), id("peeler"));
        let flips = |f: ContactFeature, objs: &[u16]| -> Vec<bool> {
            gt.iter()
                .filter(|g| g.feature == f && g.objects == objs)
                .map(|g| g.value)
                .collect()
        };
        let mut pair = [cuc, peeler];
        pair.sort();
        let mut on_board = [board, peeler];
        on_board.sort();
        assert_eq!(
            flips(ContactFeature::Psi, &[peeler]),
            vec![true, false],
            "{gt:?}"
        );
        assert_eq!(
            flips(ContactFeature::Phi, &pair),
            vec![true, false, true, false, true, false],
            "{gt:?}"
        );
        assert_eq!(
            flips(ContactFeature::Phi, &on_board),
            vec![false, true],
            "{gt:?}"
        );
        assert_eq!(gt.len(), 10, "no other contact: {gt:?}");
        let script = plan.script().unwrap();
        let steadying = |t: u64| script.truth_at(t).steadying.map_or(0.0, |(w, _)| w);
        let strokes: Vec<u64> = gt
            .iter()
            .filter(|g| g.objects == pair && g.value)
            .map(|g| g.t_ns + 300_000_000)
            .collect();
        assert!(strokes.iter().all(|t| steadying(*t) == 1.0));
        assert_eq!(steadying(0), 0.0);
        assert_eq!(steadying(script.duration_ns), 0.0);
    }

    #[test]
    fn frames_draw_from_the_demo_stream_after_the_run_words() {
        let m = cucumber();
        let plan = DemoPlan::compile(&m).unwrap();
        let f0 = plan.frame(0, 3, 0);
        assert!(f0.rng_demo_word_pos > kinect::RUN_WORDS);
        let f1 = plan.frame(1, 3, f0.rng_demo_word_pos);
        assert!(f1.rng_demo_word_pos > f0.rng_demo_word_pos);
        assert_eq!(plan.frame(1, 3, f0.rng_demo_word_pos), f1);
        assert_eq!(f0.objects.len(), 3);
        assert_eq!(
            plan.started().frame_count,
            script::frame_at_or_after(plan.script().unwrap().duration_ns) + 1
        );
    }

    #[test]
    fn a_bad_script_names_its_line() {
        let mut m = cucumber();
        let text = m.sources.scenario.text.replacen(
            "action = \"stroke\"\nobject = \"cucumber\"",
            "action = \"stroke\"\nobject = \"cucumbr\"",
            1,
        );
        m.sources.scenario.text = text.clone();
        m.spec = toml_spec(&text);
        let e = DemoPlan::compile(&m).unwrap_err().to_string();
        assert!(
            e.contains("paper_one_stroke.toml:")
                && e.contains("demo.steps[2].object: no object `cucumbr`"),
            "{e}"
        );
    }

    fn toml_spec(text: &str) -> lfd_core::scenario::ScenarioSpec {
        let sources = Sources {
            scenario: SourceFile {
                path: "x".into(),
                text: text.into(),
            },
            database: SourceFile {
                path: "objects.toml".into(),
                text: include_str!("../../../../scenarios/objects.toml").into(),
            },
            robot: SourceFile {
                path: "r".into(),
                text: String::new(),
            },
            skills: SourceFile {
                path: "s".into(),
                text: String::new(),
            },
            demo_csv: None,
        };
        // Model::compile does not look at the demo's object names; its spec is what we need.
        Model::compile(&sources, None).map(|m| m.spec).unwrap()
    }
}
