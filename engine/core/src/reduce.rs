//! The pure reducer: folds one event into the State. It asserts the log's invariants (seq
//! exactly +1, time never decreasing, indices consecutive, `q_old` equal to the table) and
//! checks every invariant BEFORE it writes, so a rejected event leaves the State untouched.
//! No physics, no RNG, no I/O, no clock, no decisions.

mod coach;
mod contents;

pub use coach::MAX_PARTIAL_SAMPLES;

use crate::event::*;
use crate::scenario::Model;
use crate::state::*;

/// The largest skin grid of one individual, in cells (one byte each: 1 MiB). A log's
/// `Spawned` names its grid's size, and the fold allocates it, so a crafted log could ask for
/// 65535 × 65535 cells (4 GiB) and abort the process: the reducer rejects more than this. The
/// world's 5 mm cells give a grid of 10⁶ cells on 26 m² of skin, far beyond any produce the scene
/// validation admits (a cucumber has 840); the world refuses a class above it too.
pub const MAX_SKIN_CELLS: usize = 1 << 20;

/// The most Q-values (over every cluster's table: states × actions) and empty rows a log may
/// make the fold allocate (8 bytes each: 8 MiB). `ClustersAssigned` and every `ActionAdded`
/// grow the tables by amounts the log names, so a crafted log could otherwise ask for
/// terabytes. Real runs hold a few thousand (2 clusters × 2 states × at most a few hundred
/// actions; `learning.grid_n` holds at most 1000 forces).
pub const MAX_Q_VALUES: usize = 1 << 20;

/// The most clusters: cluster ids are `u8` in every event that names one.
pub const MAX_CLUSTERS: usize = 256;

/// A broken invariant: the event (seq and name) and what is wrong.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("event seq {seq} ({event}): {message}")]
pub struct ReduceError {
    pub seq: u64,
    pub event: &'static str,
    pub message: String,
}

/// Numbers `event` as the next of `state` (seq +1, at `sim_time_ns`) and folds it: the one
/// step of every loop that folds events as they are proposed (the live run, `lfd_sim`'s world
/// test kit, the tests) rather than read from a log (`lfd_log::fold`). Returns the envelope
/// folded; on a rejection the State is untouched.
pub fn reduce_next(
    model: &Model,
    state: &mut State,
    sim_time_ns: u64,
    event: Event,
) -> Result<Envelope, ReduceError> {
    let env = Envelope {
        seq: state.next_seq(),
        sim_time_ns,
        event,
    };
    reduce(model, state, &env)?;
    Ok(env)
}

/// Folds `env` into `state`.
// Out of line so a profile can tell it from its callers (tools/bench/profile_tick.sh); one call
// per event.
#[inline(never)]
pub fn reduce(model: &Model, state: &mut State, env: &Envelope) -> Result<(), ReduceError> {
    let fail = |message: String| ReduceError {
        seq: env.seq,
        event: env.event.name(),
        message,
    };
    check_envelope(state, env).map_err(fail)?;
    check_event(model, state, env).map_err(fail)?;
    apply(state, env);
    state.last_seq = Some(env.seq);
    state.sim_time_ns = env.sim_time_ns;
    Ok(())
}

fn check_envelope(state: &State, env: &Envelope) -> Result<(), String> {
    if env.seq != state.next_seq() {
        return Err(format!("seq must be {}, got {}", state.next_seq(), env.seq));
    }
    if env.sim_time_ns < state.sim_time_ns {
        return Err(format!(
            "sim_time_ns went back from {} to {}",
            state.sim_time_ns, env.sim_time_ns
        ));
    }
    let first = matches!(env.event, Event::RunStarted(_));
    if first != (state.phase == Phase::Start) {
        return Err(if first {
            "RunStarted may only be the first event".into()
        } else {
            "the first event must be RunStarted".into()
        });
    }
    if state.phase == Phase::Finished {
        return Err("no event may follow RunFinished".into());
    }
    Ok(())
}

fn expect(cond: bool, msg: impl FnOnce() -> String) -> Result<(), String> {
    if cond {
        Ok(())
    } else {
        Err(msg())
    }
}

