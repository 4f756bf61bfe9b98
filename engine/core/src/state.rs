//! [`State`]: everything a run needs for an exact continuation (like MuJoCo's `mjData`):
//! the phase cursor, RNG stream positions, the perceived demonstration, the inference results,
//! the robot, the objects and their skin, the controller memory, the executor and the learner.
//! Only [`crate::reduce`] writes it. Scratch buffers of the simulator are not State.

use serde::{Deserialize, Serialize};

use crate::event::{
    ActionAdded, AnchorEstimate, AttemptEvaluated, AttemptStarted, ClustersAssigned, DemoSource,
    ObjectDetection, PikDetected, PolicyInferred, RunFinished, SegmentClassified, SkeletonJoint,
    SkillCommanded, SkillStarted,
};
use crate::scenario::{Model, ObjectKind};
use crate::types::{FailureReason, Joints, ObjectId, Slot, Vec3};

/// Where the run is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Phase {
    /// Nothing folded yet.
    Start,
    /// `RunStarted` folded; the demonstration is being perceived.
    Demo,
    /// Every demonstration frame is in; keypoints, segments and the policy follow.
    Inference,
    /// The policy is inferred; attempts run.
    Execution,
    /// `RunFinished` folded.
    Finished,
}

/// Word positions of the ChaCha8 streams (one per purpose), so a resumed run draws the same.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct RngPositions {
    pub demo: u128,
    pub sensor: u128,
    pub explore: u128,
}

/// One perceived demonstration frame, as the inference reads it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DemoFrame {
    pub frame_time_ns: u64,
    pub joints: Vec<SkeletonJoint>,
    pub objects: Vec<ObjectDetection>,
}

impl DemoFrame {
    /// The frame a `DemoFramePerceived` adds to the state (the reducer's, and the log reader's
    /// when it restores a snapshot's frames from the events).
    pub fn perceived(f: &crate::event::DemoFramePerceived) -> DemoFrame {
        DemoFrame {
            frame_time_ns: f.frame_time_ns,
            joints: f.joints.clone(),
            objects: f.objects.clone(),
        }
    }
}

/// The demonstration as perceived so far.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct DemoState {
    pub source: Option<DemoSource>,
    pub frame_count: u32,
    pub rate_hz: f64,
    pub frames: Vec<DemoFrame>,
}

impl DemoState {
    /// Every announced frame has been perceived.
    pub fn complete(&self) -> bool {
        self.source.is_some() && self.frames.len() as u64 == self.frame_count as u64
    }
}

/// Keypoints, segments and the policy.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct InferenceState {
    pub piks: Vec<PikDetected>,
    pub segments: Vec<SegmentClassified>,
    pub policy: Option<PolicyInferred>,
}

/// The arm, the hand and the wrist sensor.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct RobotState {
    pub ticks: u64,
    pub q: Joints,
    pub qd: Joints,
    pub tau_applied_nm: Joints,
    pub tool_in_world_m: Vec3,
    pub contact_force_n: Vec3,
    pub normal_force_n: f64,
    pub in_contact: bool,
    pub blade_engaged: bool,
    pub wrench_force_n: Vec3,
    pub wrench_torque_nm: Vec3,
    pub grasped: Option<ObjectId>,
    /// The produce object the tool touches (the blade's engagement belongs to it).
    pub contact_object: Option<ObjectId>,
    /// Barrett BH-282 finger closure angles F1 F2 F3 (rad; 0 = open).
    pub finger_rad: [f64; 3],
    /// Tactile forces, 3 fingers × 3 cells (proximal, middle, distal), N.
    pub tactile_n: [f64; 9],
    /// The held object's centroid in the hand frame (set when it is grasped).
    pub grasp_in_hand_m: Vec3,
    /// Twist of the hand frame after the last tick (world).
    pub hand_velocity_m_per_s: Vec3,
    pub hand_angular_velocity_rad_per_s: Vec3,
}

/// Skin cell values.
pub const CELL_INTACT: u8 = 0;
pub const CELL_PEELED: u8 = 1;
pub const CELL_DAMAGED: u8 = 2;

/// A drawn individual of a produce class, on the board.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Individual {
    pub radius_m: f64,
    pub length_m: f64,
    pub engage_force_n: f64,
    pub release_force_n: f64,
    pub damage_force_n: f64,
    pub axial_cells: u16,
    pub angular_cells: u16,
    /// `axial × angular` cells, axial-major.
    pub skin: Vec<u8>,
    pub peeled_cells: u32,
    pub damaged_cells: u32,
}

/// A granular material an object holds: a container's contents, a spoon's load.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Contents {
    /// A material of the database.
    pub material: String,
    pub volume_m3: f64,
}

