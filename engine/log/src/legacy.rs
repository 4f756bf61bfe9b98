//! The layouts of older schema versions that this build still reads, each converted to today's
//! types on decoding:
//! - `/sensor/camera` messages of versions 1–4: the camera reported no heading
//!   (`ObjectSeen::yaw_rad` reads as None);
//! - snapshots of versions 1–3 (the State with the demonstration's frames and the dead
//!   `ExecState::individual_attempts`) and of version 4 (without the frames); in both,
//!   `ObjectState` has no `seen_yaw_rad` (None);
//! - snapshots of version 5: `ObjectState` and `ExecState` without version 6's granular
//!   contents (nothing held, nothing spilled or seen: a version-5 scene had no contents);
//! - snapshots of version 6: the State without version 7's `coach` (no advice: coaching did
//!   not exist).
//!
//! Every field is named in the conversions, so a field added to a State type or to `ObjectSeen`
//! fails to compile here until its value for an old log is decided. This module decodes bytes;
//! it reads no file and writes no old layout (its test-only encoders make old bytes for tests).

use lfd_core::event::{
    AnchorEstimate, AttemptStarted, Envelope, Event, ObjectSeen, RunFinished, ScenePerceived,
    SkillCommanded, SkillStarted,
};
use lfd_core::state::{
    DemoState, Individual, InferenceState, LearnerState, ObjectState, Phase, RngPositions,
    RobotState, StrokeStats,
};
use lfd_core::types::{FailureReason, ObjectId, Slot, Vec3};
use serde::{Deserialize, Serialize};

use crate::meta::Snapshot;
use crate::reader::decode_payload;

/// `ObjectSeen` before version 5.
#[derive(Debug, Serialize, Deserialize)]
struct ObjectSeenV4 {
    object: ObjectId,
    centroid_m: Vec3,
    state: String,
    visible_peeled_fraction: f64,
}

/// An envelope of `ScenePerceived` before version 5, the event's variant index included.
#[derive(Debug, Serialize, Deserialize)]
struct CameraEnvelopeV4 {
    seq: u64,
    sim_time_ns: u64,
    variant: u32,
    frame: u32,
    objects: Vec<ObjectSeenV4>,
    rng_sensor_word_pos: u128,
}

/// `Event::ScenePerceived`'s variant index, as bincode writes it (read off an encoding, so a
/// variant added before it cannot go unnoticed).
fn camera_variant() -> u32 {
    let e = Envelope {
        seq: 0,
        sim_time_ns: 0,
        event: Event::ScenePerceived(ScenePerceived {
            frame: 0,
            objects: Vec::new(),
            rng_sensor_word_pos: 0,
        }),
    };
    let bytes = lfd_core::codec::encode(&e);
    u32::from_le_bytes([bytes[16], bytes[17], bytes[18], bytes[19]])
}

/// A `/sensor/camera` message of versions 1–4.
pub(crate) fn camera_envelope(data: &[u8]) -> Result<Envelope, String> {
    let v: CameraEnvelopeV4 = decode_payload(data).map_err(|e| e.to_string())?;
    if v.variant != camera_variant() {
        return Err(format!(
            "a /sensor/camera message of event variant {} (ScenePerceived is {})",
            v.variant,
            camera_variant()
        ));
    }
    let objects = v
        .objects
        .into_iter()
        .map(|o| {
            lfd_core::carry!(o => ObjectSeenV4 {
                object, centroid_m, state, visible_peeled_fraction,
            } into ObjectSeen { yaw_rad: None })
        })
        .collect();
    Ok(Envelope {
        seq: v.seq,
        sim_time_ns: v.sim_time_ns,
        event: Event::ScenePerceived(ScenePerceived {
            frame: v.frame,
            objects,
            rng_sensor_word_pos: v.rng_sensor_word_pos,
        }),
    })
}