/// `cond` holds, or the fixed message.
fn ensure(cond: bool, msg: &'static str) -> Result<(), String> {
    expect(cond, || msg.into())
}

/// `got` is the `expected` value of the named field.
fn expect_eq<T: PartialEq + std::fmt::Display>(
    field: &str,
    expected: T,
    got: T,
) -> Result<(), String> {
    expect(got == expected, || {
        format!("{field} must be {expected}, got {got}")
    })
}

fn expect_phase(state: &State, phases: &[Phase]) -> Result<(), String> {
    expect(phases.contains(&state.phase), || {
        format!(
            "not allowed in phase {:?} (allowed: {phases:?})",
            state.phase
        )
    })
}

fn expect_rng(name: &str, old: u128, new: u128) -> Result<(), String> {
    expect(new >= old, || {
        format!("{name} RNG word position went back from {old} to {new}")
    })
}

fn object_state(state: &State, id: u16) -> Result<&ObjectState, String> {
    state
        .objects
        .get(id as usize)
        .ok_or_else(|| format!("no object {id} (the scene has {})", state.objects.len()))
}

fn check_event(model: &Model, state: &State, env: &Envelope) -> Result<(), String> {
    match &env.event {
        Event::RunStarted(r) => {
            expect(READABLE_SCHEMA_VERSIONS.contains(&r.schema_version), || {
                format!(
                    "schema version {} but this build reads {READABLE_SCHEMA_VERSIONS:?}",
                    r.schema_version
                )
            })?;
            let digest_ok = r.model_digest == model.digest
                || (r.schema_version == 1 && r.model_digest == model.sources.digest_v1());
            ensure(digest_ok, "model digest differs from the model's sources")
        }
        Event::DemoStarted(_) => {
            expect_phase(state, &[Phase::Demo])?;
            ensure(
                state.demo.source.is_none(),
                "the demonstration already started",
            )
        }
        Event::DemoFramePerceived(f) => {
            expect_phase(state, &[Phase::Demo])?;
            ensure(state.demo.source.is_some(), "frame before DemoStarted")?;
            expect_eq("frame", state.demo.frames.len(), f.frame as usize)?;
            expect(f.frame < state.demo.frame_count, || {
                format!(
                    "frame {} past the announced {}",
                    f.frame, state.demo.frame_count
                )
            })?;
            if let Some(last) = state.demo.frames.last() {
                ensure(
                    f.frame_time_ns > last.frame_time_ns,
                    "frame time must increase",
                )?;
            }
            for d in &f.objects {
                object_state(state, d.object)?;
            }
            expect_rng("demo", state.rng.demo, f.rng_demo_word_pos)
        }
        Event::PikDetected(p) => {
            expect_phase(state, &[Phase::Inference])?;
            let next = state.inference.piks.len() as u32 + 1;
            expect_eq("PIK index", next, p.index)?;
            expect((p.frame as usize) < state.demo.frames.len(), || {
                format!("PIK frame {} not in the demonstration", p.frame)
            })?;
            if let Some(last) = state.inference.piks.last() {
                ensure(p.frame >= last.frame, "PIK frames must not go back")?;
            }
            Ok(())
        }
        Event::SegmentClassified(s) => {
            expect_phase(state, &[Phase::Inference])?;
            let next = state.inference.segments.len() as u32 + 1;
            expect_eq("segment index", next, s.index)?;
            ensure(
                s.frame_start <= s.frame_end,
                "segment ends before it starts",
            )?;
            if let Some(last) = state.inference.segments.last() {
                ensure(s.frame_start > last.frame_end, "segments must not overlap")?;
            }
            Ok(())
        }
        Event::PolicyInferred(p) => {
            expect_phase(state, &[Phase::Inference])?;
            ensure(
                state.inference.policy.is_none(),
                "the policy was already inferred",
            )?;
            ensure(!p.steps.is_empty(), "an empty policy")?;
            for step in &p.steps {
                if let Some(seg) = step.segment {
                    expect(
                        seg >= 1 && seg as usize <= state.inference.segments.len(),
                        || format!("policy names segment {seg}, which was not classified"),
                    )?;
                }
            }
            Ok(())
        }
        Event::ClustersAssigned(c) => {
            expect_phase(state, &[Phase::Execution])?;
            ensure(
                state.learner.clusters.is_none(),
                "clusters already assigned",
            )?;
            ensure(!c.centroids_log10_pa.is_empty(), "no clusters")?;
            expect(c.centroids_log10_pa.len() <= MAX_CLUSTERS, || {
                format!(
                    "{} clusters: cluster ids are u8, at most {MAX_CLUSTERS}",
                    c.centroids_log10_pa.len()
                )
            })?;
            expect(
                !c.state_labels.is_empty() && c.state_labels.len() <= u16::MAX as usize,
                || "the state space needs 1 to 65535 states".into(),
            )?;
            let rows = c.centroids_log10_pa.len() * c.state_labels.len();
            expect(rows <= MAX_Q_VALUES, || {
                format!(
                    "{} clusters × {} states = {rows} Q-table rows, more than the {MAX_Q_VALUES} \
                     Q-values a log may hold",
                    c.centroids_log10_pa.len(),
                    c.state_labels.len()
                )
            })
        }
        Event::AttemptStarted(a) => {
            expect_phase(state, &[Phase::Execution])?;
            ensure(
                state.exec.attempt.is_none(),
                "an attempt is already running",
            )?;
            let next = state.exec.attempts_started + 1;
            expect_eq("attempt", next, a.attempt)?;
            expect_eq("slot", state.exec.slot, a.slot)?;
            expect_eq("slot attempt", state.exec.slot_attempts + 1, a.slot_attempt)?;
            let labels = state
                .learner
                .clusters
                .as_ref()
                .map_or(0, |c| c.state_labels.len());
            expect((a.state as usize) < labels, || {
                format!("state {} outside the {labels} state labels", a.state)
            })?;
            let table = state
                .learner
                .tables
                .get(a.cluster as usize)
                .ok_or_else(|| format!("no table for cluster {}", a.cluster))?;
            expect((a.action as usize) < table.actions.len(), || {
                format!(
                    "action {} not in cluster {}'s set of {}",
                    a.action,
                    a.cluster,
                    table.actions.len()
                )
            })?;
            object_state(state, a.vegetable)?;
            expect_rng("explore", state.rng.explore, a.rng_explore_word_pos)
        }
        Event::SkillStarted(s) => {
            expect_phase(state, &[Phase::Execution])?;
            ensure(state.exec.skill.is_none(), "a skill is already running")?;
            let next = state.exec.skills_started + 1;
            expect_eq("skill index", next, s.skill_index)?;
            let steps = state.inference.policy.as_ref().map_or(0, |p| p.steps.len());
            expect((s.policy_step as usize) < steps, || {
                format!("policy step {} of {steps}", s.policy_step)
            })?;
            let cur = state
                .exec
                .attempt
                .as_ref()
                .ok_or("a skill outside an attempt")?;
            expect(s.attempt == cur.attempt, || {
                format!(
                    "skill of attempt {} but attempt {} runs",
                    s.attempt, cur.attempt
                )
            })?;
            ensure(
                !state.exec.retracted,
                "a skill after the attempt's closing retract",
            )?;
            expect(
                s.appended
                    || (state.exec.failure.is_none() && s.policy_step == state.exec.next_step),
                || {
                    format!(
                        "policy step must be {} (and no skill may follow a failed one), got {}",
                        state.exec.next_step, s.policy_step
                    )
                },
            )
        }
        Event::SkillCommanded(_) => {
            expect_phase(state, &[Phase::Execution])?;
            ensure(state.exec.skill.is_some(), "a command outside a skill")
        }
        Event::WorldStepped(w) => {
            expect_phase(state, &[Phase::Execution])?;
            ensure(
                w.q.iter().chain(&w.qd).all(|v| v.is_finite()),
                "non-finite joint state",
            )
        }
        Event::WrenchSampled(w) => {
            expect_phase(state, &[Phase::Execution])?;
            expect_rng("sensor", state.rng.sensor, w.rng_sensor_word_pos)
        }
        Event::ScenePerceived(s) => {
            expect_phase(state, &[Phase::Execution])?;
            expect_eq("camera frame", state.exec.camera_frames, s.frame)?;
            for o in &s.objects {
                object_state(state, o.object)?;
            }
            expect_rng("sensor", state.rng.sensor, s.rng_sensor_word_pos)
        }
        Event::ObjectChanged(c) => check_object_change(state, c),
        Event::ContentsPerceived(c) => contents::check_perceived(state, c),
        Event::SkillEnded(e) => {
            let cur = state.exec.skill.as_ref().ok_or("no skill is running")?;
            expect(cur.skill_index == e.skill_index, || {
                format!(
                    "ends skill {} but skill {} runs",
                    e.skill_index, cur.skill_index
                )
            })
        }
        Event::ActionAdded(a) => {
            expect_phase(state, &[Phase::Execution])?;
            let clusters = state
                .learner
                .clusters
                .as_ref()
                .ok_or("action before the clusters")?;
            expect(
                (a.cluster as usize) < clusters.centroids_log10_pa.len(),
                || format!("no cluster {}", a.cluster),
            )?;
            let have = state
                .learner
                .tables
                .get(a.cluster as usize)
                .map_or(0, |t| t.actions.len());
            expect_eq("action id", have, a.action as usize)?;
            let values: usize = state
                .learner
                .tables
                .iter()
                .map(|t| t.q.len() * t.actions.len())
                .sum();
            let rows = state
                .learner
                .tables
                .get(a.cluster as usize)
                .map_or(0, |t| t.q.len());
            expect(values + rows <= MAX_Q_VALUES, || {
                format!(
                    "the Q-tables would hold {} values, more than the {MAX_Q_VALUES} a log may \
                     hold",
                    values + rows
                )
            })?;
            expect(
                a.target_force_n.is_finite() && a.target_force_n > 0.0,
                || "target force must be > 0".into(),
            )
        }
        Event::AttemptEvaluated(a) => {
            let cur = state.exec.attempt.as_ref().ok_or("no attempt is running")?;
            expect(cur.attempt == a.attempt, || {
                format!(
                    "evaluates attempt {} but attempt {} runs",
                    a.attempt, cur.attempt
                )
            })?;
            ensure(
                cur.action == a.action,
                "evaluates another action than the attempt's",
            )?;
            ensure(
                cur.slot == a.slot,
                "evaluates another vegetable than the attempt's",
            )?;
            ensure(state.exec.skill.is_none(), "a skill is still running")?;
            let labels = state
                .learner
                .clusters
                .as_ref()
                .map_or(0, |c| c.state_labels.len());
            expect((a.next_state as usize) < labels, || {
                format!("s' {} outside the {labels} state labels", a.next_state)
            })
        }
        Event::QUpdated(u) => {
            let table = state
                .learner
                .tables
                .get(u.cluster as usize)
                .ok_or_else(|| format!("no table for cluster {}", u.cluster))?;
            let row = table
                .q
                .get(u.state as usize)
                .ok_or_else(|| format!("no state {} in cluster {}", u.state, u.cluster))?;
            expect(table.q.get(u.next_state as usize).is_some(), || {
                format!("no state {} in cluster {}", u.next_state, u.cluster)
            })?;
            let cur = *row
                .get(u.action as usize)
                .ok_or_else(|| format!("no action {} in cluster {}", u.action, u.cluster))?;
            expect(cur.to_bits() == u.q_old.to_bits(), || {
                format!("q_old {} but the table holds {cur}", u.q_old)
            })?;
            ensure(u.q_new.is_finite(), "q_new is not finite")
        }
        Event::RunFinished(_) => Ok(()),
        Event::AdviceGiven(a) => coach::check_advice(state, a),
    }
}

