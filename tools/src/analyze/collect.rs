//! The fold behind `analyze`: every event of the log through `lfd_log::fold_all` (the same
//! reducer as the live run), collected into an [`Analysis`]. It reads the facts the events
//! carry and the reducer's state after them (the Q table after an update, the partial stroke
//! statistics of an attempt a truncated log cut off); it judges nothing itself.

use std::collections::BTreeMap;

use lfd_core::event::{ActionChoice, ObjectChange, SkillOutcome};
use lfd_core::state::StrokeStats;
use lfd_core::types::{Skill, NS_PER_S};
use lfd_core::{Envelope, Event, Model, State};
use lfd_log::{LogError, LogReader};

use super::{
    ActionInfo, Analysis, AttemptRow, CameraView, DemoPik, DemoTrack, ForceStats, ForceTrace,
    ProduceThresholds, QSnapshot, SensedStroke, SkillRow, StrokeTruth, TracePoint, VegetableRow,
};

/// Kinect v2 `JointType` index of `HandRight` (the hand the demonstration is perceived by).
const HAND_RIGHT: u8 = 11;

fn secs(t_ns: u64) -> f64 {
    t_ns as f64 / NS_PER_S as f64
}

fn object_name(model: &Model, id: u16) -> String {
    model
        .objects
        .get(id as usize)
        .map_or_else(|| format!("object {id}"), |o| o.name.clone())
}

fn choice_name(c: ActionChoice) -> &'static str {
    match c {
        ActionChoice::Exploit => "exploit",
        ActionChoice::ExploreNew => "explore_new",
        ActionChoice::ExploreRandom => "explore_random",
        ActionChoice::Fixed => "fixed",
        ActionChoice::Repeat => "repeat",
        ActionChoice::Coached => "coached",
    }
}

fn is_stroke(skill: Skill) -> bool {
    matches!(skill, Skill::MoveWithContact | Skill::Scoop)
}

/// The collector's cursor while folding.
struct Collector<'m> {
    model: &'m Model,
    out: Analysis,
    /// Index into `out.attempts` of the running attempt.
    current: Option<usize>,
    /// The running skill and whether it is force-based.
    skill: Option<Skill>,
    /// When the running attempt's first force-based skill started.
    contact_t0_ns: Option<u64>,
    /// The F/T normal force of the tick's `SkillCommanded` (it precedes the `WorldStepped`).
    sensed_n: f64,
    /// The evaluated attempt whose `QUpdated` comes next.
    pending_q: Option<usize>,
    /// The latest individual's thresholds and position per object.
    spawned: BTreeMap<u16, (ProduceThresholds, [f64; 3])>,
    /// The first event whose force trace runs longer than [`max_trace_ns`] allows.
    too_long: Option<(u64, u64)>,
    /// The running attempt's stroke commands, every one (the reducer folds the steady ones).
    whole_stroke: StrokeStats,
}

fn sensed_stroke(st: &StrokeStats) -> SensedStroke {
    SensedStroke {
        commands: st.ticks,
        contact_commands: st.contact_ticks,
        normal_force: ForceStats {
            mean_n: st.mean_normal_n(),
            min_n: st.min_normal_n,
            max_n: st.max_normal_n,
            std_n: st.std_normal_n(),
        },
        engaged_fraction: st.engaged_fraction(),
    }
}

/// The longest force trace a run of `model` can have, in ns: an attempt's force skills run
/// within the run's time limit, plus one skill timeout of slack. The zoom bins the trace by
/// time, so a crafted log whose times jump (the reducer only asks that they never go back)
/// would otherwise size the bins by the jump (10¹⁹ ns / 0.25 s: terabytes).
fn max_trace_ns(model: &Model) -> u64 {
    let e = &model.spec.execution;
    ((e.max_sim_time_s + e.skill_timeout_s) * NS_PER_S as f64) as u64
}

