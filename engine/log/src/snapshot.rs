//! The `/snapshot` message. Version 4 (issue 25) stores the State without the demonstration's
//! frames: they never change after the inference, they are the log's `/demo/frame` events
//! already, and stored again in every snapshot they were 42% of the default run's payload. A
//! version-4 snapshot is `after_seq ‖ sim_time_ns ‖ demo_frames (u32) ‖ State`, the State's
//! `demo.frames` empty; the reader puts back the first `demo_frames` frames from the events
//! ([`crate::LogReader::demo_frames`]). Versions 1–3 are `after_seq ‖ sim_time_ns ‖ State`,
//! frames included. This module encodes and decodes bytes; it reads no file.

use lfd_core::codec::encode_into;
use lfd_core::state::{DemoFrame, DemoState, State};
use serde::{Deserialize, Serialize};

use crate::meta::Snapshot;
use crate::reader::decode_payload;

/// Encodes like a [`DemoState`] with no frames.
#[derive(Serialize)]
struct DemoRef<'a> {
    source: &'a Option<lfd_core::event::DemoSource>,
    frame_count: u32,
    rate_hz: f64,
    frames: &'a [DemoFrame],
}

/// Encodes like a [`State`] whose `demo.frames` is empty, without cloning it. The fields are
/// destructured exhaustively, so a field added to either struct fails to compile here.
#[derive(Serialize)]
struct StateRef<'a> {
    last_seq: &'a Option<u64>,
    sim_time_ns: u64,
    phase: &'a lfd_core::state::Phase,
    seed: u64,
    rng: &'a lfd_core::state::RngPositions,
    demo: DemoRef<'a>,
    inference: &'a lfd_core::state::InferenceState,
    robot: &'a lfd_core::state::RobotState,
    objects: &'a [lfd_core::state::ObjectState],
    exec: &'a lfd_core::state::ExecState,
    learner: &'a lfd_core::state::LearnerState,
    finished: &'a Option<lfd_core::event::RunFinished>,
}

impl<'a> StateRef<'a> {
    fn new(state: &'a State) -> StateRef<'a> {
        let State {
            last_seq,
            sim_time_ns,
            phase,
            seed,
            rng,
            demo,
            inference,
            robot,
            objects,
            exec,
            learner,
            finished,
        } = state;
        let DemoState {
            source,
            frame_count,
            rate_hz,
            frames: _,
        } = demo;
        StateRef {
            last_seq,
            sim_time_ns: *sim_time_ns,
            phase,
            seed: *seed,
            rng,
            demo: DemoRef {
                source,
                frame_count: *frame_count,
                rate_hz: *rate_hz,
                frames: &[],
            },
            inference,
            robot,
            objects,
            exec,
            learner,
            finished,
        }
    }
}

#[derive(Serialize)]
struct V4Ref<'a> {
    after_seq: u64,
    sim_time_ns: u64,
    demo_frames: u32,
    state: StateRef<'a>,
}

#[derive(Deserialize)]
struct V4 {
    after_seq: u64,
    sim_time_ns: u64,
    demo_frames: u32,
    state: State,
}

/// The version-4 snapshot of `state` into `out` (cleared first).
pub(crate) fn encode(after_seq: u64, sim_time_ns: u64, state: &State, out: &mut Vec<u8>) {
    encode_into(
        &V4Ref {
            after_seq,
            sim_time_ns,
            demo_frames: state.demo.frames.len() as u32,
            state: StateRef::new(state),
        },
        out,
    );
}

/// A decoded snapshot and how many demonstration frames it is missing (0 before version 4).
pub(crate) fn decode(schema_version: u32, bytes: &[u8]) -> Result<(Snapshot, u32), String> {
    if schema_version < 4 {
        let s: legacy::Snapshot = decode_payload(bytes).map_err(|e| e.to_string())?;
        return Ok((s.into(), 0));
    }
    let v: V4 = decode_payload(bytes).map_err(|e| e.to_string())?;
    if !v.state.demo.frames.is_empty() {
        return Err(format!(
            "a version-4 snapshot holding {} demonstration frames (they belong to the events)",
            v.state.demo.frames.len()
        ));
    }
    let snap = Snapshot {
        after_seq: v.after_seq,
        sim_time_ns: v.sim_time_ns,
        state: v.state,
    };
    Ok((snap, v.demo_frames))
}

/// The State of versions 1–3, which `ExecState::individual_attempts` (never written) was part
/// of. Every field is named in the conversions, so a field added to `State` or `ExecState`
/// fails to compile here until its value for an old snapshot is decided.
mod legacy {
    use lfd_core::event::{
        AnchorEstimate, AttemptStarted, RunFinished, SkillCommanded, SkillStarted,
    };
    use lfd_core::state::{
        DemoState, InferenceState, LearnerState, ObjectState, Phase, RngPositions, RobotState,
        StrokeStats,
    };
    use lfd_core::types::{FailureReason, Slot};
    use serde::Deserialize;

    #[derive(Debug, Deserialize)]
    pub struct Snapshot {
        after_seq: u64,
        sim_time_ns: u64,
        state: State,
    }

    #[derive(Debug, Deserialize)]
    struct State {
        last_seq: Option<u64>,
        sim_time_ns: u64,
        phase: Phase,
        seed: u64,
        rng: RngPositions,
        demo: DemoState,
        inference: InferenceState,
        robot: RobotState,
        objects: Vec<ObjectState>,
        exec: ExecState,
        learner: LearnerState,
        finished: Option<RunFinished>,
    }

