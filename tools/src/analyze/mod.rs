//! `analyze`: the attempt table, per-vegetable summary, plots and the HTML report, all from a
//! log alone (a truncated one too). It reads logs and never writes them.
//!
//! [`analyze`] folds every event of a log through the same reducer as the live run (so a log
//! the reducer rejects is an error, not a silently wrong table) and collects, per attempt, what
//! the events say: the action and its target force, the F/T statistics of the stroke the
//! self-evaluation used, the world's truth of the same stroke (from `WorldStepped`), the skill
//! sequence, what the camera saw, the peeled and gouged cells, the reward and the Q update.
//! The model it needs (object names, classes, the Q-learning state labels) is compiled from the
//! log's own attachments. Nothing here computes a verdict of its own: outcomes and reasons are
//! the ones the log's `AttemptEvaluated` carries; an attempt a truncated log cut off is
//! `incomplete`, with the partial stroke statistics the reducer had folded by then.
//!
//! Submodules: `collect` (the fold), `text` (the human tables), `plot` (PNG and SVG figures
//! with plotters), `html` (one self-contained page).

mod collect;
pub mod html;
pub mod plot;
mod png;
pub mod text;

use lfd_core::Marker;
use lfd_log::{LogError, LogReader};
use serde::Serialize;

pub use collect::collect;

/// Everything `analyze` knows about a run.
#[derive(Debug, Clone, Serialize)]
pub struct Analysis {
    /// The log's name as given.
    pub log: String,
    pub scenario: String,
    pub seed: u64,
    /// The learning method of the scenario (`paper`, `epsilon_greedy`, `fixed`, `signature`).
    pub method: String,
    /// Events read (seq 0 ..= `last_seq`).
    pub events: u64,
    pub last_seq: Option<u64>,
    pub last_time_s: f64,
    /// `log truncated after seq N (…)` when the log had no summary; None for a complete log.
    pub truncated: Option<String>,
    /// `RunFinished` is in the log.
    pub finished: bool,
    /// The inferred policy, one entry per step: `skill(object)`, `*` for an inserted transition.
    pub policy: Vec<String>,
    /// The task's goal state (`peeled`, `filled`, …): what the camera must see.
    pub goal_state: String,
    /// What the attempts work on: `vegetable` when the task object is produce, else `object`.
    pub object_noun: String,
    /// The Q-learning state labels (rows of every table).
    pub state_labels: Vec<String>,
    /// Every action added, in log order.
    pub actions: Vec<ActionInfo>,
    pub attempts: Vec<AttemptRow>,
    pub vegetables: Vec<VegetableRow>,
    /// The Q values of the attempt's state row after every evaluated attempt.
    pub q_history: Vec<QSnapshot>,
    /// The world's true value of every drawn class quantity beside the robot's database value,
    /// for the classes of the scene (`[world] database_error`; empty for `none`).
    pub world_classes: Vec<WorldClassRow>,
    /// Per-tick traces of the contact skills, for the figures (not in the JSON).
    #[serde(skip)]
    pub traces: Vec<ForceTrace>,
    /// The demonstration's hand track and keypoints, for the figures (not in the JSON).
    #[serde(skip)]
    pub demo: DemoTrack,
}

/// An action of a cluster's action set.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ActionInfo {
    pub cluster: u8,
    pub skill: String,
    pub action: u32,
    pub target_force_n: f64,
    /// The first attempt that tried it (None: never tried in this log).
    pub first_used_in_attempt: Option<u32>,
}

/// Normal-force statistics over the ticks in contact.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Default)]
pub struct ForceStats {
    pub mean_n: f64,
    pub min_n: f64,
    pub max_n: f64,
    pub std_n: f64,
}

/// The world's truth of an attempt's stroke (the `move_with_contact`/`scoop` skill), from
/// `WorldStepped`: what the F/T statistics estimate.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Default)]
pub struct StrokeTruth {
    /// World ticks of the stroke skill.
    pub ticks: u32,
    /// Ticks with the tool touching the produce.
    pub contact_ticks: u32,
    /// Ticks in contact with the blade engaged.
    pub engaged_ticks: u32,
    /// True normal force over the contact ticks (0 without contact).
    pub normal_force: ForceStats,
    /// Ticks whose true normal force exceeded the individual's damage force.
    pub ticks_above_damage: u32,
}