impl Collector<'_> {
    /// A contents change of the running attempt's tool, added to its row.
    fn contents_changed(&mut self, change: &ObjectChange) {
        let task = self.row().map(|r| r.vegetable.clone());
        let task_id = task.and_then(|n| {
            self.model
                .objects
                .iter()
                .position(|o| o.name == n)
                .map(|i| i as u16)
        });
        let Some(r) = self.row() else { return };
        let k = r.contents.get_or_insert_with(Default::default);
        match *change {
            ObjectChange::Dipped { depth_m } => k.deepest_dip_m = k.deepest_dip_m.max(depth_m),
            ObjectChange::Scooped { volume_m3, .. } => k.scooped_m3 += volume_m3,
            ObjectChange::Poured { into, volume_m3 } => match into {
                Some(i) if Some(i) == task_id => k.into_task_m3 += volume_m3,
                Some(_) => k.into_other_m3 += volume_m3,
                None => k.spilled_m3 += volume_m3,
            },
            _ => {}
        }
    }

    fn row(&mut self) -> Option<&mut AttemptRow> {
        self.current.and_then(|i| self.out.attempts.get_mut(i))
    }

    fn trace(&mut self) -> Option<&mut ForceTrace> {
        let n = self.row()?.attempt;
        self.out.traces.iter_mut().rev().find(|t| t.attempt == n)
    }

    fn event(&mut self, env: &Envelope, state: &State) {
        let t_ns = env.sim_time_ns;
        match &env.event {
            Event::DemoFramePerceived(f) => {
                let t = secs(f.frame_time_ns);
                if let Some(j) = f.joints.iter().find(|j| j.joint == HAND_RIGHT) {
                    self.out.demo.hand.push((t, j.position_m));
                }
                for o in &f.objects {
                    let name = object_name(self.model, o.object);
                    if !self.out.demo.objects.iter().any(|(n, _)| *n == name) {
                        self.out.demo.objects.push((name, o.centroid_m));
                    }
                }
            }
            Event::PikDetected(p) => {
                let objs: Vec<String> = p
                    .objects
                    .iter()
                    .map(|o| object_name(self.model, *o))
                    .collect();
                self.out.demo.piks.push(DemoPik {
                    index: p.index,
                    t_s: secs(p.frame_time_ns),
                    hand_m: p.hand_m,
                    label: format!(
                        "PIK {} {} {}→{}",
                        p.index,
                        p.feature,
                        objs.join("–"),
                        u8::from(p.new_value)
                    ),
                });
            }
            Event::PolicyInferred(p) => {
                self.out.policy = p
                    .steps
                    .iter()
                    .map(|s| {
                        let obj = s
                            .object
                            .map_or("-".to_string(), |o| object_name(self.model, o));
                        let mark = if s.transition { "*" } else { "" };
                        format!("{}({obj}){mark}", s.skill)
                    })
                    .collect();
            }
            Event::ClustersAssigned(c) => self.out.state_labels = c.state_labels.clone(),
            Event::ActionAdded(a) => self.out.actions.push(ActionInfo {
                cluster: a.cluster,
                skill: a.skill.name().to_string(),
                action: a.action,
                target_force_n: a.target_force_n,
                first_used_in_attempt: None,
            }),
            Event::AttemptStarted(a) => {
                let (class, position) = match self.model.objects.get(a.vegetable as usize) {
                    Some(o) => (o.class_name.clone(), o.position_m),
                    None => (String::new(), [0.0; 3]),
                };
                let spawned = self.spawned.get(&a.vegetable).copied();
                let position = spawned.map_or(
                    state
                        .objects
                        .get(a.vegetable as usize)
                        .map_or(position, |o| o.position_m),
                    |(_, p)| p,
                );
                self.out.attempts.push(AttemptRow {
                    attempt: a.attempt,
                    vegetable: object_name(self.model, a.vegetable),
                    class,
                    slot: a.slot,
                    slot_attempt: a.slot_attempt,
                    cluster: a.cluster,
                    action: a.action,
                    choice: choice_name(a.choice).to_string(),
                    target_force_n: a.target_force_n,
                    start_s: secs(t_ns),
                    end_s: None,
                    outcome: "incomplete".to_string(),
                    reason: None,
                    reward: None,
                    q_before: None,
                    q_after: None,
                    peeled_fraction_gained: None,
                    normal_force: ForceStats::default(),
                    contact_fraction: 0.0,
                    engaged_fraction: 0.0,
                    contact_losses: 0,
                    stroke_ticks: 0,
                    damage_seen: None,
                    damaged_true: None,
                    goal_reached_true: None,
                    whole_stroke: SensedStroke::default(),
                    truth: StrokeTruth::default(),
                    produce: spawned.map(|(t, _)| t),
                    cells_peeled: 0,
                    cells_damaged: 0,
                    skills: Vec::new(),
                    camera: CameraView::default(),
                    contents: None,
                    advice: None,
                });
                self.current = Some(self.out.attempts.len() - 1);
                self.contact_t0_ns = None;
                self.whole_stroke = StrokeStats::default();
                self.out.traces.push(ForceTrace {
                    attempt: a.attempt,
                    slot: a.slot,
                    vegetable_m: position,
                    points: Vec::new(),
                });
            }
            Event::SkillStarted(s) => {
                self.skill = Some(s.skill);
                if s.skill.is_force_based() && self.contact_t0_ns.is_none() {
                    self.contact_t0_ns = Some(t_ns);
                }
                let object = s.object.map(|o| object_name(self.model, o));
                if let Some(row) = self.row() {
                    row.skills.push(SkillRow {
                        skill_index: s.skill_index,
                        skill: s.skill.name().to_string(),
                        object,
                        policy_step: s.policy_step,
                        appended: s.appended,
                        target_force_n: s.target_force_n,
                        start_s: secs(t_ns),
                        end_s: None,
                        ticks: None,
                        outcome: "running".to_string(),
                    });
                }
            }
            Event::SkillCommanded(c) => {
                self.sensed_n = c.measured_normal_force_n;
                if self.skill.is_some_and(is_stroke) {
                    self.whole_stroke.add(
                        c.measured_normal_force_n,
                        c.sensed_contact,
                        c.sliding,
                        c.sensed_engaged,
                    );
                    let whole = sensed_stroke(&self.whole_stroke);
                    if let Some(row) = self.row() {
                        row.whole_stroke = whole;
                    }
                }
            }
            Event::WorldStepped(w) => {
                let (Some(skill), Some(t0)) = (self.skill, self.contact_t0_ns) else {
                    return;
                };
                if !skill.is_force_based() {
                    return;
                }
                let sensed = self.sensed_n;
                let span_ns = t_ns.saturating_sub(t0);
                if span_ns > max_trace_ns(self.model) {
                    self.too_long.get_or_insert((env.seq, span_ns));
                    return;
                }
                if let Some(tr) = self.trace() {
                    tr.points.push(TracePoint {
                        t_s: secs(t_ns.saturating_sub(t0)),
                        normal_true_n: w.normal_force_n,
                        normal_sensed_n: sensed,
                        tool_m: w.tool_in_world_m,
                        stroke: is_stroke(skill),
                        in_contact: w.in_contact,
                        engaged: w.blade_engaged,
                    });
                }
            }
            Event::SkillEnded(e) => {
                self.skill = None;
                if let Some(row) = self.row() {
                    if let Some(s) = row
                        .skills
                        .iter_mut()
                        .rev()
                        .find(|s| s.skill_index == e.skill_index)
                    {
                        s.end_s = Some(secs(t_ns));
                        s.ticks = Some(e.ticks);
                        s.outcome = match e.outcome {
                            SkillOutcome::GoalReached => "goal_reached".to_string(),
                            SkillOutcome::Failed(r) => r.name().to_string(),
                        };
                    }
                }
            }
            Event::ScenePerceived(p) => {
                let model = self.model;
                let Some(row) = self.row() else {
                    return;
                };
                let veg = &row.vegetable;
                let seen = p.objects.iter().find(|o| {
                    model
                        .objects
                        .get(o.object as usize)
                        .is_some_and(|m| m.name == *veg)
                });
                let cam = &mut row.camera;
                cam.frames += 1;
                cam.first_frame.get_or_insert(p.frame);
                cam.last_frame = Some(p.frame);
                if let Some(o) = seen {
                    if cam.state_first.is_none() {
                        cam.state_first = Some(o.state.clone());
                        cam.visible_peeled_first = Some(o.visible_peeled_fraction);
                    } else if cam.state_last.as_deref() != Some(o.state.as_str()) {
                        cam.state_changes
                            .push((p.frame, secs(t_ns), o.state.clone()));
                    }
                    cam.state_last = Some(o.state.clone());
                    cam.visible_peeled_last = Some(o.visible_peeled_fraction);
                }
            }
            Event::ObjectChanged(c) => match &c.change {
                ObjectChange::Spawned {
                    position_m,
                    engage_force_n,
                    release_force_n,
                    damage_force_n,
                    ..
                } => {
                    let th = ProduceThresholds {
                        engage_force_n: *engage_force_n,
                        release_force_n: *release_force_n,
                        damage_force_n: *damage_force_n,
                    };
                    self.spawned.insert(c.object, (th, *position_m));
                    let name = object_name(self.model, c.object);
                    let pos = *position_m;
                    let matches = self.row().is_some_and(|r| r.vegetable == name);
                    if matches {
                        if let Some(r) = self.row() {
                            r.produce = Some(th);
                        }
                        if let Some(tr) = self.trace() {
                            tr.vegetable_m = pos;
                        }
                    }
                }
                ObjectChange::Dipped { .. }
                | ObjectChange::Scooped { .. }
                | ObjectChange::Poured { .. } => self.contents_changed(&c.change),
                ObjectChange::CellsPeeled { cells } | ObjectChange::CellsDamaged { cells } => {
                    let peeled = matches!(c.change, ObjectChange::CellsPeeled { .. });
                    let name = object_name(self.model, c.object);
                    if let Some(r) = self.row().filter(|r| r.vegetable == name) {
                        let n = cells.len() as u32;
                        if peeled {
                            r.cells_peeled += n;
                        } else {
                            r.cells_damaged += n;
                        }
                    }
                }
                _ => {}
            },
            Event::AdviceGiven(g) if g.advice != lfd_core::event::Advice::Nothing => {
                if let Some(row) = self
                    .out
                    .attempts
                    .iter_mut()
                    .find(|r| r.attempt == g.attempt)
                {
                    row.advice = Some(crate::summary::advice_line(g));
                }
            }
            Event::AttemptEvaluated(a) => {
                let idx = self.current.take();
                self.skill = None;
                let Some(row) = idx.and_then(|i| self.out.attempts.get_mut(i)) else {
                    return;
                };
                row.end_s = Some(secs(t_ns));
                if let Some(k) = row.contents.as_mut() {
                    let task = state.objects.get(a.vegetable as usize);
                    k.seen_gain_m3 = task
                        .and_then(|o| o.seen_fill_m3)
                        .map(|f| f - state.exec.seen_fill_at_attempt_m3.unwrap_or(0.0));
                    k.demonstrated_m3 =
                        task.and_then(|o| Some(o.demo_fill_m3? - o.demo_fill_start_m3?));
                }
                row.outcome = if a.goal_reached { "success" } else { "failed" }.to_string();
                row.reason = a.reason.map(|r| r.name().to_string());
                row.reward = Some(a.reward);
                row.peeled_fraction_gained = Some(a.peeled_fraction_gained);
                row.normal_force = ForceStats {
                    mean_n: a.mean_normal_force_n,
                    min_n: a.min_normal_force_n,
                    max_n: a.max_normal_force_n,
                    std_n: a.std_normal_force_n,
                };
                row.contact_fraction = a.contact_fraction;
                row.engaged_fraction = a.engaged_fraction;
                row.contact_losses = a.contact_losses;
                row.stroke_ticks = a.stroke_ticks;
                row.damage_seen = Some(a.damage_seen);
                row.damaged_true = Some(a.damaged_true);
                row.goal_reached_true = Some(a.goal_reached_true);
                self.pending_q = idx;
            }
            Event::QUpdated(q) => {
                let Some(i) = self.pending_q.take() else {
                    return;
                };
                let Some(row) = self.out.attempts.get_mut(i) else {
                    return;
                };
                if row.cluster == q.cluster && row.action == q.action {
                    row.q_before = Some(q.q_old);
                    row.q_after = Some(q.q_new);
                }
                let values = state
                    .learner
                    .tables
                    .get(q.cluster as usize)
                    .and_then(|t| t.q.get(q.state as usize))
                    .cloned()
                    .unwrap_or_default();
                let label = self
                    .out
                    .state_labels
                    .get(q.state as usize)
                    .cloned()
                    .unwrap_or_else(|| format!("s{}", q.state));
                self.out.q_history.push(QSnapshot {
                    attempt: row.attempt,
                    cluster: q.cluster,
                    state: label,
                    q: values,
                });
            }
            Event::RunFinished(_) => self.out.finished = true,
            _ => {}
        }
    }

    /// After the last event: the partial statistics of a cut-off attempt, the stroke truth,
    /// the per-vegetable summary.
    fn finish(mut self, state: &State) -> Analysis {
        if let Some(row) = self.current.and_then(|i| self.out.attempts.get_mut(i)) {
            let st = &state.exec.stroke;
            row.normal_force = ForceStats {
                mean_n: st.mean_normal_n(),
                min_n: st.min_normal_n,
                max_n: st.max_normal_n,
                std_n: st.std_normal_n(),
            };
            row.contact_fraction = if st.ticks == 0 {
                0.0
            } else {
                st.contact_ticks as f64 / st.ticks as f64
            };
            row.engaged_fraction = st.engaged_fraction();
            row.contact_losses = st.contact_losses;
            row.stroke_ticks = st.ticks;
        }
        for row in &mut self.out.attempts {
            if let Some(tr) = self.out.traces.iter().find(|t| t.attempt == row.attempt) {
                row.truth = stroke_truth(tr, row.produce.as_ref());
            }
        }
        for a in &mut self.out.actions {
            a.first_used_in_attempt = self
                .out
                .attempts
                .iter()
                .find(|r| r.cluster == a.cluster && r.action == a.action)
                .map(|r| r.attempt);
        }
        self.out.vegetables = vegetables(&self.out.attempts);
        self.out.last_time_s = secs(state.sim_time_ns);
        self.out
    }
}