/// One object of the scene.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ObjectState {
    pub class: String,
    pub position_m: Vec3,
    pub yaw_rad: f64,
    /// On the board (or in the hand); false once removed.
    pub present: bool,
    pub attached_to_hand: bool,
    /// Produce only, once spawned.
    pub individual: Option<Individual>,
    /// What the robot's camera last saw.
    pub seen_state: String,
    pub seen_peeled_fraction: f64,
    /// The centroid the robot's camera last saw (None before the first frame that shows it).
    pub seen_centroid_m: Option<Vec3>,
    /// The heading the robot's camera last saw (rad; None before the first frame, and in a
    /// version-1–4 log, whose camera reported none).
    pub seen_yaw_rad: Option<f64>,
    /// What it holds (the world's truth; None for nothing). Version 6, like the fields below.
    pub contents: Option<Contents>,
    /// Material that fell off it onto the table, outside every container (truth, m³).
    pub spilled_m3: f64,
    /// A scooping tool's deepest immersion in the current dip (m; 0 out of any material): the
    /// world's memory of how full the bowl will come out.
    pub dip_depth_m: f64,
    /// The volume the robot's camera last saw it hold (m³; None before, or never held).
    pub seen_fill_m3: Option<f64>,
    /// The volume the demonstration's camera saw it hold at the demonstration's start and end
    /// (m³): the demonstrated amount is the difference.
    pub demo_fill_start_m3: Option<f64>,
    pub demo_fill_m3: Option<f64>,
}

/// Force statistics of an attempt's stroke (the contact skill's steady phase), folded from the
/// sensed values each `SkillCommanded` carries, so the self-evaluation reads them from State.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct StrokeStats {
    /// Commands issued during the stroke.
    pub ticks: u32,
    pub contact_ticks: u32,
    /// Ticks in contact while the tool slides, and those of them with the blade engaged.
    pub sliding_ticks: u32,
    pub engaged_ticks: u32,
    /// Sum and sum of squares of the sensed normal force over the contact ticks (N, N²).
    pub sum_normal_n: f64,
    pub sum_sq_normal_n: f64,
    /// Extremes over the contact ticks (0 before the first).
    pub min_normal_n: f64,
    pub max_normal_n: f64,
    /// Sensed contact → no-contact transitions after the first contact.
    pub contact_losses: u32,
    /// Whether the previous stroke command sensed contact.
    pub was_in_contact: bool,
}

impl StrokeStats {
    /// Folds one stroke command's sensed values.
    pub fn add(&mut self, normal_n: f64, contact: bool, sliding: bool, engaged: bool) {
        self.ticks += 1;
        if contact && sliding {
            self.sliding_ticks += 1;
            if engaged {
                self.engaged_ticks += 1;
            }
        }
        if contact {
            if self.contact_ticks == 0 {
                self.min_normal_n = normal_n;
                self.max_normal_n = normal_n;
            } else {
                self.min_normal_n = self.min_normal_n.min(normal_n);
                self.max_normal_n = self.max_normal_n.max(normal_n);
            }
            self.contact_ticks += 1;
            self.sum_normal_n += normal_n;
            self.sum_sq_normal_n += normal_n * normal_n;
        } else if self.was_in_contact {
            self.contact_losses += 1;
        }
        self.was_in_contact = contact;
    }

    /// Mean sensed normal force over the contact ticks (0 without contact).
    pub fn mean_normal_n(&self) -> f64 {
        if self.contact_ticks == 0 {
            0.0
        } else {
            self.sum_normal_n / self.contact_ticks as f64
        }
    }

    /// Fraction of the sliding contact ticks with the blade engaged (0 without any).
    pub fn engaged_fraction(&self) -> f64 {
        if self.sliding_ticks == 0 {
            0.0
        } else {
            self.engaged_ticks as f64 / self.sliding_ticks as f64
        }
    }

    /// Standard deviation of the sensed normal force over the contact ticks.
    pub fn std_normal_n(&self) -> f64 {
        if self.contact_ticks < 2 {
            return 0.0;
        }
        let n = self.contact_ticks as f64;
        let mean = self.sum_normal_n / n;
        (self.sum_sq_normal_n / n - mean * mean).max(0.0).sqrt()
    }
}

/// The executor's cursor.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct ExecState {
    pub attempt: Option<AttemptStarted>,
    pub attempts_started: u32,
    pub skills_started: u32,
    pub skill: Option<SkillStarted>,
    pub skill_ticks: u32,
    pub last_command: Option<SkillCommanded>,
    pub camera_frames: u32,
    /// The next policy step of the running attempt.
    pub next_step: u32,
    /// The first failed skill's reason in the running attempt (the rest of the policy is
    /// skipped; the closing retract still runs).
    pub failure: Option<FailureReason>,
    /// The running attempt's closing retract has ended.
    pub retracted: bool,
    /// `camera_frames` when the running (or last) skill started.
    pub skill_camera_frame: u32,
    /// The vegetable slot being worked on (0-based into the sequence) and how many of them
    /// reached the goal.
    pub slot: Slot,
    pub vegetables_succeeded: u32,
    /// Attempts on the current slot.
    pub slot_attempts: u32,
    /// The running attempt's stroke statistics.
    pub stroke: StrokeStats,
    /// Visible peeled fraction (camera; and the world's truth) when the running attempt's first
    /// force skill started: the credit baseline of the attempt.
    pub seen_peeled_at_contact: Option<f64>,
    pub true_peeled_at_contact: Option<f64>,
    /// The controller's camera-based estimate of the current skill object's position (carried
    /// across the skills of an attempt; reset when an attempt starts).
    pub anchor: Option<AnchorEstimate>,
    /// Material the robot's camera last saw on the table (m³; version 6), and what it saw there
    /// when the running attempt started (what the attempt spilled is the difference).
    pub seen_spilled_m3: f64,
    pub seen_spilled_at_attempt_m3: f64,
    /// The camera's fill of the attempt's task object when the attempt started (m³; None when
    /// it never saw it hold any): what the attempt added is the difference.
    pub seen_fill_at_attempt_m3: Option<f64>,
    /// The task object's true volume, and the true volume spilled on the table, when the
    /// attempt started (m³; the house's check).
    pub true_fill_at_attempt_m3: Option<f64>,
    pub true_spilled_at_attempt_m3: f64,
}

