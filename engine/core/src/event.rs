//! The log's vocabulary (DESIGN §3): every fact of a run is one [`Event`] in an [`Envelope`]
//! `{seq, sim_time_ns}`. Events are past-tense facts proposed by `lfd-sim::decide` and folded by
//! [`crate::reduce`]. This module owns the payload types and the channel map; it decides nothing.
//!
//! Bump [`SCHEMA_VERSION`] on any change to an encoded type (a field added, removed, reordered or
//! retyped, a variant added anywhere but at the end of an enum).

use serde::{Deserialize, Serialize};

pub use crate::advice::{Advice, AdviceGiven, CoachSource, CoachVerdict, Strength};
use crate::types::{ContactFeature, FailureReason, Joints, ObjectId, Skill, Slot, Vec3};

/// Version of every encoded payload. A log of another version fails to load with a message
/// naming both versions. 2: the model digest and the log's source names no longer hold the
/// scenario's folder as typed (`Sources::named`), so a v1 log's digest cannot be recomputed
/// from its own sources. 3: the 1 kHz channels `/exec/command` and `/world/step` are written in
/// the compact encoding of `lfd_log::compact` (a primitive equal to the channel's previous
/// message is not repeated); the event types and every other channel are as in version 2.
/// 4: chunks are zstd-compressed; `/exec/command`, `/world/step` and `/sensor/wrench` are
/// predicted from the channel's two previous messages instead of masked; a snapshot holds no
/// demonstration frames (they are the `/demo/frame` events), and `ExecState` lost a field that
/// was never written (`individual_attempts`; older snapshots are read through their own layout,
/// `lfd_log::snapshot`); no message indexes. The event types are as in version 3
/// (`lfd_log::compact`). 5: the camera reports each object's heading (`ObjectSeen::yaw_rad`)
/// and `ObjectState` keeps the last one (`seen_yaw_rad`); older camera messages and snapshots
/// are read through their own layouts (`lfd_log::legacy`). 6: granular contents: three
/// `ObjectChange`s (`Dipped`, `Scooped`, `Poured`), the `ContentsPerceived` event, two failure
/// reasons, all appended (a version-5 log decodes as it is); `ObjectState` and `ExecState` gained
/// fields, so a version-5 snapshot is read through its own layout. 7: coaching (issue 28): the
/// `AdviceGiven` event on the `/coach` channel and `ActionChoice::Coached`, appended (a
/// version-6 log decodes as it is); the State gained `coach`, so a version-6 snapshot is read
/// through its own layout.
pub const SCHEMA_VERSION: u32 = 7;
/// Versions this build reads. Version 1 encodes every payload as version 2 does; only its model
/// digest hashed the scenario's path as it was typed ([`crate::scenario::Sources::digest_v1`]).
/// Version 2 holds the same events as version 3, every message in plain bincode; version 3 the
/// same events as version 4 in its own encoding; version 4 the camera's objects without a
/// heading. All replay, verify their snapshots and
/// analyse; none can be re-simulated byte for byte (a new run writes version 4) or resumed.
pub const READABLE_SCHEMA_VERSIONS: [u32; 7] = [1, 2, 3, 4, 5, 6, 7];

/// The envelope of every event.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Envelope {
    /// Exactly the previous event's `seq + 1`; the first event (`RunStarted`) has seq 0.
    pub seq: u64,
    /// Simulated time; never decreases. MCAP `log_time` = `publish_time` = this.
    pub sim_time_ns: u64,
    pub event: Event,
}

/// Every fact of a run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Event {
    RunStarted(RunStarted),
    DemoStarted(DemoStarted),
    DemoFramePerceived(DemoFramePerceived),
    PikDetected(PikDetected),
    SegmentClassified(SegmentClassified),
    PolicyInferred(PolicyInferred),
    ClustersAssigned(ClustersAssigned),
    AttemptStarted(AttemptStarted),
    SkillStarted(SkillStarted),
    SkillCommanded(SkillCommanded),
    WorldStepped(WorldStepped),
    WrenchSampled(WrenchSampled),
    ScenePerceived(ScenePerceived),
    ObjectChanged(ObjectChanged),
    SkillEnded(SkillEnded),
    ActionAdded(ActionAdded),
    AttemptEvaluated(AttemptEvaluated),
    QUpdated(QUpdated),
    RunFinished(RunFinished),
    /// Last, so the encoded indices of the earlier events stay as they were (version 6).
    ContentsPerceived(ContentsPerceived),
    /// A coach's advice on an attempt (version 7; last, like the one above).
    AdviceGiven(AdviceGiven),
}