/// `ObjectState` before version 5.
#[derive(Debug, Serialize, Deserialize)]
struct ObjectStateV4 {
    class: String,
    position_m: Vec3,
    yaw_rad: f64,
    present: bool,
    attached_to_hand: bool,
    individual: Option<Individual>,
    seen_state: String,
    seen_peeled_fraction: f64,
    seen_centroid_m: Option<Vec3>,
}

impl From<ObjectStateV4> for ObjectState {
    fn from(o: ObjectStateV4) -> Self {
        lfd_core::carry!(o => ObjectStateV4 {
            class, position_m, yaw_rad, present, attached_to_hand, individual, seen_state,
            seen_peeled_fraction, seen_centroid_m,
        } into ObjectStateV5 { seen_yaw_rad: None })
        .into()
    }
}

/// `ObjectState` of version 5 (the heading, no contents).
#[derive(Debug, Serialize, Deserialize)]
struct ObjectStateV5 {
    class: String,
    position_m: Vec3,
    yaw_rad: f64,
    present: bool,
    attached_to_hand: bool,
    individual: Option<Individual>,
    seen_state: String,
    seen_peeled_fraction: f64,
    seen_centroid_m: Option<Vec3>,
    seen_yaw_rad: Option<f64>,
}

impl From<ObjectStateV5> for ObjectState {
    fn from(o: ObjectStateV5) -> Self {
        lfd_core::carry!(o => ObjectStateV5 {
            class, position_m, yaw_rad, present, attached_to_hand, individual, seen_state,
            seen_peeled_fraction, seen_centroid_m, seen_yaw_rad,
        } into ObjectState {
            contents: None, spilled_m3: 0.0, dip_depth_m: 0.0, seen_fill_m3: None,
            demo_fill_start_m3: None, demo_fill_m3: None,
        })
    }
}

/// `ExecState` of versions 1–3, with the never-written `individual_attempts`.
#[derive(Debug, Serialize, Deserialize)]
struct ExecStateV3 {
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
    slot: Slot,
    vegetables_succeeded: u32,
    slot_attempts: u32,
    individual_attempts: u32,
    stroke: StrokeStats,
    seen_peeled_at_contact: Option<f64>,
    true_peeled_at_contact: Option<f64>,
    anchor: Option<AnchorEstimate>,
}

impl From<ExecStateV3> for lfd_core::state::ExecState {
    fn from(e: ExecStateV3) -> Self {
        lfd_core::carry!(e => ExecStateV3 {
            attempt, attempts_started, skills_started, skill, skill_ticks, last_command,
            camera_frames, next_step, failure, retracted, skill_camera_frame, slot,
            vegetables_succeeded, slot_attempts, stroke, seen_peeled_at_contact,
            true_peeled_at_contact, anchor,
        } drop { individual_attempts } into ExecStateV5)
        .into()
    }
}

/// `ExecState` of versions 4 and 5 (no spill seen).
#[derive(Debug, Serialize, Deserialize)]
struct ExecStateV5 {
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
    slot: Slot,
    vegetables_succeeded: u32,
    slot_attempts: u32,
    stroke: StrokeStats,
    seen_peeled_at_contact: Option<f64>,
    true_peeled_at_contact: Option<f64>,
    anchor: Option<AnchorEstimate>,
}

impl From<ExecStateV5> for lfd_core::state::ExecState {
    fn from(e: ExecStateV5) -> Self {
        lfd_core::carry!(e => ExecStateV5 {
            attempt, attempts_started, skills_started, skill, skill_ticks, last_command,
            camera_frames, next_step, failure, retracted, skill_camera_frame, slot,
            vegetables_succeeded, slot_attempts, stroke, seen_peeled_at_contact,
            true_peeled_at_contact, anchor,
        } into lfd_core::state::ExecState {
            seen_spilled_m3: 0.0, seen_spilled_at_attempt_m3: 0.0, seen_fill_at_attempt_m3: None,
            true_fill_at_attempt_m3: None, true_spilled_at_attempt_m3: 0.0,
        })
    }
}

