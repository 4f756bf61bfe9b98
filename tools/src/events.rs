//! `replay --events`: one readable line per event (seq, time, channel, the fields that matter,
//! with units) or one JSON object per line (JSON Lines). Pure formatting of logged events; it
//! folds nothing and computes nothing the event does not hold.

use lfd_core::event::{ContentsCamera, ObjectChange, SkillOutcome};
use lfd_core::{Envelope, Event, Model};

use crate::summary::{self, fmt_vec as v3, object_name as name, secs};

fn on(b: bool) -> &'static str {
    if b {
        "yes"
    } else {
        "no"
    }
}

/// One event on one line: `seq  t  channel  Name  fields`.
pub fn line(model: &Model, env: &Envelope) -> String {
    format!(
        "{:>7}  {:>10.6} s  {:<15} {:<19} {}",
        env.seq,
        secs(env.sim_time_ns),
        env.event.channel().topic(),
        env.event.name(),
        fields(model, &env.event)
    )
}

/// The fields of an event that a reader needs, with their units.
pub fn fields(model: &Model, event: &Event) -> String {
    match event {
        Event::RunStarted(r) => format!(
            "scenario `{}` seed {} (schema {}, engine {})",
            r.scenario_name, r.seed, r.schema_version, r.engine_version
        ),
        Event::DemoStarted(d) => format!("{} frames at {:.0} Hz", d.frame_count, d.rate_hz),
        Event::DemoFramePerceived(f) => {
            let objs: Vec<String> = f
                .objects
                .iter()
                .map(|o| format!("{} `{}`", name(model, o.object), o.state))
                .collect();
            format!(
                "frame {}, {} joints, objects: {}",
                f.frame,
                f.joints.len(),
                if objs.is_empty() {
                    "none".to_string()
                } else {
                    objs.join(", ")
                }
            )
        }
        Event::PikDetected(p) => summary::pik_line(model, p),
        Event::SegmentClassified(s) => summary::segment_line(model, s),
        Event::PolicyInferred(p) => summary::policy_line(model, p),
        Event::ClustersAssigned(c) => {
            let a: Vec<String> = c
                .assignments
                .iter()
                .map(|(n, k)| format!("{n}:{k}"))
                .collect();
            format!("{} (log10 E/Pa centroids {:?})", a.join(" "), c.centroids_log10_pa)
        }
        Event::AttemptStarted(a) => format!(
            "attempt {} on {} (vegetable {}, its attempt {}), cluster {}, action {} ({:?}), target {:.2} N",
            a.attempt,
            name(model, a.vegetable),
            a.slot + 1,
            a.slot_attempt,
            a.cluster,
            a.action,
            a.choice,
            a.target_force_n
        ),
        Event::SkillStarted(s) => summary::skill_line(s),
        Event::SkillCommanded(c) => format!(
            "F desired {:.3} N, F/T normal {:.3} N, contact sensed {}, engaged sensed {}, waypoint {}",
            c.desired_force_n,
            c.measured_normal_force_n,
            on(c.sensed_contact),
            on(c.sensed_engaged),
            c.waypoint
        ),
        Event::WorldStepped(w) => format!(
            "tool at {} m, normal force {:.3} N, contact {}, blade engaged {}",
            v3(&w.tool_in_world_m),
            w.normal_force_n,
            on(w.in_contact),
            on(w.blade_engaged)
        ),
        Event::WrenchSampled(w) => format!(
            "force {} N, torque {} N·m",
            v3(&w.force_n),
            v3(&w.torque_nm)
        ),
        Event::ScenePerceived(s) => {
            let objs: Vec<String> = s
                .objects
                .iter()
                .map(|o| {
                    format!(
                        "{} `{}` {:.1}% peeled",
                        name(model, o.object),
                        o.state,
                        100.0 * o.visible_peeled_fraction
                    )
                })
                .collect();
            format!("camera frame {}: {}", s.frame, objs.join(", "))
        }
        Event::ObjectChanged(o) => format!("{}: {}", name(model, o.object), change(&o.change)),
        Event::SkillEnded(s) => format!(
            "skill {}: {} after {} ticks ({:.3} s)",
            s.skill_index,
            match s.outcome {
                SkillOutcome::GoalReached => "goal reached".to_string(),
                SkillOutcome::Failed(r) => format!("failed, {}", r.name()),
            },
            s.ticks,
            s.ticks as f64 / 1000.0
        ),
        Event::ActionAdded(a) => format!(
            "cluster {} action {}: {} at {:.2} N",
            a.cluster, a.action, a.skill, a.target_force_n
        ),
        Event::AttemptEvaluated(a) => summary::attempt_line(a),
        Event::QUpdated(q) => format!(
            "cluster {} Q(s {}, a {}) {:+.3} → {:+.3} (r {:+}, s' {}, α {}, γ {})",
            q.cluster, q.state, q.action, q.q_old, q.q_new, q.reward, q.next_state, q.alpha, q.gamma
        ),
        Event::RunFinished(f) => summary::finished_line(model, f),
        Event::AdviceGiven(a) => summary::advice_line(a),
        Event::ContentsPerceived(c) => {
            let fills: Vec<String> = c
                .fills
                .iter()
                .map(|f| format!("{} {}", name(model, f.object), ml(f.fill_m3)))
                .collect();
            format!(
                "{} camera{}: {}; on the table {}",
                match c.camera {
                    ContentsCamera::Demonstration => "the demonstration's",
                    ContentsCamera::Robot => "robot",
                },
                match c.camera {
                    ContentsCamera::Demonstration => String::new(),
                    ContentsCamera::Robot => format!(" frame {}", c.frame),
                },
                fills.join(", "),
                ml(c.spilled_m3)
            )
        }
    }
}