/// MCAP channels, one per row of DESIGN §3 (plus `/learn/cluster`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Channel {
    Run,
    DemoFrame,
    InferPik,
    InferSegment,
    InferPolicy,
    ExecSkill,
    ExecCommand,
    WorldStep,
    SensorWrench,
    SensorCamera,
    WorldObject,
    LearnCluster,
    LearnAction,
    LearnAttempt,
    LearnQ,
    Snapshot,
    /// A coach's advice (version 7; last, so the earlier channels keep their ids).
    Coach,
}

impl Channel {
    /// Every channel, in registration order (fixes MCAP channel ids).
    pub const ALL: [Channel; 17] = [
        Channel::Run,
        Channel::DemoFrame,
        Channel::InferPik,
        Channel::InferSegment,
        Channel::InferPolicy,
        Channel::ExecSkill,
        Channel::ExecCommand,
        Channel::WorldStep,
        Channel::SensorWrench,
        Channel::SensorCamera,
        Channel::WorldObject,
        Channel::LearnCluster,
        Channel::LearnAction,
        Channel::LearnAttempt,
        Channel::LearnQ,
        Channel::Snapshot,
        Channel::Coach,
    ];

    /// The MCAP topic.
    pub fn topic(self) -> &'static str {
        match self {
            Channel::Run => "/run",
            Channel::DemoFrame => "/demo/frame",
            Channel::InferPik => "/infer/pik",
            Channel::InferSegment => "/infer/segment",
            Channel::InferPolicy => "/infer/policy",
            Channel::ExecSkill => "/exec/skill",
            Channel::ExecCommand => "/exec/command",
            Channel::WorldStep => "/world/step",
            Channel::SensorWrench => "/sensor/wrench",
            Channel::SensorCamera => "/sensor/camera",
            Channel::WorldObject => "/world/object",
            Channel::LearnCluster => "/learn/cluster",
            Channel::LearnAction => "/learn/action",
            Channel::LearnAttempt => "/learn/attempt",
            Channel::LearnQ => "/learn/q",
            Channel::Snapshot => "/snapshot",
            Channel::Coach => "/coach",
        }
    }

    /// The channel of a topic name.
    pub fn from_topic(topic: &str) -> Option<Channel> {
        Channel::ALL.into_iter().find(|c| c.topic() == topic)
    }

    /// The schema name of the channel's messages: the Rust type they decode to.
    pub fn schema_name(self) -> &'static str {
        match self {
            Channel::Snapshot => "lfd_log::Snapshot",
            _ => "lfd_core::Envelope",
        }
    }
}

impl Event {
    /// The channel this event is written to.
    pub fn channel(&self) -> Channel {
        match self {
            Event::RunStarted(_) | Event::RunFinished(_) => Channel::Run,
            Event::DemoStarted(_) | Event::DemoFramePerceived(_) => Channel::DemoFrame,
            Event::PikDetected(_) => Channel::InferPik,
            Event::SegmentClassified(_) => Channel::InferSegment,
            Event::PolicyInferred(_) => Channel::InferPolicy,
            Event::SkillStarted(_) | Event::SkillEnded(_) => Channel::ExecSkill,
            Event::SkillCommanded(_) => Channel::ExecCommand,
            Event::WorldStepped(_) => Channel::WorldStep,
            Event::WrenchSampled(_) => Channel::SensorWrench,
            Event::ScenePerceived(_) => Channel::SensorCamera,
            Event::ContentsPerceived(c) => match c.camera {
                ContentsCamera::Demonstration => Channel::DemoFrame,
                ContentsCamera::Robot => Channel::SensorCamera,
            },
            Event::ObjectChanged(_) => Channel::WorldObject,
            Event::ClustersAssigned(_) => Channel::LearnCluster,
            Event::ActionAdded(_) => Channel::LearnAction,
            Event::AttemptStarted(_) | Event::AttemptEvaluated(_) => Channel::LearnAttempt,
            Event::QUpdated(_) => Channel::LearnQ,
            Event::AdviceGiven(_) => Channel::Coach,
        }
    }