/// One cluster's action set and Q table.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct QTable {
    pub actions: Vec<ActionAdded>,
    /// `q[s][a]`; a row per state of the task object's class.
    pub q: Vec<Vec<f64>>,
}

impl QTable {
    /// Cluster 0's table of `move_with_contact` actions at `forces_n` (action i at
    /// `forces_n[i]`) with the rows `q`: the tables the learners' tests start from.
    pub fn move_with_contact(forces_n: &[f64], q: Vec<Vec<f64>>) -> QTable {
        let actions = forces_n.iter().enumerate().map(|(i, f)| ActionAdded {
            cluster: 0,
            skill: crate::types::Skill::MoveWithContact,
            action: i as u32,
            target_force_n: *f,
        });
        QTable {
            actions: actions.collect(),
            q,
        }
    }
}

/// The learner.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct LearnerState {
    pub clusters: Option<ClustersAssigned>,
    pub tables: Vec<QTable>,
    pub attempts: Vec<AttemptEvaluated>,
    pub q_updates: u32,
}

/// Everything a run needs to continue exactly.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct State {
    /// Seq of the last folded event (None before `RunStarted`).
    pub last_seq: Option<u64>,
    pub sim_time_ns: u64,
    pub phase: Phase,
    pub seed: u64,
    pub rng: RngPositions,
    pub demo: DemoState,
    pub inference: InferenceState,
    pub robot: RobotState,
    pub objects: Vec<ObjectState>,
    pub exec: ExecState,
    pub learner: LearnerState,
    pub finished: Option<RunFinished>,
    /// The coach's advice so far (version 7; empty in a run without a coach).
    pub coach: CoachState,
}

/// What the coach has said, oldest first: one `AdviceGiven` per coached attempt.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct CoachState {
    pub advice: Vec<crate::advice::AdviceGiven>,
}

impl CoachState {
    /// The advice on attempt `attempt`, if the coach gave any.
    pub fn on(&self, attempt: u32) -> Option<&crate::advice::AdviceGiven> {
        self.advice.iter().rev().find(|a| a.attempt == attempt)
    }
}

impl State {
    /// The state before the first event.
    pub fn initial(model: &Model) -> State {
        let objects = model
            .objects
            .iter()
            .map(|o| ObjectState {
                class: o.class_name.clone(),
                // The robot's world: where the demonstration showed the object, moved and
                // turned by what the scenario says happened after it (the demonstration itself
                // is rendered from the scenario's placement).
                position_m: core::array::from_fn(|i| o.position_m[i] + o.moved_after_demo_m[i]),
                yaw_rad: o.yaw_rad + o.turned_after_demo_rad,
                present: o.class.kind != ObjectKind::Produce,
                attached_to_hand: false,
                individual: None,
                seen_state: o.class.initial_state().to_string(),
                seen_peeled_fraction: 0.0,
                seen_centroid_m: None,
                seen_yaw_rad: None,
                contents: o.contents.as_ref().map(|c| Contents {
                    material: c.material.clone(),
                    volume_m3: o.initial_contents_m3(),
                }),
                spilled_m3: 0.0,
                dip_depth_m: 0.0,
                seen_fill_m3: None,
                demo_fill_start_m3: None,
                demo_fill_m3: None,
            })
            .collect();
        State {
            last_seq: None,
            sim_time_ns: 0,
            phase: Phase::Start,
            seed: model.seed,
            rng: RngPositions::default(),
            demo: DemoState::default(),
            inference: InferenceState::default(),
            robot: RobotState {
                q: model.spec.execution.home_q,
                ..RobotState::default()
            },
            objects,
            exec: ExecState::default(),
            learner: LearnerState::default(),
            finished: None,
            coach: CoachState::default(),
        }
    }

    /// `RunFinished` has been folded.
    pub fn finished(&self) -> bool {
        self.phase == Phase::Finished
    }

    /// The seq the next event must carry.
    pub fn next_seq(&self) -> u64 {
        self.last_seq.map_or(0, |s| s + 1)
    }

    /// The bincode bytes that define "bit-exact".
    pub fn to_bytes(&self) -> Vec<u8> {
        crate::codec::encode(self)
    }
}