fn check_object_change(state: &State, c: &ObjectChanged) -> Result<(), String> {
    if let Some(r) = contents::check_change(state, c) {
        return r;
    }
    let obj = object_state(state, c.object)?;
    // Peeling needs intact cells; gouging also reaches flesh under an already peeled strip.
    let cells = |list: &[u32], peeled_ok: bool| -> Result<(), String> {
        let ind = obj
            .individual
            .as_ref()
            .ok_or("cells changed on an object without skin")?;
        // A cell listed twice would be counted twice (the peeled and damaged counts).
        let mut sorted = list.to_vec();
        sorted.sort_unstable();
        if let Some(w) = sorted.windows(2).find(|w| w[0] == w[1]) {
            return Err(format!("cell {} is listed twice", w[0]));
        }
        for &i in list {
            let v = ind
                .skin
                .get(i as usize)
                .ok_or_else(|| format!("cell {i} outside the skin of {}", ind.skin.len()))?;
            let ok = *v == CELL_INTACT || (peeled_ok && *v == CELL_PEELED);
            expect(ok, || {
                format!(
                    "cell {i} is {}",
                    if *v == CELL_DAMAGED {
                        "already damaged"
                    } else {
                        "not intact"
                    }
                )
            })?;
        }
        Ok(())
    };
    match &c.change {
        ObjectChange::Spawned {
            axial_cells,
            angular_cells,
            rng_sensor_word_pos,
            ..
        } => {
            // A removed vegetable's slot may take a fresh individual (a vegetable sequence).
            ensure(!obj.present, "object already on the board")?;
            ensure(*axial_cells > 0 && *angular_cells > 0, "empty skin grid")?;
            let cells = *axial_cells as usize * *angular_cells as usize;
            expect(cells <= MAX_SKIN_CELLS, || {
                format!(
                    "a skin grid of {axial_cells} × {angular_cells} = {cells} cells, more than the \
                     {MAX_SKIN_CELLS} an individual may have"
                )
            })?;
            expect_rng("sensor", state.rng.sensor, *rng_sensor_word_pos)
        }
        ObjectChange::CellsPeeled { cells: l } => cells(l, false),
        ObjectChange::CellsDamaged { cells: l } => cells(l, true),
        ObjectChange::Grasped { in_hand_m } => {
            ensure(
                in_hand_m.iter().all(|v| v.is_finite()),
                "non-finite grasp offset",
            )?;
            ensure(obj.present, "grasped an object that is not present")?;
            ensure(
                state.robot.grasped.is_none(),
                "the hand already holds an object",
            )
        }
        ObjectChange::Released { .. } => ensure(
            state.robot.grasped == Some(c.object),
            "released an object the hand does not hold",
        ),
        ObjectChange::Removed => ensure(obj.present, "object is not present"),
        ObjectChange::Dipped { .. }
        | ObjectChange::Scooped { .. }
        | ObjectChange::Poured { .. } => {
            unreachable!("contents changes are checked by reduce::contents")
        }
    }
}