    /// The variant's name, for printing and error messages.
    pub fn name(&self) -> &'static str {
        match self {
            Event::RunStarted(_) => "RunStarted",
            Event::DemoStarted(_) => "DemoStarted",
            Event::DemoFramePerceived(_) => "DemoFramePerceived",
            Event::PikDetected(_) => "PikDetected",
            Event::SegmentClassified(_) => "SegmentClassified",
            Event::PolicyInferred(_) => "PolicyInferred",
            Event::ClustersAssigned(_) => "ClustersAssigned",
            Event::AttemptStarted(_) => "AttemptStarted",
            Event::SkillStarted(_) => "SkillStarted",
            Event::SkillCommanded(_) => "SkillCommanded",
            Event::WorldStepped(_) => "WorldStepped",
            Event::WrenchSampled(_) => "WrenchSampled",
            Event::ScenePerceived(_) => "ScenePerceived",
            Event::ObjectChanged(_) => "ObjectChanged",
            Event::SkillEnded(_) => "SkillEnded",
            Event::ActionAdded(_) => "ActionAdded",
            Event::AttemptEvaluated(_) => "AttemptEvaluated",
            Event::QUpdated(_) => "QUpdated",
            Event::RunFinished(_) => "RunFinished",
            Event::ContentsPerceived(_) => "ContentsPerceived",
            Event::AdviceGiven(_) => "AdviceGiven",
        }
    }
}

/// Seq 0: what run this is.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunStarted {
    pub schema_version: u32,
    pub engine_version: String,
    /// SHA-256 of the model's sources (scenario, database, robot, skills, demo).
    pub model_digest: [u8; 32],
    pub seed: u64,
    pub scenario_name: String,
}

/// Where a demonstration comes from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum DemoSource {
    /// The scenario's demonstrator script, rendered through the Kinect model.
    Synthetic,
    /// A recorded CSV (path as written in the scenario).
    Recorded { path: String },
}

/// The demonstration begins: how many frames follow and at what rate.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DemoStarted {
    pub source: DemoSource,
    pub frame_count: u32,
    /// Nominal frame rate (30 for the Kinect; a recording's own rate otherwise).
    pub rate_hz: f64,
}

/// One tracked skeleton joint (Kinect v2 index 0..25 and camera-frame position).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SkeletonJoint {
    /// Kinect v2 `JointType` index (WristRight 10, HandRight 11, HandTipRight 23, ThumbRight 24).
    pub joint: u8,
    pub position_m: Vec3,
}

/// One object detection of a demonstration frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ObjectDetection {
    pub object: ObjectId,
    pub centroid_m: Vec3,
    /// The state label from the class's possible states (e.g. `unpeeled`, `peeled`); empty
    /// when the source has no state (a recording without `state.<id>` columns).
    pub state: String,
    pub confidence: f64,
}

/// A demonstration frame as the Kinect (or the recording) gives it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DemoFramePerceived {
    /// 0-based frame index.
    pub frame: u32,
    /// Time of the frame within the demonstration.
    pub frame_time_ns: u64,
    /// Tracked joints only; an untracked frame has none.
    pub joints: Vec<SkeletonJoint>,
    pub objects: Vec<ObjectDetection>,
    /// Word position of the demo RNG stream after rendering this frame (0 for a recording).
    pub rng_demo_word_pos: u128,
}

/// A physical interaction keypoint: a frame where ψ or φ flipped (after debouncing).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PikDetected {
    /// 1-based; each is the previous + 1.
    pub index: u32,
    pub frame: u32,
    pub frame_time_ns: u64,
    pub feature: ContactFeature,
    /// ψ: [the object]; φ: [the object, its nearest other object].
    pub objects: Vec<ObjectId>,
    pub new_value: bool,
    /// Hand position (HandRight) at the keypoint.
    pub hand_m: Vec3,
    /// Every detected object's centroid at the keypoint.
    pub object_positions_m: Vec<(ObjectId, Vec3)>,
}