/// The State of versions 1–6 (no coach), its objects and exec parts of the version's layouts.
#[derive(Debug, Serialize, Deserialize)]
struct StateV4<E, O = ObjectStateV4> {
    last_seq: Option<u64>,
    sim_time_ns: u64,
    phase: Phase,
    seed: u64,
    rng: RngPositions,
    demo: DemoState,
    inference: InferenceState,
    robot: RobotState,
    objects: Vec<O>,
    exec: E,
    learner: LearnerState,
    finished: Option<RunFinished>,
}

impl<E: Into<lfd_core::state::ExecState>, O: Into<ObjectState>> From<StateV4<E, O>>
    for lfd_core::State
{
    fn from(s: StateV4<E, O>) -> Self {
        lfd_core::carry!(s => StateV4 {
            last_seq, sim_time_ns, phase, seed, rng, demo, inference, robot, learner, finished,
        } map {
            objects: objects.into_iter().map(Into::into).collect(),
            exec: exec.into(),
        } into lfd_core::State { coach: Default::default() })
    }
}

#[derive(Debug, Serialize, Deserialize)]
struct SnapshotV3 {
    after_seq: u64,
    sim_time_ns: u64,
    state: StateV4<ExecStateV3>,
}

#[derive(Debug, Serialize, Deserialize)]
struct SnapshotV4<O = ObjectStateV4, E = ExecStateV5> {
    after_seq: u64,
    sim_time_ns: u64,
    demo_frames: u32,
    state: StateV4<E, O>,
}

/// A snapshot of versions 1–3.
pub(crate) fn snapshot_v1_3(bytes: &[u8]) -> Result<Snapshot, String> {
    let s: SnapshotV3 = decode_payload(bytes).map_err(|e| e.to_string())?;
    Ok(Snapshot {
        after_seq: s.after_seq,
        sim_time_ns: s.sim_time_ns,
        state: s.state.into(),
    })
}

/// A snapshot of version 4 and how many demonstration frames it is missing.
pub(crate) fn snapshot_v4(bytes: &[u8]) -> Result<(Snapshot, u32), String> {
    let s: SnapshotV4 = decode_payload(bytes).map_err(|e| e.to_string())?;
    frameless(4, s)
}

/// A snapshot of version 5 and how many demonstration frames it is missing.
pub(crate) fn snapshot_v5(bytes: &[u8]) -> Result<(Snapshot, u32), String> {
    let s: SnapshotV4<ObjectStateV5> = decode_payload(bytes).map_err(|e| e.to_string())?;
    frameless(5, s)
}

/// A snapshot of version 6 (today's objects and exec, no coach) and how many demonstration
/// frames it is missing.
pub(crate) fn snapshot_v6(bytes: &[u8]) -> Result<(Snapshot, u32), String> {
    let s: SnapshotV4<ObjectState, lfd_core::state::ExecState> =
        decode_payload(bytes).map_err(|e| e.to_string())?;
    frameless(6, s)
}

/// A version-4, -5 or -6 snapshot, which holds no frames, and how many it is missing.
fn frameless<O: Into<ObjectState>, E: Into<lfd_core::state::ExecState>>(
    version: u32,
    s: SnapshotV4<O, E>,
) -> Result<(Snapshot, u32), String> {
    if !s.state.demo.frames.is_empty() {
        return Err(format!(
            "a version-{version} snapshot holding {} demonstration frames (they belong to the \
             events)",
            s.state.demo.frames.len()
        ));
    }
    let snap = Snapshot {
        after_seq: s.after_seq,
        sim_time_ns: s.sim_time_ns,
        state: s.state.into(),
    };
    Ok((snap, s.demo_frames))
}

/// `o` in the version-5 layout.
#[cfg(test)]
fn object_v5(o: ObjectState) -> ObjectStateV5 {
    lfd_core::carry!(o => ObjectState {
        class, position_m, yaw_rad, present, attached_to_hand, individual, seen_state,
        seen_peeled_fraction, seen_centroid_m, seen_yaw_rad,
    } drop {
        contents, spilled_m3, dip_depth_m, seen_fill_m3, demo_fill_start_m3, demo_fill_m3,
    } into ObjectStateV5)
}