/// A volume in millilitres, as a kitchen measures it.
pub fn ml(v_m3: f64) -> String {
    format!("{:.1} ml", v_m3 * 1e6)
}

fn change(c: &ObjectChange) -> String {
    match c {
        ObjectChange::Spawned {
            class,
            position_m,
            engage_force_n,
            damage_force_n,
            ..
        } => format!(
            "spawned ({class}) at {} m, engages at {:.3} N, gouges at {:.3} N",
            v3(position_m),
            engage_force_n,
            damage_force_n
        ),
        ObjectChange::CellsPeeled { cells } => format!("{} skin cells peeled", cells.len()),
        ObjectChange::CellsDamaged { cells } => format!("{} cells gouged", cells.len()),
        ObjectChange::Grasped { in_hand_m } => {
            format!("grasped, at {} m in the hand", v3(in_hand_m))
        }
        ObjectChange::Released { position_m } => format!("released at {} m", v3(position_m)),
        ObjectChange::Removed => "removed".to_string(),
        ObjectChange::Dipped { depth_m } => {
            format!("bowl {:.1} mm below the material's surface", depth_m * 1e3)
        }
        ObjectChange::Scooped { from, volume_m3 } => {
            format!("scooped {} out of object {from}", ml(*volume_m3))
        }
        ObjectChange::Poured { into, volume_m3 } => match into {
            Some(i) => format!("poured {} into object {i}", ml(*volume_m3)),
            None => format!("spilled {} onto the table", ml(*volume_m3)),
        },
    }
}

/// One event as a JSON object (a line of `replay --events --json`): the envelope's fields, the
/// channel, the event's name and its serde fields.
pub fn json(env: &Envelope) -> serde_json::Value {
    let body = serde_json::to_value(&env.event)
        .ok()
        .and_then(|v| v.get(env.event.name()).cloned())
        .unwrap_or(serde_json::Value::Null);
    serde_json::json!({
        "seq": env.seq,
        "sim_time_ns": env.sim_time_ns,
        "channel": env.event.channel().topic(),
        "event": env.event.name(),
        "fields": body,
    })
}