/// Whether the running skill `s` is visual servoing the executor inserted before its policy
/// step (a step whose own skill is another): it does not advance the policy.
fn servo_inserted(state: &State, s: &crate::event::SkillStarted) -> bool {
    s.skill == crate::types::Skill::VisualServoing
        && state
            .inference
            .policy
            .as_ref()
            .and_then(|p| p.steps.get(s.policy_step as usize))
            .is_some_and(|st| st.skill != crate::types::Skill::VisualServoing)
}

fn apply(state: &mut State, env: &Envelope) {
    match &env.event {
        Event::RunStarted(r) => {
            state.seed = r.seed;
            state.phase = Phase::Demo;
        }
        Event::DemoStarted(d) => {
            state.demo.source = Some(d.source.clone());
            state.demo.frame_count = d.frame_count;
            state.demo.rate_hz = d.rate_hz;
            if d.frame_count == 0 {
                state.phase = Phase::Inference;
            }
        }
        Event::DemoFramePerceived(f) => {
            state.rng.demo = f.rng_demo_word_pos;
            state.demo.frames.push(DemoFrame::perceived(f));
            if state.demo.complete() {
                state.phase = Phase::Inference;
            }
        }
        Event::PikDetected(p) => state.inference.piks.push(p.clone()),
        Event::SegmentClassified(s) => state.inference.segments.push(s.clone()),
        Event::PolicyInferred(p) => {
            state.inference.policy = Some(p.clone());
            state.phase = Phase::Execution;
        }
        Event::ClustersAssigned(c) => {
            let empty = QTable {
                actions: Vec::new(),
                q: vec![Vec::new(); c.state_labels.len()],
            };
            state.learner.tables = vec![empty; c.centroids_log10_pa.len()];
            state.learner.clusters = Some(c.clone());
        }
        Event::AttemptStarted(a) => {
            state.rng.explore = a.rng_explore_word_pos;
            let exec = &mut state.exec;
            exec.attempts_started = a.attempt;
            exec.attempt = Some(a.clone());
            exec.slot_attempts = a.slot_attempt;
            exec.next_step = 0;
            exec.failure = None;
            exec.retracted = false;
            exec.stroke = StrokeStats::default();
            exec.seen_peeled_at_contact = None;
            exec.true_peeled_at_contact = None;
            exec.anchor = None;
            exec.seen_spilled_at_attempt_m3 = exec.seen_spilled_m3;
            let task = state.objects.get(a.vegetable as usize);
            exec.seen_fill_at_attempt_m3 = task.and_then(|o| o.seen_fill_m3);
            exec.true_fill_at_attempt_m3 =
                task.and_then(|o| o.contents.as_ref()).map(|k| k.volume_m3);
            exec.true_spilled_at_attempt_m3 = state.objects.iter().map(|o| o.spilled_m3).sum();
        }
        Event::SkillStarted(s) => {
            let exec = &mut state.exec;
            exec.skills_started = s.skill_index;
            exec.skill = Some(s.clone());
            exec.skill_ticks = 0;
            exec.last_command = None;
            exec.skill_camera_frame = exec.camera_frames;
            // The credit baseline: the attempt's first force skill (the camera has seen the
            // current individual by then; at the attempt's start it may not have).
            if !s.appended && s.skill.is_force_based() && exec.seen_peeled_at_contact.is_none() {
                exec.seen_peeled_at_contact = Some(s.seen_peeled_fraction);
                exec.true_peeled_at_contact = Some(s.true_peeled_fraction);
            }
        }
        Event::SkillCommanded(c) => {
            let exec = &mut state.exec;
            exec.skill_ticks += 1;
            if c.steady
                && exec
                    .skill
                    .as_ref()
                    .is_some_and(|s| s.skill == crate::types::Skill::MoveWithContact)
            {
                exec.stroke.add(
                    c.measured_normal_force_n,
                    c.sensed_contact,
                    c.sliding,
                    c.sensed_engaged,
                );
            }
            if c.anchor.is_some() {
                exec.anchor = c.anchor;
            }
            exec.last_command = Some(c.clone());
        }
        Event::WorldStepped(w) => {
            let r = &mut state.robot;
            r.ticks += 1;
            r.q = w.q;
            r.qd = w.qd;
            r.tau_applied_nm = w.tau_applied_nm;
            r.tool_in_world_m = w.tool_in_world_m;
            r.contact_force_n = w.contact_force_n;
            r.normal_force_n = w.normal_force_n;
            r.in_contact = w.in_contact;
            r.blade_engaged = w.blade_engaged;
            r.contact_object = w.contact_object;
            r.finger_rad = w.finger_rad;
            r.tactile_n = w.tactile_n;
            r.hand_velocity_m_per_s = w.hand_velocity_m_per_s;
            r.hand_angular_velocity_rad_per_s = w.hand_angular_velocity_rad_per_s;
            if let Some(id) = r.grasped {
                state.objects[id as usize].position_m = w.held_object_in_world_m;
            }
        }
        Event::WrenchSampled(w) => {
            state.rng.sensor = w.rng_sensor_word_pos;
            state.robot.wrench_force_n = w.force_n;
            state.robot.wrench_torque_nm = w.torque_nm;
        }
        Event::ScenePerceived(s) => {
            state.rng.sensor = s.rng_sensor_word_pos;
            state.exec.camera_frames += 1;
            for o in &s.objects {
                let obj = &mut state.objects[o.object as usize];
                obj.seen_state = o.state.clone();
                obj.seen_peeled_fraction = o.visible_peeled_fraction;
                obj.seen_centroid_m = Some(o.centroid_m);
                obj.seen_yaw_rad = o.yaw_rad;
            }
        }
        Event::ObjectChanged(c) => apply_object_change(state, c),
        Event::ContentsPerceived(c) => contents::apply_perceived(state, c),
        Event::SkillEnded(e) => {
            let inserted = state
                .exec
                .skill
                .as_ref()
                .is_some_and(|s| servo_inserted(state, s));
            let exec = &mut state.exec;
            if let Some(s) = exec.skill.take() {
                if s.appended {
                    exec.retracted = true;
                } else {
                    match e.outcome {
                        // A servo the executor inserted before a step leaves that step to run.
                        SkillOutcome::GoalReached if inserted => {}
                        SkillOutcome::GoalReached => exec.next_step = s.policy_step + 1,
                        SkillOutcome::Failed(r) => {
                            exec.failure.get_or_insert(r);
                        }
                    }
                }
            }
            exec.last_command = None;
        }
        Event::ActionAdded(a) => {
            let table = &mut state.learner.tables[a.cluster as usize];
            table.actions.push(a.clone());
            for row in &mut table.q {
                row.push(0.0);
            }
        }
        Event::AttemptEvaluated(a) => {
            state.learner.attempts.push(a.clone());
            let exec = &mut state.exec;
            exec.attempt = None;
            if a.vegetable_done {
                exec.slot += 1;
                exec.slot_attempts = 0;
                if a.goal_reached {
                    exec.vegetables_succeeded += 1;
                }
            }
        }
        Event::QUpdated(u) => {
            state.learner.tables[u.cluster as usize].q[u.state as usize][u.action as usize] =
                u.q_new;
            state.learner.q_updates += 1;
        }
        Event::RunFinished(f) => {
            state.finished = Some(f.clone());
            state.phase = Phase::Finished;
        }
        Event::AdviceGiven(a) => coach::apply_advice(state, a),
    }
}

