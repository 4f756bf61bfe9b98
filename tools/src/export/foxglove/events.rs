//! The event mapping of the Foxglove export: what each event of the log becomes, built from the
//! event and the state after it — a `/log` line for the markers (PIK, segment, policy, skill,
//! attempt, Q-update, run), joint states and plots at 1 kHz, the view (`/tf`, the contact arrow,
//! the vegetable) decimated to [`VIEW_RATE_HZ`], the scene on a change. It owns this mapping;
//! the messages' shapes are [`super::scene`]'s and [`super::channels`]'.

use foxglove::messages::{
    log, scene_entity_deletion, JointState, JointStates, SceneEntityDeletion, SceneUpdate,
};
use lfd_core::event::{
    AttemptEvaluated, ContentsCamera, ContentsPerceived, ObjectChange, ObjectChanged, QUpdated,
    ScenePerceived, SkillCommanded, SkillOutcome, WorldStepped,
};
use lfd_core::scenario::ObjectKind;
use lfd_core::state::Phase;
use lfd_core::types::{ObjectId, DOF, NS_PER_S};
use lfd_core::{Envelope, Event, State};
use serde_json::{json, Value};

use super::channels::{Topic, VIEW_RATE_HZ};
use super::convert::{ts, xyz};
use super::writer::FoxgloveWriter;
use crate::export::ExportError;
use crate::summary;