/// `o` in the layout of versions 1–4.
#[cfg(test)]
fn object_v4(o: ObjectState) -> ObjectStateV4 {
    lfd_core::carry!(object_v5(o) => ObjectStateV5 {
        class, position_m, yaw_rad, present, attached_to_hand, individual, seen_state,
        seen_peeled_fraction, seen_centroid_m,
    } drop { seen_yaw_rad } into ObjectStateV4)
}

/// `e` in the layout of versions 4 and 5.
#[cfg(test)]
fn exec_v5(e: lfd_core::state::ExecState) -> ExecStateV5 {
    lfd_core::carry!(e => lfd_core::state::ExecState {
        attempt, attempts_started, skills_started, skill, skill_ticks, last_command,
        camera_frames, next_step, failure, retracted, skill_camera_frame, slot,
        vegetables_succeeded, slot_attempts, stroke, seen_peeled_at_contact,
        true_peeled_at_contact, anchor,
    } drop {
        seen_spilled_m3, seen_spilled_at_attempt_m3, seen_fill_at_attempt_m3,
        true_fill_at_attempt_m3, true_spilled_at_attempt_m3,
    } into ExecStateV5)
}

#[cfg(test)]
fn old_state<E, O>(
    state: &lfd_core::State,
    exec: E,
    object: fn(ObjectState) -> O,
) -> StateV4<E, O> {
    lfd_core::carry!(state.clone() => lfd_core::State {
        last_seq, sim_time_ns, phase, seed, rng, demo, inference, robot, learner, finished,
    } map {
        objects: objects.into_iter().map(object).collect(),
    } drop { exec, coach } into StateV4 { exec: exec })
}

/// `state` as a version-5 reader gives it back: no contents held, spilled or seen.
#[cfg(test)]
pub(crate) fn without_contents(state: &lfd_core::State) -> lfd_core::State {
    let mut s = state.clone();
    for o in &mut s.objects {
        (o.contents, o.spilled_m3, o.dip_depth_m) = (None, 0.0, 0.0);
        (o.seen_fill_m3, o.demo_fill_start_m3, o.demo_fill_m3) = (None, None, None);
    }
    (s.exec.seen_spilled_m3, s.exec.seen_spilled_at_attempt_m3) = (0.0, 0.0);
    (
        s.exec.seen_fill_at_attempt_m3,
        s.exec.true_fill_at_attempt_m3,
    ) = (None, None);
    s.exec.true_spilled_at_attempt_m3 = 0.0;
    s
}

/// `state` as a version-1–4 reader gives it back: no heading seen, no contents.
#[cfg(test)]
pub(crate) fn without_headings(state: &lfd_core::State) -> lfd_core::State {
    let mut s = without_contents(state);
    s.objects.iter_mut().for_each(|o| o.seen_yaw_rad = None);
    s
}

/// What versions 1–3 wrote for `state` (its `individual_attempts` 7, never read).
#[cfg(test)]
pub(crate) fn encode_v3(after_seq: u64, sim_time_ns: u64, state: &lfd_core::State) -> Vec<u8> {
    let exec = lfd_core::carry!(exec_v5(state.exec.clone()) => ExecStateV5 {
        attempt, attempts_started, skills_started, skill, skill_ticks, last_command,
        camera_frames, next_step, failure, retracted, skill_camera_frame, slot,
        vegetables_succeeded, slot_attempts, stroke, seen_peeled_at_contact,
        true_peeled_at_contact, anchor,
    } into ExecStateV3 { individual_attempts: 7 });
    lfd_core::codec::encode(&SnapshotV3 {
        after_seq,
        sim_time_ns,
        state: old_state(state, exec, object_v4),
    })
}