/// The F/T-sensed statistics of every command of an attempt's stroke skill.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Default)]
pub struct SensedStroke {
    /// Commands of the stroke skill.
    pub commands: u32,
    /// Of them, in sensed contact.
    pub contact_commands: u32,
    /// Sensed normal force over the contact commands (0 without contact).
    pub normal_force: ForceStats,
    /// Fraction of the sliding contact commands with the blade (sensed) engaged.
    pub engaged_fraction: f64,
}

impl AttemptRow {
    /// The evaluation read no steady stroke command, but the stroke touched the vegetable (in
    /// the world and as the F/T sensed it): its table columns show
    /// [`AttemptRow::whole_stroke`] instead.
    pub fn stroke_ended_before_steady(&self) -> bool {
        self.stroke_ticks == 0
            && self.whole_stroke.contact_commands > 0
            && self.truth.contact_ticks > 0
    }
}

/// The thresholds the world drew for a produce individual (`ObjectChanged::Spawned`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ProduceThresholds {
    pub engage_force_n: f64,
    pub release_force_n: f64,
    pub damage_force_n: f64,
}

/// One skill of an attempt.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SkillRow {
    /// 1-based over the run (`replay --until skill N`).
    pub skill_index: u32,
    pub skill: String,
    pub object: Option<String>,
    /// 0-based policy step (the closing retract: the step it follows).
    pub policy_step: u32,
    pub appended: bool,
    pub target_force_n: f64,
    pub start_s: f64,
    pub end_s: Option<f64>,
    pub ticks: Option<u32>,
    /// `goal_reached`, a failure reason, or `running` when the log ends inside the skill.
    pub outcome: String,
}

/// What the robot's camera saw of the attempt's vegetable.
#[derive(Debug, Clone, PartialEq, Serialize, Default)]
pub struct CameraView {
    /// Camera frames during the attempt (all objects).
    pub frames: u32,
    pub first_frame: Option<u32>,
    pub last_frame: Option<u32>,
    /// The vegetable's state label and visible peeled fraction in the first and last frame
    /// that showed it.
    pub state_first: Option<String>,
    pub state_last: Option<String>,
    pub visible_peeled_first: Option<f64>,
    pub visible_peeled_last: Option<f64>,
    /// Frames where the seen state label changed: (frame, time s, new label).
    pub state_changes: Vec<(u32, f64, String)>,
}

/// One attempt: a row of the table.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AttemptRow {
    pub attempt: u32,
    /// The object's scene name and its class.
    pub vegetable: String,
    pub class: String,
    /// 0-based position in the run's vegetable sequence.
    pub slot: u32,
    /// 1-based attempt on this vegetable individual.
    pub slot_attempt: u32,
    pub cluster: u8,
    pub action: u32,
    /// How the learner chose the action: `exploit`, `explore_new`, `explore_random`, `fixed`.
    pub choice: String,
    pub target_force_n: f64,
    pub start_s: f64,
    pub end_s: Option<f64>,
    /// `success`, `failed`, or `incomplete` (a truncated log ends inside the attempt).
    pub outcome: String,
    /// Why it failed (`FailureReason` names); None for a success or an incomplete attempt.
    pub reason: Option<String>,
    pub reward: Option<f64>,
    /// Q(s, a) of the attempt's action before and after its update.
    pub q_before: Option<f64>,
    pub q_after: Option<f64>,
    /// Visible peeled fraction this attempt gained (camera), from the evaluation.
    pub peeled_fraction_gained: Option<f64>,
    /// The F/T-sensed normal force over the stroke's steady phase in contact (what the
    /// self-evaluation read); partial for an incomplete attempt.
    pub normal_force: ForceStats,
    /// Fraction of the stroke's commands in sensed contact.
    pub contact_fraction: f64,
    /// Fraction of the stroke's sliding contact ticks with the blade (sensed) engaged.
    pub engaged_fraction: f64,
    pub contact_losses: u32,
    pub stroke_ticks: u32,
    pub damage_seen: Option<bool>,
    pub damaged_true: Option<bool>,
    pub goal_reached_true: Option<bool>,
    /// The F/T-sensed normal force over every command of the stroke skill (its force ramp
    /// included), whatever ended it: a stroke that gouged or lost contact before its steady
    /// phase has no steady statistics above, but it did touch the vegetable.
    pub whole_stroke: SensedStroke,
    /// The world's truth of the stroke.
    pub truth: StrokeTruth,
    /// The individual's thresholds (None when no individual was spawned).
    pub produce: Option<ProduceThresholds>,
    /// Skin cells the world peeled and gouged during the attempt.
    pub cells_peeled: u32,
    pub cells_damaged: u32,
    pub skills: Vec<SkillRow>,
    pub camera: CameraView,
    /// Granular contents during the attempt (a scene with contents: the scoop); None otherwise.
    pub contents: Option<ContentsRow>,
    /// What the coach said about the attempt and who said it (a coached run; absent otherwise).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub advice: Option<String>,
}