/// A demonstration segment Θᵢ between keypoints, classified into an a-priori skill.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SegmentClassified {
    /// 1-based.
    pub index: u32,
    pub frame_start: u32,
    /// Inclusive.
    pub frame_end: u32,
    /// The object the hand interacts with (or, with κ = 0, the one of the next segment).
    pub object: Option<ObjectId>,
    pub psi: bool,
    pub phi: bool,
    /// u(Ẋ): the relative distance to the object grows (1) or not (0).
    pub u_x: bool,
    /// u(Ẏ): the hand's absolute vertical velocity is ≥ 0.
    pub u_y: bool,
    pub skill: Skill,
    /// Xᵢ: hand position relative to the object's centroid, one sample per frame.
    pub relative_trajectory_m: Vec<Vec3>,
    /// The object's state at the segment's end, as seen in the demonstration.
    pub end_state: String,
}

/// One step of the policy Π = [(Cᵢ, s*ᵢ, Θᵢ)].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PolicyStep {
    pub skill: Skill,
    /// The object the skill acts on.
    pub object: Option<ObjectId>,
    /// s*ᵢ: the object's state expected after the skill.
    pub goal_state: String,
    /// Θᵢ: the demonstrated segment (None for an inserted transition).
    pub segment: Option<u32>,
    /// True when the step was inserted as a transition between two demonstrated classes.
    pub transition: bool,
}

/// The inferred policy.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PolicyInferred {
    pub steps: Vec<PolicyStep>,
    /// Where the task goal came from: the demonstration's states or the scenario's task context.
    pub goal_from_task_context: bool,
}

/// The stiffness clusters (k-means, k = 2, over the database) and each class's assignment.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ClustersAssigned {
    /// Cluster centroids in log10(Young's modulus / Pa), ascending.
    pub centroids_log10_pa: Vec<f64>,
    /// (class name, cluster index) for every produce class of the database, sorted by name.
    pub assignments: Vec<(String, u8)>,
    /// The Q-learning state space: the task class's possible states (row s of every table).
    pub state_labels: Vec<String>,
    /// k-means iterations until the assignment stopped changing.
    pub iterations: u32,
}

/// How the learner chose the action of an attempt.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum ActionChoice {
    /// The best action of the table (the first attempt uses the demonstrated calibration).
    Exploit,
    /// A new action was added and is tried.
    ExploreNew,
    /// A random existing action is retried.
    ExploreRandom,
    /// A method without learning (fixed force) or a fixed grid.
    Fixed,
    /// The policy has no force skill, so there is no force to learn: the attempt runs the
    /// demonstrated policy again (action 0, no target force). Last, so older logs decode.
    Repeat,
    /// The force a coach's directional verdict on the cluster's previous attempt asked for
    /// (version 7; last, so older logs decode).
    Coached,
}

/// An attempt at the policy begins.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AttemptStarted {
    /// 1-based over the whole run.
    pub attempt: u32,
    /// The vegetable (object) being worked on.
    pub vegetable: ObjectId,
    /// 0-based position of the vegetable in the run's sequence (`learning.vegetables`).
    pub slot: Slot,
    /// 1-based attempt on this vegetable individual (the fresh strip's number under
    /// `Credit::FreshStrip`).
    pub slot_attempt: u32,
    pub cluster: u8,
    pub action: u32,
    pub target_force_n: f64,
    pub choice: ActionChoice,
    /// The Q-learning state s of the attempt (index into `ClustersAssigned::state_labels`).
    pub state: u16,
    /// Word position of the exploration RNG stream after the choice.
    pub rng_explore_word_pos: u128,
}

/// Controller gains of a skill: eq. (1) `x_{t+1} = x_t + k1(f + k2·ḟ)` for positional skills
/// (k1 per tick, k2 in s), eq. (2) `τ = JᵀF_d + K1(f + K2·ḟ)` for force skills (k1 = K1 in
/// N·m/rad, scaled per joint by the arm's effort limits; k2 = K2 in s); `k_force` is the gain of
/// the normal-force error (N of extra command per N of error), `tau_filter_s` the time constant
/// of the low-pass on f before it is differentiated.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Gains {
    pub k1: f64,
    pub k2: f64,
    pub k_force: f64,
    pub filter_tau_s: f64,
}