/// A frameless snapshot (versions 4–6) of `state` in the old layout `st`.
#[cfg(test)]
fn encode_frameless<E: Serialize, O: Serialize>(
    after_seq: u64,
    sim_time_ns: u64,
    state: &lfd_core::State,
    mut st: StateV4<E, O>,
) -> Vec<u8> {
    st.demo.frames.clear();
    lfd_core::codec::encode(&SnapshotV4 {
        after_seq,
        sim_time_ns,
        demo_frames: state.demo.frames.len() as u32,
        state: st,
    })
}

/// What version 4 wrote for `state`: no frames, no headings.
#[cfg(test)]
pub(crate) fn encode_v4(after_seq: u64, sim_time_ns: u64, state: &lfd_core::State) -> Vec<u8> {
    let st = old_state(state, exec_v5(state.exec.clone()), object_v4);
    encode_frameless(after_seq, sim_time_ns, state, st)
}

/// What version 5 wrote for `state`: no frames, no contents.
#[cfg(test)]
pub(crate) fn encode_v5(after_seq: u64, sim_time_ns: u64, state: &lfd_core::State) -> Vec<u8> {
    let st = old_state(state, exec_v5(state.exec.clone()), object_v5);
    encode_frameless(after_seq, sim_time_ns, state, st)
}

/// What version 6 wrote for `state`: no frames, no coach.
#[cfg(test)]
pub(crate) fn encode_v6(after_seq: u64, sim_time_ns: u64, state: &lfd_core::State) -> Vec<u8> {
    let st = old_state(state, state.exec.clone(), |o| o);
    encode_frameless(after_seq, sim_time_ns, state, st)
}

/// A `/sensor/camera` message as versions 1–4 wrote it.
#[cfg(test)]
pub(crate) fn encode_camera_v4(env: &Envelope) -> Vec<u8> {
    let Event::ScenePerceived(s) = &env.event else {
        panic!("not a camera event: {env:?}");
    };
    lfd_core::codec::encode(&CameraEnvelopeV4 {
        seq: env.seq,
        sim_time_ns: env.sim_time_ns,
        variant: camera_variant(),
        frame: s.frame,
        objects: s
            .objects
            .iter()
            .map(|o| ObjectSeenV4 {
                object: o.object,
                centroid_m: o.centroid_m,
                state: o.state.clone(),
                visible_peeled_fraction: o.visible_peeled_fraction,
            })
            .collect(),
        rng_sensor_word_pos: s.rng_sensor_word_pos,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_version_4_camera_message_reads_with_no_heading() {
        let env = Envelope {
            seq: 41,
            sim_time_ns: 9_000_000,
            event: Event::ScenePerceived(ScenePerceived {
                frame: 3,
                objects: vec![ObjectSeen {
                    object: 2,
                    centroid_m: [0.1, -0.2, 0.3],
                    state: "unpeeled".into(),
                    visible_peeled_fraction: 0.25,
                    yaw_rad: Some(0.5),
                }],
                rng_sensor_word_pos: 1234,
            }),
        };
        let old = encode_camera_v4(&env);
        let read = camera_envelope(&old).unwrap();
        let Event::ScenePerceived(s) = &read.event else {
            panic!("{read:?}");
        };
        assert_eq!(s.objects[0].yaw_rad, None);
        let mut want = env.clone();
        if let Event::ScenePerceived(w) = &mut want.event {
            w.objects[0].yaw_rad = None;
        }
        assert_eq!(read, want);
        // The current layout is longer by the heading: the old reader would refuse it.
        assert!(camera_envelope(&lfd_core::codec::encode(&env)).is_err());
    }

    #[test]
    fn another_events_bytes_are_not_taken_for_a_camera_message() {
        let env = Envelope {
            seq: 1,
            sim_time_ns: 0,
            event: Event::RunFinished(RunFinished {
                success: true,
                attempts: 1,
                vegetables: 1,
                vegetables_succeeded: 1,
                summary: String::new(),
            }),
        };
        assert!(camera_envelope(&lfd_core::codec::encode(&env)).is_err());
    }
}
