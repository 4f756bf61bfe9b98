//! What the robot may read of a run (issue 24): its joint encoders, the wrist F/T samples, its
//! hand's own state, the camera's detections, the demonstration as it was perceived, its own
//! inference, commands and evaluations, and the learner's tables. [`Percepts::of`] is the one
//! place that picks these out of the `State`; the agent (the skills, the learner and the
//! executor's choices and self-evaluation) takes a `Percepts`, never a `State`, so the world's
//! truth — the contact flags and true forces, the tool's true pose, the objects' true poses,
//! the individuals and their skin counters, the truth columns of the evaluations — is not
//! reachable from it by its type. `tests/src/blind.rs` checks that no agent file names `State`
//! and that poisoning every truth field changes none of the agent's proposals.
//!
//! This module must not compute anything (it copies and borrows), and must not add an accessor
//! to a truth field: the poison test fails when one does.

use lfd_core::event::{
    AnchorEstimate, AttemptEvaluated, AttemptStarted, ClustersAssigned, SkillCommanded,
    SkillStarted,
};
use lfd_core::state::{DemoState, InferenceState, QTable, State, StrokeStats};
use lfd_core::types::{FailureReason, Joints, ObjectId, Slot, Vec3};

/// The agent's view of a run at one State.
#[derive(Debug, Clone, Copy)]
pub struct Percepts<'s> {
    pub sim_time_ns: u64,
    pub seed: u64,
    /// The exploration stream's word position (the learner's own randomness).
    pub rng_explore: u128,
    /// The demonstration as the Kinect (or the recording) gave it.
    pub demo: &'s DemoState,
    pub inference: &'s InferenceState,
    pub robot: Proprioception,
    pub objects: Camera<'s>,
    pub exec: ExecRecord<'s>,
    pub learner: LearnerRecord<'s>,
    /// What the coach said, attempt by attempt (the person's words reach the robot; the
    /// world's truth a simulated coach judged from does not).
    pub coach: &'s lfd_core::state::CoachState,
    /// The back door of the poison test's planted reads ([`plant`]): only in a test build.
    #[cfg(test)]
    truth: &'s State,
}

/// The robot's own sensors: the joint encoders, the wrist F/T, the hand.
#[derive(Debug, Clone, Copy)]
pub struct Proprioception {
    pub q: Joints,
    pub qd: Joints,
    /// The last F/T sample (sensor frame, noisy, the payload included).
    pub wrench_force_n: Vec3,
    pub wrench_torque_nm: Vec3,
    /// What the hand's closed grip holds (the tactile pads and the finger encoders tell).
    pub grasped: Option<ObjectId>,
    pub finger_rad: [f64; 3],
    pub tactile_n: [f64; 9],
}

/// The robot camera's latest report of every scene object.
#[derive(Debug, Clone, Copy)]
pub struct Camera<'s> {
    objects: &'s [lfd_core::state::ObjectState],
}

/// What the camera last reported of one object.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Seen<'s> {
    /// The class the camera's detector recognises the object as.
    pub class: &'s str,
    /// The state label it last saw (empty before the first frame).
    pub state: &'s str,
    pub peeled_fraction: f64,
    pub centroid_m: Option<Vec3>,
    /// The heading it last saw (rad).
    pub yaw_rad: Option<f64>,
    /// The granular volume it last saw the object hold (m³; None: never seen holding any).
    pub fill_m3: Option<f64>,
    /// The volume the demonstration's camera saw it hold at the demonstration's start and
    /// end (m³).
    pub demo_fill_start_m3: Option<f64>,
    pub demo_fill_m3: Option<f64>,
}

impl<'s> Camera<'s> {
    /// The camera's report of `object` (None: no such object).
    pub fn get(&self, object: ObjectId) -> Option<Seen<'s>> {
        self.objects.get(object as usize).map(|o| Seen {
            class: &o.class,
            state: &o.seen_state,
            peeled_fraction: o.seen_peeled_fraction,
            centroid_m: o.seen_centroid_m,
            yaw_rad: o.seen_yaw_rad,
            fill_m3: o.seen_fill_m3,
            demo_fill_start_m3: o.demo_fill_start_m3,
            demo_fill_m3: o.demo_fill_m3,
        })
    }
}