/// A skill of the policy begins.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SkillStarted {
    /// 1-based over the whole run.
    pub skill_index: u32,
    pub attempt: u32,
    /// Index in the policy's steps (0-based).
    pub policy_step: u32,
    pub skill: Skill,
    pub object: Option<ObjectId>,
    pub target_force_n: f64,
    pub gains: Gains,
    /// True for a skill the executor appends after the policy (the closing retract); then
    /// `policy_step` names the step it follows.
    pub appended: bool,
    /// Where the robot's camera last saw the skill's object (the re-anchoring reference of the
    /// skill's relative trajectory); the tool position when the skill has no object or the
    /// camera has not seen it yet.
    pub anchor_m: Vec3,
    /// The commanded tool position when the skill starts (eq. 1's x_0).
    pub start_tool_m: Vec3,
    /// The joint configuration when the skill starts (its tool orientation is the one a skill
    /// without a surface to orient to holds).
    pub start_q: Joints,
    /// The skill's gross motion, a minimum-jerk move of the joint set-point to this
    /// configuration (the approach: an IK solution above its goal, solved from the home
    /// configuration; the closing retract: home); None when the skill has none.
    pub transfer_q: Option<Joints>,
    /// Visible peeled fraction of the object as the camera last saw it, at the skill's start.
    pub seen_peeled_fraction: f64,
    /// The world's truth of the same (for the evaluation's `goal_reached_true`; no controller
    /// reads it).
    pub true_peeled_fraction: f64,
}

/// One controller command (1 kHz).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SkillCommanded {
    pub tau_nm: Joints,
    pub desired_tool_in_world_m: Vec3,
    /// The commanded contact force F_d.
    pub desired_force_n: f64,
    /// The feedback error f (joint space for trajectory skills).
    pub error: Joints,
    /// The low-passed f (controller memory: ḟ is differentiated from it).
    pub error_filtered: Joints,
    /// The low-passed normal-force error (controller memory of the force loop).
    pub force_error_filtered_n: f64,
    /// Index of the trajectory point being tracked.
    pub waypoint: u32,
    /// The skill's phase (controller memory): the approach 0 = joint transfer, 1 = fine reach;
    /// the closing retract 0 = lift, 1 = joint transfer home; other skills 0.
    pub phase: u8,
    /// When (skill tick) and from where (joint set-point) the current phase started.
    pub phase_start_tick: u32,
    pub phase_start_q: Joints,
    /// The joint set-point from damped-least-squares IK (controller memory).
    pub desired_q: Joints,
    /// The hand command: true = close (grasp), false = open.
    pub hand_closed: bool,
    /// The normal contact force the controller read from the wrist F/T (tool gravity removed).
    pub measured_normal_force_n: f64,
    /// The tangential force magnitude the controller read from the wrist F/T.
    pub measured_tangential_force_n: f64,
    /// Contact as the controller senses it from the F/T (normal force above the contact
    /// threshold, with hysteresis).
    pub sensed_contact: bool,
    /// Blade engagement as the controller senses it: tangential force above the Coulomb part
    /// by at least half the class's cutting resistance `G_c·w`.
    pub sensed_engaged: bool,
    /// Velocity of the F/T payload's centre of mass from the encoders (world, m/s): the next
    /// tick's F/T reading is compensated for the payload's acceleration with it.
    pub payload_velocity_m_per_s: Vec3,
    /// The stroke's steady phase (after the force ramp, while the trajectory still moves):
    /// the attempt's force statistics are taken over these commands.
    pub steady: bool,
    /// The tool slides along the surface (tangential speed from the encoders above 5 mm/s):
    /// only then does the tangential force tell engagement.
    pub sliding: bool,
    /// Consecutive commands without sensed contact since the skill's first contact (the
    /// contact-loss timer of the force skills).
    pub no_contact_ticks: u32,
    /// The controller's running estimate of where the skill's object is, from the robot's
    /// camera frames (controller memory; the re-anchoring reference).
    pub anchor: Option<AnchorEstimate>,
}

/// The executor's estimate of an object's position from the robot's camera: the running mean
/// of the centroids it saw (an exponential mean after [`AnchorEstimate::MAX_FRAMES`] frames).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct AnchorEstimate {
    pub object: ObjectId,
    pub position_m: Vec3,
    /// Camera frames averaged (capped at `MAX_FRAMES`).
    pub frames: u32,
    /// The camera frame count when the estimate last took a frame.
    pub camera_frame: u32,
}