/// The world's truth of the stroke ticks of a trace.
fn stroke_truth(tr: &ForceTrace, produce: Option<&ProduceThresholds>) -> StrokeTruth {
    let mut t = StrokeTruth::default();
    let (mut sum, mut sum_sq) = (0.0, 0.0);
    for p in tr.points.iter().filter(|p| p.stroke) {
        t.ticks += 1;
        if !p.in_contact {
            continue;
        }
        let f = p.normal_true_n;
        if t.contact_ticks == 0 {
            t.normal_force.min_n = f;
            t.normal_force.max_n = f;
        }
        t.normal_force.min_n = t.normal_force.min_n.min(f);
        t.normal_force.max_n = t.normal_force.max_n.max(f);
        t.contact_ticks += 1;
        sum += f;
        sum_sq += f * f;
        if p.engaged {
            t.engaged_ticks += 1;
        }
        if produce.is_some_and(|th| f > th.damage_force_n) {
            t.ticks_above_damage += 1;
        }
    }
    if t.contact_ticks > 0 {
        let n = t.contact_ticks as f64;
        t.normal_force.mean_n = sum / n;
        t.normal_force.std_n = (sum_sq / n - t.normal_force.mean_n * t.normal_force.mean_n)
            .max(0.0)
            .sqrt();
    }
    t
}