/// The executor's own record: what it started, commanded and measured.
#[derive(Debug, Clone, Copy)]
pub struct ExecRecord<'s> {
    pub attempt: &'s Option<AttemptStarted>,
    pub attempts_started: u32,
    pub skills_started: u32,
    /// The running skill as the executor started it (its truth column left out).
    pub skill: Option<RunningSkill>,
    pub skill_ticks: u32,
    pub last_command: &'s Option<SkillCommanded>,
    pub camera_frames: u32,
    pub next_step: u32,
    pub failure: Option<FailureReason>,
    pub retracted: bool,
    pub skill_camera_frame: u32,
    pub slot: Slot,
    pub vegetables_succeeded: u32,
    pub slot_attempts: u32,
    /// The stroke's statistics from the commands' sensed values.
    pub stroke: &'s StrokeStats,
    pub seen_peeled_at_contact: Option<f64>,
    pub anchor: Option<AnchorEstimate>,
    /// Material the camera last saw on the table, and what it saw there when the attempt
    /// started (m³).
    pub seen_spilled_m3: f64,
    pub seen_spilled_at_attempt_m3: f64,
    /// The camera's fill of the attempt's task object when it started (m³).
    pub seen_fill_at_attempt_m3: Option<f64>,
}

/// The running skill's `SkillStarted` without the world's truth column
/// (`true_peeled_fraction`, which the house records for the evaluation of the method).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunningSkill {
    pub skill_index: u32,
    pub attempt: u32,
    pub policy_step: u32,
    pub skill: lfd_core::types::Skill,
    pub object: Option<ObjectId>,
    pub target_force_n: f64,
    pub gains: lfd_core::event::Gains,
    pub appended: bool,
    pub anchor_m: Vec3,
    pub start_tool_m: Vec3,
    pub start_q: Joints,
    pub transfer_q: Option<Joints>,
    pub seen_peeled_fraction: f64,
}

impl RunningSkill {
    /// The robot's fields of `s`, every field named.
    pub fn of(s: &SkillStarted) -> RunningSkill {
        lfd_core::carry!(*s => SkillStarted {
            skill_index, attempt, policy_step, skill, object, target_force_n, gains, appended,
            anchor_m, start_tool_m, start_q, transfer_q, seen_peeled_fraction,
        } drop { true_peeled_fraction } into RunningSkill)
    }
}

/// The learner's own state.
#[derive(Debug, Clone, Copy)]
pub struct LearnerRecord<'s> {
    pub clusters: &'s Option<ClustersAssigned>,
    pub tables: &'s [QTable],
    pub attempts: Evaluations<'s>,
}

/// The run's evaluated attempts as the robot judged them (the truth columns left out).
#[derive(Debug, Clone, Copy)]
pub struct Evaluations<'s> {
    all: &'s [AttemptEvaluated],
}

impl<'s> Evaluations<'s> {
    pub fn len(&self) -> usize {
        self.all.len()
    }

    pub fn is_empty(&self) -> bool {
        self.all.is_empty()
    }

    pub fn iter(&self) -> impl DoubleEndedIterator<Item = SelfEvaluation> + 's {
        self.all.iter().map(SelfEvaluation::of)
    }

    pub fn last(&self) -> Option<SelfEvaluation> {
        self.all.last().map(SelfEvaluation::of)
    }
}

/// An attempt's self-evaluation: `AttemptEvaluated` without the world's truth columns
/// (`goal_reached_true`, `damaged_true`), which only the evaluation of the method reads.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SelfEvaluation {
    pub attempt: u32,
    pub vegetable: ObjectId,
    pub slot: Slot,
    pub cluster: u8,
    pub action: u32,
    pub target_force_n: f64,
    pub goal_reached: bool,
    pub reward: f64,
    pub reason: Option<FailureReason>,
    pub peeled_fraction_gained: f64,
    pub mean_normal_force_n: f64,
    pub min_normal_force_n: f64,
    pub max_normal_force_n: f64,
    pub std_normal_force_n: f64,
    pub contact_fraction: f64,
    pub engaged_fraction: f64,
    pub contact_losses: u32,
    pub stroke_ticks: u32,
    pub damage_seen: bool,
    pub next_state: u16,
    pub vegetable_done: bool,
}

impl SelfEvaluation {
    /// The robot's columns of `a`. The destructuring names every field, so a new truth column
    /// of `AttemptEvaluated` has to be left out here by name.
    pub fn of(a: &AttemptEvaluated) -> SelfEvaluation {
        lfd_core::carry!(*a => AttemptEvaluated {
            attempt, vegetable, slot, cluster, action, target_force_n, goal_reached,
            reward, reason, peeled_fraction_gained, mean_normal_force_n, min_normal_force_n,
            max_normal_force_n, std_normal_force_n, contact_fraction, engaged_fraction,
            contact_losses, stroke_ticks, damage_seen, next_state, vegetable_done,
        } drop { goal_reached_true, damaged_true } into SelfEvaluation)
    }
}