impl AnchorEstimate {
    /// The running mean becomes an exponential mean with weight 1/MAX_FRAMES from here on.
    pub const MAX_FRAMES: u32 = 30;
}

/// Ground truth after one world tick.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WorldStepped {
    pub q: Joints,
    pub qd: Joints,
    pub tau_applied_nm: Joints,
    /// Contact force on the tool, world frame.
    pub contact_force_n: Vec3,
    pub normal_force_n: f64,
    pub in_contact: bool,
    pub blade_engaged: bool,
    /// Tool tip position, world frame.
    pub tool_in_world_m: Vec3,
    /// The produce object the tool touches (None without produce contact).
    pub contact_object: Option<ObjectId>,
    /// Centroid of the held object, world frame (the tool position when nothing is held).
    pub held_object_in_world_m: Vec3,
    /// Barrett BH-282 finger closure angles F1 F2 F3 (rad; 0 = open).
    pub finger_rad: [f64; 3],
    /// Tactile forces, 3 fingers × 3 cells (proximal, middle, distal), N.
    pub tactile_n: [f64; 9],
    /// Twist of the hand frame after the step (world): its origin's velocity and its angular
    /// velocity (the F/T's inertial term of the next tick differentiates it).
    pub hand_velocity_m_per_s: Vec3,
    pub hand_angular_velocity_rad_per_s: Vec3,
}

/// The wrist F/T sensor as it reads (noisy).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WrenchSampled {
    pub force_n: Vec3,
    pub torque_nm: Vec3,
    pub rng_sensor_word_pos: u128,
}

/// One object as the robot's camera sees it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ObjectSeen {
    pub object: ObjectId,
    pub centroid_m: Vec3,
    pub state: String,
    /// Peeled fraction of the visible surface (cells facing the camera).
    pub visible_peeled_fraction: f64,
    /// The heading of the object's long axis in the table plane (rad, from the world's x axis,
    /// with the camera's noise; version 5). None in a version-1–4 log, whose camera reported
    /// none.
    pub yaw_rad: Option<f64>,
}

/// The robot's camera (30 Hz during execution).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ScenePerceived {
    pub frame: u32,
    pub objects: Vec<ObjectSeen>,
    pub rng_sensor_word_pos: u128,
}

/// What changed on an object.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum ObjectChange {
    /// A vegetable individual is placed on the board with its drawn thresholds.
    Spawned {
        class: String,
        position_m: Vec3,
        yaw_rad: f64,
        radius_m: f64,
        length_m: f64,
        engage_force_n: f64,
        release_force_n: f64,
        damage_force_n: f64,
        /// Skin grid: cells along the axis × around the circumference.
        axial_cells: u16,
        angular_cells: u16,
        /// Word position of the sensor RNG stream after the individual's draw.
        rng_sensor_word_pos: u128,
    },
    /// Skin cells peeled (indices into the axial × angular grid).
    CellsPeeled { cells: Vec<u32> },
    /// Cells gouged by too much force.
    CellsDamaged { cells: Vec<u32> },
    /// The object is attached to the hand, its centroid at `in_hand_m` in the hand frame.
    Grasped { in_hand_m: Vec3 },
    /// The object is detached from the hand.
    Released { position_m: Vec3 },
    /// The object is taken off the board (done with it).
    Removed,
    /// A scooping tool's bowl is in a granular material at `depth_m` below its surface, deeper
    /// than before in this dip (0: it has come out). Version 6.
    Dipped { depth_m: f64 },
    /// A scooping tool lifted `volume_m3` of `from`'s material out of it. Version 6.
    Scooped { from: ObjectId, volume_m3: f64 },
    /// `volume_m3` of what a tool carries fell off it: into a container (`into`), or onto the
    /// table (None: spilled). Version 6.
    Poured {
        into: Option<ObjectId>,
        volume_m3: f64,
    },
}

/// Which camera saw the contents.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum ContentsCamera {
    /// The Kinect of the demonstration, at its end: the amounts the demonstration left.
    Demonstration,
    /// The robot's camera, in the frame of the `ScenePerceived` just before.
    Robot,
}