/// Per vegetable of the sequence: evaluated attempts, attempts to the first success, failures
/// by reason.
fn vegetables(rows: &[AttemptRow]) -> Vec<VegetableRow> {
    let mut out: Vec<VegetableRow> = Vec::new();
    for r in rows {
        let i = match out.iter().position(|v| v.slot == r.slot) {
            Some(i) => i,
            None => {
                out.push(VegetableRow {
                    slot: r.slot,
                    vegetable: r.vegetable.clone(),
                    class: r.class.clone(),
                    cluster: r.cluster,
                    attempts: 0,
                    attempts_to_first_success: None,
                    first_success_attempt: None,
                    failures_by_reason: Vec::new(),
                });
                out.len() - 1
            }
        };
        let v = &mut out[i];
        if r.outcome == "incomplete" {
            continue;
        }
        v.attempts += 1;
        if r.outcome == "success" && v.first_success_attempt.is_none() {
            v.first_success_attempt = Some(r.attempt);
            v.attempts_to_first_success = Some(v.attempts);
        }
        if let Some(reason) = &r.reason {
            match v.failures_by_reason.iter_mut().find(|(n, _)| n == reason) {
                Some((_, k)) => *k += 1,
                None => v.failures_by_reason.push((reason.clone(), 1)),
            }
        }
    }
    for v in &mut out {
        v.failures_by_reason.sort();
    }
    out
}