fn apply_object_change(state: &mut State, c: &ObjectChanged) {
    if contents::apply_change(state, c) {
        return;
    }
    let obj = &mut state.objects[c.object as usize];
    match &c.change {
        ObjectChange::Spawned {
            class,
            position_m,
            yaw_rad,
            radius_m,
            length_m,
            engage_force_n,
            release_force_n,
            damage_force_n,
            axial_cells,
            angular_cells,
            rng_sensor_word_pos,
        } => {
            state.rng.sensor = *rng_sensor_word_pos;
            obj.class = class.clone();
            obj.position_m = *position_m;
            obj.yaw_rad = *yaw_rad;
            obj.present = true;
            obj.individual = Some(Individual {
                radius_m: *radius_m,
                length_m: *length_m,
                engage_force_n: *engage_force_n,
                release_force_n: *release_force_n,
                damage_force_n: *damage_force_n,
                axial_cells: *axial_cells,
                angular_cells: *angular_cells,
                skin: vec![CELL_INTACT; *axial_cells as usize * *angular_cells as usize],
                peeled_cells: 0,
                damaged_cells: 0,
            });
        }
        ObjectChange::CellsPeeled { cells } => {
            if let Some(ind) = obj.individual.as_mut() {
                for &i in cells {
                    ind.skin[i as usize] = CELL_PEELED;
                }
                ind.peeled_cells += cells.len() as u32;
            }
        }
        ObjectChange::CellsDamaged { cells } => {
            if let Some(ind) = obj.individual.as_mut() {
                for &i in cells {
                    if ind.skin[i as usize] == CELL_PEELED {
                        ind.peeled_cells -= 1;
                    }
                    ind.skin[i as usize] = CELL_DAMAGED;
                }
                ind.damaged_cells += cells.len() as u32;
            }
        }
        ObjectChange::Grasped { in_hand_m } => {
            obj.attached_to_hand = true;
            state.robot.grasped = Some(c.object);
            state.robot.grasp_in_hand_m = *in_hand_m;
        }
        ObjectChange::Released { position_m } => {
            obj.attached_to_hand = false;
            obj.position_m = *position_m;
            state.robot.grasped = None;
        }
        ObjectChange::Removed => {
            obj.present = false;
            obj.attached_to_hand = false;
        }
        ObjectChange::Dipped { .. }
        | ObjectChange::Scooped { .. }
        | ObjectChange::Poured { .. } => {
            unreachable!("contents changes are folded by reduce::contents")
        }
    }
}