/// What the granular contents did in an attempt (m³, m; the world's truth unless named seen).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct ContentsRow {
    /// The deepest the scooping tool's bowl went below a material's surface.
    pub deepest_dip_m: f64,
    /// Lifted out of containers by the scoop.
    pub scooped_m3: f64,
    /// Poured (or shed) into the task's container, and into any other container.
    pub into_task_m3: f64,
    pub into_other_m3: f64,
    /// Fallen on the table.
    pub spilled_m3: f64,
    /// What the robot's camera saw the task's container gain, and what the demonstration's
    /// camera saw it gain (at the evaluation).
    pub seen_gain_m3: Option<f64>,
    pub demonstrated_m3: Option<f64>,
}

/// Per vegetable of the run's sequence.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct VegetableRow {
    pub slot: u32,
    pub vegetable: String,
    pub class: String,
    pub cluster: u8,
    /// Attempts on it (evaluated ones; incomplete ones are not counted).
    pub attempts: u32,
    /// Its 1-based attempt that first reached the goal, and that attempt's run number.
    pub attempts_to_first_success: Option<u32>,
    pub first_success_attempt: Option<u32>,
    pub failures_by_reason: Vec<(String, u32)>,
}

/// The Q values of one state row after an attempt's update.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct QSnapshot {
    pub attempt: u32,
    pub cluster: u8,
    /// The state label of the row.
    pub state: String,
    /// Q(s, a) for a = 0, 1, … (every action of the cluster so far).
    pub q: Vec<f64>,
}

/// One tick of a contact skill.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TracePoint {
    /// Time since the attempt's first contact skill started.
    pub t_s: f64,
    /// The world's normal force on the tool and the F/T-sensed one the controller read.
    pub normal_true_n: f64,
    pub normal_sensed_n: f64,
    pub tool_m: [f64; 3],
    /// The tick belongs to the stroke (`move_with_contact`/`scoop`), not the touch down.
    pub stroke: bool,
    pub in_contact: bool,
    pub engaged: bool,
}

/// The contact skills of one attempt, tick by tick.
#[derive(Debug, Clone, PartialEq)]
pub struct ForceTrace {
    pub attempt: u32,
    pub slot: u32,
    /// The vegetable's centroid when the attempt ran (trajectories are drawn relative to it).
    pub vegetable_m: [f64; 3],
    pub points: Vec<TracePoint>,
}

/// A demonstration keypoint, for the figure.
#[derive(Debug, Clone, PartialEq)]
pub struct DemoPik {
    pub index: u32,
    pub t_s: f64,
    pub hand_m: [f64; 3],
    pub label: String,
}

/// The demonstrator's hand (Kinect `HandRight`) over the demonstration.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct DemoTrack {
    /// (time s, position m) of every tracked frame.
    pub hand: Vec<(f64, [f64; 3])>,
    pub piks: Vec<DemoPik>,
    /// Object centroids in the first frame that detected each: (name, position).
    pub objects: Vec<(String, [f64; 3])>,
}

impl Analysis {
    /// The attempt numbered `n`, or [`LogError::MarkerNotFound`] (exit code 1).
    pub fn attempt(&self, n: u32) -> Result<&AttemptRow, LogError> {
        self.attempts
            .iter()
            .find(|a| a.attempt == n)
            .ok_or_else(|| LogError::MarkerNotFound {
                file: self.log.clone(),
                marker: Marker::Attempt(n),
                have: match self.attempts.len() {
                    0 => "the log has no attempts".to_string(),
                    1 => "the log has 1 attempt".to_string(),
                    k => format!("the log has {k} attempts (1–{k})"),
                },
            })
    }