impl<W: std::io::Write + std::io::Seek> FoxgloveWriter<'_, W> {
    /// Handles one event; `state` is the state after it.
    pub(super) fn on_event(&mut self, env: &Envelope, state: &State) -> Result<(), ExportError> {
        self.last_ns = env.sim_time_ns;
        if env.seq == 0 {
            self.arm_scene(env)?;
            self.objects_scene(env, state)?;
            self.transforms(env, state)?;
        }
        if self.skeleton_shown && state.phase == Phase::Execution {
            self.hide_skeleton(env)?;
        }
        if let Some((level, text)) = self.log_line(env) {
            self.log(env, level, text)?;
        }
        match &env.event {
            Event::DemoFramePerceived(f) => {
                self.skeleton_shown = true;
                let msg = self.demonstrator(env, f);
                self.proto(Topic::SceneDemo, env, &msg)?;
            }
            Event::AttemptEvaluated(a) => self.plot_attempt(env, a)?,
            Event::QUpdated(q) => self.plot_q(env, q, state)?,
            Event::WorldStepped(w) => self.world_stepped(env, w, state)?,
            Event::WrenchSampled(w) => {
                let v = json!({
                    "sim_time_ns": env.sim_time_ns,
                    "force_n": xyz(w.force_n),
                    "torque_nm": xyz(w.torque_nm),
                });
                self.json(Topic::PlotWrench, env, &v)?;
            }
            Event::SkillCommanded(c) => self.plot_command(env, c, state)?,
            Event::ScenePerceived(s) => self.plot_peeled(env, s, state)?,
            Event::ContentsPerceived(c) if c.camera == ContentsCamera::Robot => {
                self.plot_contents(env, c, state)?
            }
            Event::ObjectChanged(c) => self.object_changed(env, c, state)?,
            _ => {}
        }
        Ok(())
    }

    /// The demonstration is over: its skeleton and detections leave the scene.
    fn hide_skeleton(&mut self, env: &Envelope) -> Result<(), ExportError> {
        self.skeleton_shown = false;
        let del = SceneUpdate {
            deletions: vec![SceneEntityDeletion {
                timestamp: ts(env.sim_time_ns),
                r#type: scene_entity_deletion::Type::All as i32,
                id: String::new(),
            }],
            entities: Vec::new(),
        };
        self.proto(Topic::SceneDemo, env, &del)
    }

    /// The `/log` line of an event, with its level (None for the events that only plot).
    fn log_line(&self, env: &Envelope) -> Option<(log::Level, String)> {
        let model = self.model;
        let info = |text: String| Some((log::Level::Info, text));
        let warn_unless = |ok: bool, text: String| {
            let level = if ok {
                log::Level::Info
            } else {
                log::Level::Warning
            };
            Some((level, text))
        };
        match &env.event {
            Event::RunStarted(r) => info(format!(
                "run started: scenario {}, seed {}, engine {}",
                r.scenario_name, r.seed, r.engine_version
            )),
            Event::DemoStarted(d) => info(format!(
                "demonstration: {} frames at {} Hz ({:?})",
                d.frame_count, d.rate_hz, d.source
            )),
            Event::PikDetected(p) => info(summary::pik_line(model, p)),
            Event::SegmentClassified(s) => info(summary::segment_line(model, s)),
            Event::PolicyInferred(p) => info(summary::policy_line(model, p)),
            Event::ClustersAssigned(c) => info(format!("stiffness clusters: {:?}", c.assignments)),
            Event::ActionAdded(a) => info(format!(
                "cluster {}: action {} added ({}, target force {:.2} N)",
                a.cluster, a.action, a.skill, a.target_force_n
            )),
            Event::AttemptStarted(a) => info(format!(
                "attempt {}: {} (attempt {} on it), cluster {}, action {} at {:.2} N ({:?})",
                a.attempt,
                self.object_name(a.vegetable),
                a.slot_attempt,
                a.cluster,
                a.action,
                a.target_force_n,
                a.choice
            )),
            Event::SkillStarted(s) => info(crate::summary::skill_line(s)),
            Event::SkillEnded(s) => {
                let (ok, outcome) = match s.outcome {
                    SkillOutcome::GoalReached => (true, "goal reached".to_string()),
                    SkillOutcome::Failed(r) => (false, format!("failed: {r}")),
                };
                warn_unless(
                    ok,
                    format!(
                        "skill {} ended after {} ticks: {outcome}",
                        s.skill_index, s.ticks
                    ),
                )
            }
            Event::AttemptEvaluated(a) => {
                warn_unless(a.goal_reached, crate::summary::attempt_line(a))
            }
            Event::QUpdated(q) => info(format!(
                "Q[cluster {}][s {}][a {}]: {:.4} → {:.4} (r {:+})",
                q.cluster, q.state, q.action, q.q_old, q.q_new, q.reward
            )),
            Event::RunFinished(r) => warn_unless(r.success, format!("run finished: {}", r.summary)),
            Event::AdviceGiven(a) => info(crate::summary::advice_line(a)),
            Event::DemoFramePerceived(_)
            | Event::WorldStepped(_)
            | Event::WrenchSampled(_)
            | Event::SkillCommanded(_)
            | Event::ScenePerceived(_)
            | Event::ContentsPerceived(_)
            | Event::ObjectChanged(_) => None,
        }
    }

    /// `/plot/contents`: the fill levels the robot's camera read and what the objects hold.
    fn plot_contents(
        &mut self,
        env: &Envelope,
        c: &ContentsPerceived,
        state: &State,
    ) -> Result<(), ExportError> {
        let ml = |v: f64| v * 1e6;
        let objects: Vec<Value> = c
            .fills
            .iter()
            .map(|f| {
                let held = state
                    .objects
                    .get(f.object as usize)
                    .and_then(|o| o.contents.as_ref());
                json!({
                    "object": f.object,
                    "name": self.object_name(f.object),
                    "seen_fill_ml": ml(f.fill_m3),
                    "fill_ml": ml(held.map_or(0.0, |k| k.volume_m3)),
                })
            })
            .collect();
        let spilled: f64 = state.objects.iter().map(|o| o.spilled_m3).sum();
        let v = json!({
            "sim_time_ns": env.sim_time_ns,
            "frame": c.frame,
            "seen_spilled_ml": ml(c.spilled_m3),
            "spilled_ml": ml(spilled),
            "objects": objects,
        });
        self.json(Topic::PlotContents, env, &v)
    }

    /// `/plot/attempt`: an evaluated attempt.
    fn plot_attempt(&mut self, env: &Envelope, a: &AttemptEvaluated) -> Result<(), ExportError> {
        let v = json!({
            "sim_time_ns": env.sim_time_ns,
            "attempt": a.attempt,
            "vegetable": a.vegetable,
            "vegetable_name": self.object_name(a.vegetable),
            "action": a.action,
            "target_force_n": a.target_force_n,
            "goal_reached": a.goal_reached,
            "goal_reached_true": a.goal_reached_true,
            "reward": a.reward,
            "reason": a.reason.map(|r| r.name()),
            "peeled_fraction_gained": a.peeled_fraction_gained,
            "mean_normal_force_n": a.mean_normal_force_n,
            "min_normal_force_n": a.min_normal_force_n,
            "max_normal_force_n": a.max_normal_force_n,
            "engaged_fraction": a.engaged_fraction,
            "contact_losses": a.contact_losses,
        });
        self.json(Topic::PlotAttempt, env, &v)
    }

    /// `/plot/q`: a Q-update, with the updated row of its table.
    fn plot_q(&mut self, env: &Envelope, q: &QUpdated, state: &State) -> Result<(), ExportError> {
        let table = state.learner.tables.get(q.cluster as usize);
        let row = table
            .and_then(|t| t.q.get(q.state as usize))
            .cloned()
            .unwrap_or_default();
        let force = table
            .and_then(|t| t.actions.get(q.action as usize))
            .map(|a| a.target_force_n);
        let v = json!({
            "sim_time_ns": env.sim_time_ns,
            "cluster": q.cluster,
            "state": q.state,
            "action": q.action,
            "target_force_n": force,
            "reward": q.reward,
            "alpha": q.alpha,
            "gamma": q.gamma,
            "q_old": q.q_old,
            "q_new": q.q_new,
            "q_row": row,
        });
        self.json(Topic::PlotQ, env, &v)
    }

    /// A world step: joint states and the contact plot at full rate; the view (`/tf`, the
    /// contact arrow, a changed vegetable) at [`VIEW_RATE_HZ`].
    fn world_stepped(
        &mut self,
        env: &Envelope,
        w: &WorldStepped,
        state: &State,
    ) -> Result<(), ExportError> {
        let t = env.sim_time_ns;
        let names = self.arm.joint_names();
        let msg = JointStates {
            timestamp: ts(t),
            joints: (0..DOF)
                .map(|i| JointState {
                    name: names[i].clone(),
                    position: Some(w.q[i]),
                    velocity: Some(w.qd[i]),
                    acceleration: None,
                    effort: Some(w.tau_applied_nm[i]),
                })
                .collect(),
        };
        self.proto(Topic::Joints, env, &msg)?;
        let v = json!({
            "sim_time_ns": t,
            "normal_force_n": w.normal_force_n,
            "contact_force_n": xyz(w.contact_force_n),
            "in_contact": w.in_contact,
            "blade_engaged": w.blade_engaged,
            "contact_object": w.contact_object,
            "tool_in_world_m": xyz(w.tool_in_world_m),
        });
        self.json(Topic::PlotContact, env, &v)?;
        if t >= self.next_view_ns {
            self.next_view_ns = t - t % (NS_PER_S / VIEW_RATE_HZ) + NS_PER_S / VIEW_RATE_HZ;
            self.transforms(env, state)?;
            self.contact_arrow(env, w)?;
            if self.vegetable_dirty {
                self.vegetable_scene(env, state)?;
            }
        }
        Ok(())
    }

    /// `/plot/command`: what the controller commanded and sensed this tick.
    fn plot_command(
        &mut self,
        env: &Envelope,
        c: &SkillCommanded,
        state: &State,
    ) -> Result<(), ExportError> {
        let skill = state.exec.skill.as_ref();
        let v = json!({
            "sim_time_ns": env.sim_time_ns,
            "attempt": skill.map(|s| s.attempt),
            "skill_index": skill.map(|s| s.skill_index),
            "skill": skill.map(|s| s.skill.name()),
            "target_force_n": skill.map(|s| s.target_force_n),
            "desired_force_n": c.desired_force_n,
            "measured_normal_force_n": c.measured_normal_force_n,
            "measured_tangential_force_n": c.measured_tangential_force_n,
            "sensed_contact": c.sensed_contact,
            "sensed_engaged": c.sensed_engaged,
            "steady": c.steady,
            "sliding": c.sliding,
        });
        self.json(Topic::PlotCommand, env, &v)
    }

    /// `/plot/peeled`: what the camera saw of each object, beside the world's truth.
    fn plot_peeled(
        &mut self,
        env: &Envelope,
        s: &ScenePerceived,
        state: &State,
    ) -> Result<(), ExportError> {
        let objects: Vec<Value> = s
            .objects
            .iter()
            .map(|o| {
                json!({
                    "object": o.object,
                    "name": self.object_name(o.object),
                    "seen_peeled_fraction": o.visible_peeled_fraction,
                    "peeled_cells_fraction": peeled_cells_fraction(state, o.object),
                    "state": o.state,
                })
            })
            .collect();
        let task = self.model.task_object;
        let v = json!({
            "sim_time_ns": env.sim_time_ns,
            "frame": s.frame,
            "task_seen_peeled_fraction": s.objects.iter().find(|o| o.object == task).map(|o| o.visible_peeled_fraction),
            "task_peeled_cells_fraction": peeled_cells_fraction(state, task),
            "objects": objects,
        });
        self.json(Topic::PlotPeeled, env, &v)
    }

    /// An object changed: skin cells mark the vegetable for the next view tick; any other
    /// change redraws the produce or the rigid objects at once.
    fn object_changed(
        &mut self,
        env: &Envelope,
        c: &ObjectChanged,
        state: &State,
    ) -> Result<(), ExportError> {
        let produce = self
            .model
            .objects
            .get(c.object as usize)
            .is_some_and(|o| o.class.kind == ObjectKind::Produce);
        match (&c.change, produce) {
            (ObjectChange::CellsPeeled { .. } | ObjectChange::CellsDamaged { .. }, _) => {
                self.vegetable_dirty = true;
                Ok(())
            }
            (_, true) => self.vegetable_scene(env, state),
            (_, false) => self.objects_scene(env, state),
        }
    }
}

/// Fraction of all skin cells of `object` that are peeled (world truth; None without skin).
fn peeled_cells_fraction(state: &State, object: ObjectId) -> Option<f64> {
    let ind = state.objects.get(object as usize)?.individual.as_ref()?;
    let n = ind.skin.len();
    (n > 0).then(|| ind.peeled_cells as f64 / n as f64)
}