/// How much of a granular material the camera sees an object hold.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FillSeen {
    pub object: ObjectId,
    /// The held volume, from the level the camera sees (m³, with its noise).
    pub fill_m3: f64,
}

/// A camera's view of the granular contents of a scene (version 6; only scenes with contents
/// have it): every object that holds or can hold some, and what lies on the table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ContentsPerceived {
    pub camera: ContentsCamera,
    pub frame: u32,
    pub fills: Vec<FillSeen>,
    /// Material the camera sees on the table, outside every container (m³, with its noise).
    pub spilled_m3: f64,
    pub rng_sensor_word_pos: u128,
}

/// An object changed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ObjectChanged {
    pub object: ObjectId,
    pub change: ObjectChange,
}

/// How a skill ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum SkillOutcome {
    GoalReached,
    Failed(FailureReason),
}

/// A skill ended.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SkillEnded {
    pub skill_index: u32,
    pub outcome: SkillOutcome,
    /// Ticks the skill ran.
    pub ticks: u32,
}

/// A new action in a cluster's action set.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ActionAdded {
    pub cluster: u8,
    pub skill: Skill,
    /// 0-based; each is the previous + 1 within the cluster.
    pub action: u32,
    pub target_force_n: f64,
}

/// The robot's self-evaluation of an attempt.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AttemptEvaluated {
    pub attempt: u32,
    pub vegetable: ObjectId,
    /// 0-based position of the vegetable in the run's sequence.
    pub slot: Slot,
    pub cluster: u8,
    pub action: u32,
    pub target_force_n: f64,
    /// The robot's verdict (camera, credited gain), for every method (`Method::Fixed` too).
    pub goal_reached: bool,
    /// The world's truth: the attempt's true visible peeled gain reached the goal threshold.
    pub goal_reached_true: bool,
    pub reward: f64,
    pub reason: Option<FailureReason>,
    /// Visible peeled fraction gained by this attempt (camera).
    pub peeled_fraction_gained: f64,
    /// Force statistics while in contact during the stroke (from the F/T sensor); 0 when the
    /// stroke never sensed contact.
    pub mean_normal_force_n: f64,
    pub min_normal_force_n: f64,
    pub max_normal_force_n: f64,
    pub std_normal_force_n: f64,
    /// Fraction of the stroke's ticks in (sensed) contact.
    pub contact_fraction: f64,
    /// Fraction of the stroke's sliding contact ticks with the blade engaged (sensed from the
    /// F/T).
    pub engaged_fraction: f64,
    /// Sensed contact → no-contact transitions during the stroke, however short; a flicker is
    /// not a failure reason (`contact_lost` is the skill's 200 ms dropout).
    pub contact_losses: u32,
    /// Ticks of the stroke (the contact skill).
    pub stroke_ticks: u32,
    /// The robot saw gouged flesh (the camera's `damaged` label) or felt it (the F/T sensed the
    /// blade cutting along the stroke yet nothing peeled), for every method.
    pub damage_seen: bool,
    /// The world's truth: the individual has gouged cells.
    pub damaged_true: bool,
    /// The Q-learning transition's s' (index into the state labels).
    pub next_state: u16,
    /// The executor moves on to the next vegetable (goal reached or this one's limit hit).
    pub vegetable_done: bool,
}

/// One Q-learning update.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct QUpdated {
    pub cluster: u8,
    /// The transition (s, a, r, s') of the update: the attempt's Q state, its action (index into
    /// the cluster's action set), its reward and the state it led to.
    pub state: u16,
    pub action: u32,
    pub reward: f64,
    pub next_state: u16,
    pub alpha: f64,
    pub gamma: f64,
    /// Must equal the table's value before the update.
    pub q_old: f64,
    pub q_new: f64,
}

/// The run is over.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunFinished {
    pub success: bool,
    pub attempts: u32,
    /// Vegetables worked on, and how many of them reached the goal.
    pub vegetables: u32,
    pub vegetables_succeeded: u32,
    pub summary: String,
}

/// An event proposed by `decide`, before the driver gives it its seq.
#[derive(Debug, Clone, PartialEq)]
pub struct Proposed {
    pub sim_time_ns: u64,
    pub event: Event,
}