    /// The trace of attempt `n` (empty when it never reached a contact skill).
    pub fn trace(&self, n: u32) -> Option<&ForceTrace> {
        self.traces.iter().find(|t| t.attempt == n)
    }

    /// Where the log ends, in one line (the truncation notice for a cut-off log).
    pub fn end_line(&self) -> String {
        let at = format!(
            "seq {}, t {:.3} s",
            self.last_seq.map_or("-".to_string(), |s| s.to_string()),
            self.last_time_s
        );
        match (&self.truncated, self.finished) {
            (Some(t), _) => format!("{t}: the analysis ends at {at}"),
            (None, true) => format!("the run finished at {at}"),
            (None, false) => format!("the log ends at {at} without RunFinished"),
        }
    }

    /// The JSON document of `--json`: every float rounded to 1/[`JSON_SCALE`].
    pub fn to_json(&self) -> serde_json::Value {
        let mut v = serde_json::to_value(self).unwrap_or(serde_json::Value::Null);
        round_json(&mut v);
        v
    }
}

impl Analysis {
    /// The JSON document of `--attempt N --json`: the attempt's row and its true normal force
    /// per [`text::TRACE_BIN_S`] bin, every float rounded to 1/[`JSON_SCALE`].
    pub fn zoom_json(&self, r: &AttemptRow) -> serde_json::Value {
        let bins = self
            .trace(r.attempt)
            .map(|t| text::binned(t, text::TRACE_BIN_S))
            .unwrap_or_default();
        let mut v = serde_json::json!({
            "log": self.log,
            "truncated": self.truncated,
            "end": self.end_line(),
            "attempt": r,
            "trace_bin_s": text::TRACE_BIN_S,
            "true_normal_force_bins_n": bins,
        });
        round_json(&mut v);
        v
    }
}

/// One class quantity as the world drew it and as the robot's database lists it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct WorldClassRow {
    pub class: String,
    pub field: String,
    pub database: f64,
    pub world: f64,
}

/// Every float in `analyze --json` is rounded to a multiple of 1/JSON_SCALE (1e-6 of its unit:
/// µN, µs, 1e-6 of a fraction), so scripts and snapshots do not depend on the last bits of a
/// sum.
pub const JSON_SCALE: f64 = 1e6;

fn round_json(v: &mut serde_json::Value) {
    match v {
        serde_json::Value::Number(n) if n.is_f64() => {
            if let Some(x) = n.as_f64() {
                let r = (x * JSON_SCALE).round() / JSON_SCALE;
                // -0.0 prints as "-0.0": keep the snapshot free of it.
                let r = if r == 0.0 { 0.0 } else { r };
                if let Some(m) = serde_json::Number::from_f64(r) {
                    *n = m;
                }
            }
        }
        serde_json::Value::Array(a) => a.iter_mut().for_each(round_json),
        serde_json::Value::Object(o) => o.values_mut().for_each(round_json),
        _ => {}
    }
}

/// Opens nothing: analyses an open log, compiling its model from the log's own attachments.
pub fn analyze(reader: &LogReader) -> anyhow::Result<Analysis> {
    let model = reader.compile_model()?;
    Ok(collect(reader, &model)?)
}

#[cfg(test)]
mod tests {
    use super::round_json;

    #[test]
    fn json_floats_are_rounded_to_a_millionth_and_lose_negative_zero() {
        let mut v = serde_json::json!({"a": 0.123_456_789, "b": [-1e-9, 2.5], "c": 7, "d": "x"});
        round_json(&mut v);
        assert_eq!(v["a"], 0.123_457);
        assert_eq!(serde_json::to_string(&v["b"]).unwrap(), "[0.0,2.5]");
        assert_eq!(v["c"], 7);
        assert_eq!(v["d"], "x");
    }

    #[test]
    fn html_escapes_markup() {
        assert_eq!(
            super::html::escape("<a href=\"x\">&'"),
            "&lt;a href=&quot;x&quot;&gt;&amp;&#39;"
        );
    }
}
