//! The `/snapshot` message. Version 4 (issue 25) stores the State without the demonstration's
//! frames: they never change after the inference, they are the log's `/demo/frame` events
//! already, and stored again in every snapshot they were 42% of the default run's payload. A
//! version-4 snapshot is `after_seq ‖ sim_time_ns ‖ demo_frames (u32) ‖ State`, the State's
//! `demo.frames` empty; the reader puts back the first `demo_frames` frames from the events
//! ([`crate::LogReader::demo_frames`]); versions 5 and 6 are laid out the same, 5's
//! `ObjectState` with the camera's heading, 6's with the granular contents too. Versions 1–3 are `after_seq ‖ sim_time_ns ‖ State`, frames included;
//! the older layouts are [`crate::legacy`]'s. This module encodes and decodes bytes; it reads
//! no file.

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
    coach: &'a lfd_core::state::CoachState,
}

impl<'a> StateRef<'a> {
    fn new(state: &'a State) -> StateRef<'a> {
        let demo_ref = |d: &'a DemoState| {
            lfd_core::carry!(d => DemoState { source } map {
                frame_count: *frame_count, rate_hz: *rate_hz,
            } drop { frames } into DemoRef { frames: &[] })
        };
        lfd_core::carry!(state => State {
            last_seq, phase, rng, inference, robot, objects, exec, learner, finished, coach,
        } map {
            sim_time_ns: *sim_time_ns, seed: *seed, demo: demo_ref(demo),
        } into StateRef)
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
    match schema_version {
        0..=3 => return crate::legacy::snapshot_v1_3(bytes).map(|s| (s, 0)),
        4 => return crate::legacy::snapshot_v4(bytes),
        5 => return crate::legacy::snapshot_v5(bytes),
        6 => return crate::legacy::snapshot_v6(bytes),
        _ => {}
    }
    let v: V4 = decode_payload(bytes).map_err(|e| e.to_string())?;
    if !v.state.demo.frames.is_empty() {
        return Err(format!(
            "a version-{} snapshot holding {} demonstration frames (they belong to the events)",
            schema_version,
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
        let (snap, missing) = decode(lfd_core::SCHEMA_VERSION, &bytes).unwrap();
        assert_eq!(missing as usize, st.demo.frames.len());
        let mut want = st.clone();
        want.demo.frames.clear();
        assert_eq!(snap.state, want);
        assert_eq!((snap.after_seq, snap.sim_time_ns), (7, st.sim_time_ns));
        assert!(bytes.len() < crate::legacy::encode_v3(7, st.sim_time_ns, &st).len());
    }

    #[test]
    fn a_version_3_snapshot_keeps_its_frames_and_drops_the_dead_field() {
        let st = folded();
        let v3 = crate::legacy::encode_v3(1, 2, &st);
        let (snap, missing) = decode(3, &v3).unwrap();
        assert_eq!(
            (snap.state, missing),
            (crate::legacy::without_headings(&st), 0)
        );
        // Read as version 4 the extra field misaligns everything after it.
        assert!(decode(4, &v3).is_err());
    }

    #[test]
    fn a_version_4_snapshot_reads_without_the_cameras_headings() {
        let mut st = folded();
        st.objects[0].seen_yaw_rad = Some(0.3);
        let v4 = crate::legacy::encode_v4(1, 2, &st);
        let (snap, missing) = decode(4, &v4).unwrap();
        assert_eq!(missing as usize, st.demo.frames.len());
        let mut want = crate::legacy::without_headings(&st);
        want.demo.frames.clear();
        assert_eq!(snap.state, want);
        // Read as version 5 the missing field misaligns everything after it.
        assert!(decode(5, &v4).is_err());
    }

    #[test]
    fn a_version_5_snapshot_reads_with_no_contents() {
        let mut st = folded();
        st.objects[0].seen_yaw_rad = Some(0.3);
        st.objects[0].contents = Some(lfd_core::state::Contents {
            material: "rice".into(),
            volume_m3: 1e-5,
        });
        st.exec.seen_spilled_m3 = 2e-6;
        let v5 = crate::legacy::encode_v5(1, 2, &st);
        let (snap, missing) = decode(5, &v5).unwrap();
        assert_eq!(missing as usize, st.demo.frames.len());
        let mut want = crate::legacy::without_contents(&st);
        want.demo.frames.clear();
        assert_eq!(snap.state.objects[0].seen_yaw_rad, Some(0.3));
        assert_eq!(snap.state, want);
        // Read as the current version the missing fields misalign everything after them.
        assert!(decode(lfd_core::SCHEMA_VERSION, &v5).is_err());
    }

    #[test]
    fn a_version_6_snapshot_reads_with_no_advice() {
        use lfd_core::event::{Advice, AdviceGiven, CoachSource, CoachVerdict, Strength};
        let mut st = folded();
        st.exec.seen_spilled_m3 = 2e-6;
        let v6 = crate::legacy::encode_v6(1, 2, &st);
        st.coach.advice.push(AdviceGiven {
            attempt: 1,
            source: CoachSource::Person,
            advice: Advice::Verdict {
                verdict: CoachVerdict::TooLight,
                strength: Strength::ALot,
            },
        });
        let (snap, missing) = decode(6, &v6).unwrap();
        assert_eq!(missing as usize, st.demo.frames.len());
        assert!(snap.state.coach.advice.is_empty());
        assert_eq!(snap.state.exec.seen_spilled_m3, 2e-6);
        let mut want = st.clone();
        want.coach = Default::default();
        want.demo.frames.clear();
        assert_eq!(snap.state, want);
        // Today's layout of the coached state round-trips, and is not version 6's.
        let mut now = Vec::new();
        encode(1, 2, &st, &mut now);
        assert_eq!(
            decode(lfd_core::SCHEMA_VERSION, &now)
                .unwrap()
                .0
                .state
                .coach,
            st.coach
        );
        assert!(
            decode(6, &now).is_err(),
            "a version-7 snapshot read as version 6"
        );
    }
}