    #[derive(Debug, Deserialize)]
    struct ExecState {
        attempt: Option<AttemptStarted>,
        attempts_started: u32,
        skills_started: u32,
        skill: Option<SkillStarted>,
        skill_ticks: u32,
        last_command: Option<SkillCommanded>,
        camera_frames: u32,
        next_step: u32,
        failure: Option<FailureReason>,
        retracted: bool,
        skill_camera_frame: u32,
        vegetable_index: Slot,
        vegetables_succeeded: u32,
        slot_attempts: u32,
        _individual_attempts: u32,
        stroke: StrokeStats,
        seen_peeled_at_contact: Option<f64>,
        true_peeled_at_contact: Option<f64>,
        anchor: Option<AnchorEstimate>,
    }

    impl From<Snapshot> for crate::meta::Snapshot {
        fn from(s: Snapshot) -> Self {
            let State {
                last_seq,
                sim_time_ns,
                phase,
                seed,
                rng,
                demo,
                inference,
                robot,
                objects,
                exec,
                learner,
                finished,
            } = s.state;
            let state = lfd_core::State {
                last_seq,
                sim_time_ns,
                phase,
                seed,
                rng,
                demo,
                inference,
                robot,
                objects,
                exec: exec.into(),
                learner,
                finished,
            };
            crate::meta::Snapshot {
                after_seq: s.after_seq,
                sim_time_ns: s.sim_time_ns,
                state,
            }
        }
    }

    impl From<ExecState> for lfd_core::state::ExecState {
        fn from(e: ExecState) -> Self {
            lfd_core::state::ExecState {
                attempt: e.attempt,
                attempts_started: e.attempts_started,
                skills_started: e.skills_started,
                skill: e.skill,
                skill_ticks: e.skill_ticks,
                last_command: e.last_command,
                camera_frames: e.camera_frames,
                next_step: e.next_step,
                failure: e.failure,
                retracted: e.retracted,
                skill_camera_frame: e.skill_camera_frame,
                vegetable_index: e.vegetable_index,
                vegetables_succeeded: e.vegetables_succeeded,
                slot_attempts: e.slot_attempts,
                stroke: e.stroke,
                seen_peeled_at_contact: e.seen_peeled_at_contact,
                true_peeled_at_contact: e.true_peeled_at_contact,
                anchor: e.anchor,
            }
        }
    }
}

/// Versions 1–3's snapshot: encodes like [`Snapshot`] (bincode does not encode names).
#[cfg(test)]
#[derive(Serialize)]
pub(crate) struct SnapshotRef<'a> {
    pub after_seq: u64,
    pub sim_time_ns: u64,
    pub state: &'a State,
}

/// What versions 1–3 wrote: the State's bytes with `ExecState::individual_attempts` (a u32 after
/// `slot_attempts`) put back at its place, found by encoding the fields before it.
#[cfg(test)]
pub(crate) fn encode_v3(after_seq: u64, sim_time_ns: u64, state: &State) -> Vec<u8> {
    let st = state;
    let head = lfd_core::codec::encode(&(
        after_seq,
        sim_time_ns,
        &st.last_seq,
        st.sim_time_ns,
        &st.phase,
        st.seed,
        &st.rng,
        &st.demo,
        &st.inference,
        &st.robot,
        &st.objects,
    ));
    let e = &st.exec;
    let exec_head = lfd_core::codec::encode(&(
        &e.attempt,
        e.attempts_started,
        e.skills_started,
        &e.skill,
        e.skill_ticks,
        &e.last_command,
        e.camera_frames,
        e.next_step,
        &e.failure,
        e.retracted,
        e.skill_camera_frame,
        e.vegetable_index,
        e.vegetables_succeeded,
        e.slot_attempts,
    ));
    let mut bytes = lfd_core::codec::encode(&SnapshotRef {
        after_seq,
        sim_time_ns,
        state,
    });
    let at = head.len() + exec_head.len();
    bytes.splice(at..at, 7u32.to_le_bytes());
    bytes
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testkit::{model, Run, Shape};

    /// A State after the whole synthetic run: its frames are all there.
    fn folded() -> State {
        let m = model();
        let mut st = State::initial(&m);
        for env in Run::all(&m, Shape::TINY) {
            lfd_core::reduce(&m, &mut st, &env).unwrap();
        }
        assert!(!st.demo.frames.is_empty());
        st
    }

    #[test]
    fn the_frames_are_left_out_and_everything_else_is_the_state() {
        let st = folded();
        let mut bytes = Vec::new();
        encode(7, st.sim_time_ns, &st, &mut bytes);
        let (snap, missing) = decode(4, &bytes).unwrap();
        assert_eq!(missing as usize, st.demo.frames.len());
        let mut want = st.clone();
        want.demo.frames.clear();
        assert_eq!(snap.state, want);
        assert_eq!((snap.after_seq, snap.sim_time_ns), (7, st.sim_time_ns));
        assert!(bytes.len() < encode_v3(7, st.sim_time_ns, &st).len());
    }

    #[test]
    fn a_version_3_snapshot_keeps_its_frames_and_drops_the_dead_field() {
        let st = folded();
        let v3 = encode_v3(1, 2, &st);
        let (snap, missing) = decode(3, &v3).unwrap();
        assert_eq!((snap.state, missing), (st, 0));
        // Read as version 4 the extra field misaligns everything after it.
        assert!(decode(4, &v3).is_err());
    }
}