impl<'s> Percepts<'s> {
    /// The agent's view of `state`: the one place that reads the State for the agent. Every
    /// State type is destructured by name, so a new field has to be sorted here into what the
    /// robot senses or the world's truth (`_`).
    pub fn of(state: &'s State) -> Percepts<'s> {
        let State {
            last_seq: _,
            sim_time_ns,
            phase: _,
            seed,
            rng,
            demo,
            inference,
            robot,
            objects,
            exec,
            learner,
            finished: _,
            coach,
        } = state;
        Percepts {
            sim_time_ns: *sim_time_ns,
            seed: *seed,
            rng_explore: rng.explore,
            demo,
            inference,
            robot: proprioception(robot),
            objects: Camera { objects },
            exec: exec_record(exec),
            learner: LearnerRecord {
                clusters: &learner.clusters,
                tables: &learner.tables,
                attempts: Evaluations {
                    all: &learner.attempts,
                },
            },
            coach,
            #[cfg(test)]
            truth: state,
        }
    }
}

fn proprioception(r: &lfd_core::state::RobotState) -> Proprioception {
    lfd_core::carry!(*r => lfd_core::state::RobotState {
        q, qd, wrench_force_n, wrench_torque_nm, grasped, finger_rad, tactile_n,
    } drop {
        ticks, tau_applied_nm, tool_in_world_m, contact_force_n, normal_force_n, in_contact,
        blade_engaged, contact_object, grasp_in_hand_m, hand_velocity_m_per_s,
        hand_angular_velocity_rad_per_s,
    } into Proprioception)
}

fn exec_record(e: &lfd_core::state::ExecState) -> ExecRecord<'_> {
    lfd_core::carry!(e => lfd_core::state::ExecState {
        attempt, last_command, stroke,
    } map {
        attempts_started: *attempts_started, skills_started: *skills_started,
        skill: skill.as_ref().map(RunningSkill::of), skill_ticks: *skill_ticks,
        camera_frames: *camera_frames, next_step: *next_step, failure: *failure,
        retracted: *retracted, skill_camera_frame: *skill_camera_frame,
        slot: *slot, vegetables_succeeded: *vegetables_succeeded,
        slot_attempts: *slot_attempts, seen_peeled_at_contact: *seen_peeled_at_contact,
        anchor: *anchor, seen_spilled_m3: *seen_spilled_m3,
        seen_spilled_at_attempt_m3: *seen_spilled_at_attempt_m3,
        seen_fill_at_attempt_m3: *seen_fill_at_attempt_m3,
    } drop {
        true_peeled_at_contact, true_fill_at_attempt_m3, true_spilled_at_attempt_m3,
    } into ExecRecord)
}

/// The poison test's planted reads of the world's truth (issue 24: a poison test that can
/// fail): each, when switched on for the test thread, makes one agent function read what the
/// robot cannot sense, the way a careless change would. They exist only in a test build.
#[cfg(test)]
pub(crate) mod plant {
    use std::cell::Cell;

    use super::Percepts;
    use lfd_core::types::ObjectId;

    /// One planted read.
    #[derive(Debug, Clone, Copy, PartialEq, Eq)]
    pub enum Plant {
        /// The force law presses at least a little above the individual's true engagement
        /// force (`skills::laws`).
        EngagementForce,
        /// The engagement sensing takes the world's own flag (`skills::sensing`).
        BladeEngaged,
        /// The self-evaluation judges the goal from the true peeled-cell counter
        /// (`exec::evaluate`).
        PeeledCells,
    }

    thread_local! {
        static ON: Cell<Option<Plant>> = const { Cell::new(None) };
    }

    /// Switches `plant` on (None: off) for this thread.
    pub fn set(plant: Option<Plant>) {
        ON.with(|c| c.set(plant));
    }

    fn on(plant: Plant) -> bool {
        ON.with(|c| c.get()) == Some(plant)
    }

    /// [`Plant::EngagementForce`]: the running skill object's true engagement force.
    pub fn engagement_force_n(p: &Percepts<'_>, object: Option<ObjectId>) -> Option<f64> {
        if !on(Plant::EngagementForce) {
            return None;
        }
        let o = p.truth.objects.get(object? as usize)?;
        o.individual.as_ref().map(|i| i.engage_force_n)
    }

    /// [`Plant::BladeEngaged`]: the world's engagement flag.
    pub fn blade_engaged(p: &Percepts<'_>) -> Option<bool> {
        on(Plant::BladeEngaged).then_some(p.truth.robot.blade_engaged)
    }

    /// [`Plant::PeeledCells`]: whether the individual has any truly peeled cell.
    pub fn peeled_cells(p: &Percepts<'_>, object: ObjectId) -> Option<bool> {
        if !on(Plant::PeeledCells) {
            return None;
        }
        let o = p.truth.objects.get(object as usize)?;
        Some(o.individual.as_ref().is_some_and(|i| i.peeled_cells > 0))
    }
}