/// The drawn class quantities of the scene's classes and of the materials its containers hold
/// (the world's truth beside the database).
fn world_classes(model: &Model) -> Vec<super::WorldClassRow> {
    let scene: Vec<&str> = model
        .objects
        .iter()
        .map(|o| o.class_name.as_str())
        .chain(
            model
                .objects
                .iter()
                .filter_map(|o| o.contents.as_ref().map(|c| c.material.as_str())),
        )
        .collect();
    let truth = lfd_sim::world::truth::deviations(model)
        .into_iter()
        .chain(lfd_sim::world::truth::material_deviations(model));
    truth
        .filter(|d| scene.contains(&d.class.as_str()))
        .map(|d| super::WorldClassRow {
            class: d.class,
            field: d.field.to_string(),
            database: d.database,
            world: d.world,
        })
        .collect()
}

/// Folds the whole log and collects the analysis.
pub fn collect(reader: &LogReader, model: &Model) -> Result<Analysis, LogError> {
    let toc = reader.toc();
    let method = serde_json::to_value(model.spec.learning.method)
        .ok()
        .and_then(|v| v.as_str().map(str::to_string))
        .unwrap_or_default();
    let mut c = Collector {
        model,
        out: Analysis {
            log: reader.name().to_string(),
            scenario: reader.run_meta().scenario_name.clone(),
            seed: reader.run_meta().seed,
            method,
            events: toc.events,
            last_seq: toc.last_seq,
            last_time_s: secs(toc.last_time_ns),
            truncated: reader.truncated().map(|t| t.message.clone()),
            finished: false,
            policy: Vec::new(),
            goal_state: model.spec.task.goal_state.clone(),
            object_noun: crate::summary::object_noun(model).to_string(),
            state_labels: Vec::new(),
            actions: Vec::new(),
            attempts: Vec::new(),
            vegetables: Vec::new(),
            q_history: Vec::new(),
            world_classes: world_classes(model),
            traces: Vec::new(),
            demo: DemoTrack::default(),
        },
        current: None,
        skill: None,
        contact_t0_ns: None,
        sensed_n: 0.0,
        pending_q: None,
        spawned: BTreeMap::new(),
        too_long: None,
        whole_stroke: StrokeStats::default(),
    };
    let state = lfd_log::fold_all(reader, model, |env, st| c.event(env, st))?;
    if let Some((seq, span_ns)) = c.too_long {
        return Err(LogError::Corrupt {
            file: reader.name().to_string(),
            place: lfd_log::Place::Seq(seq),
            what: format!(
                "the attempt's force trace has run {} s since its first contact skill, longer \
                 than the run's time limit allows ({} s: execution.max_sim_time_s + \
                 skill_timeout_s)",
                secs(span_ns),
                secs(max_trace_ns(model))
            ),
        });
    }
    Ok(c.finish(&state))
}
