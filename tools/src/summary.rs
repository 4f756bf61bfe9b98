//! Human-readable and JSON views of a State: what `simulate` prints at the end and what
//! `replay` prints at a marker. Pure formatting of folded facts; it computes nothing new.

use std::fmt::Write as _;

use lfd_core::event::{PikDetected, PolicyInferred, SegmentClassified};
use lfd_core::state::Phase;
use lfd_core::types::NS_PER_S;
use lfd_core::{Model, State};

/// Seconds of a nanosecond time, for printing.
pub fn secs(t_ns: u64) -> f64 {
    t_ns as f64 / NS_PER_S as f64
}

pub(crate) fn object_name(model: &Model, id: u16) -> &str {
    model
        .objects
        .get(id as usize)
        .map_or("?", |o| o.name.as_str())
}

pub(crate) fn fmt_vec(v: &[f64; 3]) -> String {
    format!("({:+.3}, {:+.3}, {:+.3})", v[0], v[1], v[2])
}

/// One line for a keypoint: the frame and its time in the demonstration (not the run time at
/// which the inference detected it, after the whole demonstration).
pub fn pik_line(model: &Model, p: &PikDetected) -> String {
    let objs: Vec<&str> = p.objects.iter().map(|o| object_name(model, *o)).collect();
    format!(
        "PIK {}  frame {} ({:.3} s into the demonstration)  {} {} → {}",
        p.index,
        p.frame,
        secs(p.frame_time_ns),
        p.feature,
        objs.join("–"),
        u8::from(p.new_value)
    )
}

/// `s` for a count other than one.
pub fn plural(n: u32) -> &'static str {
    if n == 1 {
        ""
    } else {
        "s"
    }
}

/// What the run's attempts work on: `vegetable` when the task object is produce (it has a
/// Young's modulus to cluster), `object` for a bowl, a cup or a pot.
pub fn object_noun(model: &Model) -> &'static str {
    if model
        .object(model.task_object)
        .class
        .youngs_modulus_pa
        .is_some()
    {
        "vegetable"
    } else {
        "object"
    }
}

/// A state label in backquotes, or `what` when the perception gave none (a KIT take's objects
/// have no state labels).
pub fn state_text(state: &str, what: &str) -> String {
    if state.is_empty() {
        what.to_string()
    } else {
        format!("`{state}`")
    }
}

/// The run's end in words, from the `RunFinished` fields: the verdict, how many of the
/// sequence reached the goal in how many attempts, and why the run stopped. (The event's own
/// summary string is kept in the log as it was written; this corrects its plurals, names a
/// bowl or a cup an object, and does not call a sequence whose vegetables failed "done".)
pub fn finished_line(model: &Model, f: &lfd_core::event::RunFinished) -> String {
    let verdict = match (f.success, f.attempts) {
        (true, _) => "success",
        (false, 0) => "no attempt",
        (false, _) => "no success",
    };
    let Some((counts, why)) = f
        .summary
        .split_once("; ")
        .filter(|(counts, _)| counts.contains(" vegetables reached "))
    else {
        // A run that stopped before its attempts says why in its own words.
        return format!("{verdict} — {}", f.summary);
    };
    // `{ok} of {n} vegetables reached …`: the sequence's length is only in the string.
    let n = counts
        .split_once(" of ")
        .and_then(|(_, rest)| rest.split(' ').next())
        .and_then(|n| n.parse::<u32>().ok())
        .unwrap_or(f.vegetables);
    let noun = object_noun(model);
    let why = match why {
        "every vegetable is done" if f.success => format!("every {noun} is done"),
        "every vegetable is done" => format!("no {noun} is left to try"),
        other => other.to_string(),
    };
    format!(
        "{verdict} — {} of {n} {noun}{} reached `{}` in {} attempt{}; {why}",
        f.vegetables_succeeded,
        plural(n),
        model.spec.task.goal_state,
        f.attempts,
        plural(f.attempts)
    )
}

/// One line for a segment.
pub fn segment_line(model: &Model, s: &SegmentClassified) -> String {
    let obj = s.object.map_or("-", |o| object_name(model, o));
    format!(
        "segment {}  frames {}–{}  {:<18} object {:<10} ψ={} φ={} u(Ẋ)={} u(Ẏ)={}  end state {}",
        s.index,
        s.frame_start,
        s.frame_end,
        s.skill.name(),
        obj,
        u8::from(s.psi),
        u8::from(s.phi),
        u8::from(s.u_x),
        u8::from(s.u_y),
        state_text(&s.end_state, "none (no state label perceived)")
    )
}

/// The policy in one line: `approach(cucumber) → move_to_contact(cucumber)* → …`.
pub fn policy_line(model: &Model, p: &PolicyInferred) -> String {
    let steps: Vec<String> = p
        .steps
        .iter()
        .map(|st| {
            let obj = st.object.map_or("-", |o| object_name(model, o));
            let mark = if st.transition { "*" } else { "" };
            let goal = if st.goal_state.is_empty() {
                String::new()
            } else {
                format!(" [{}]", st.goal_state)
            };
            format!("{}({obj}){mark}{goal}", st.skill.name())
        })
        .collect();
    steps.join(" → ")
}

/// The inference so far (keypoints, segments, policy).
pub fn inference(model: &Model, state: &State, out: &mut String) {
    let inf = &state.inference;
    let _ = writeln!(out, "keypoints: {}", inf.piks.len());
    for p in &inf.piks {
        let _ = writeln!(out, "  {}", pik_line(model, p));
    }
    let _ = writeln!(out, "segments: {}", inf.segments.len());
    for s in &inf.segments {
        let _ = writeln!(out, "  {}", segment_line(model, s));
    }
    match &inf.policy {
        Some(p) => {
            let _ = writeln!(out, "policy: {}", policy_line(model, p));
            let _ = writeln!(
                out,
                "  (* inserted transition; [state] the goal s* after the skill)"
            );
        }
        None => {
            let _ = writeln!(out, "policy: not inferred yet");
        }
    }
}

/// The attempts so far.
pub fn attempts(model: &Model, state: &State, out: &mut String) {
    let l = &state.learner;
    if let Some(c) = &l.clusters {
        let list: Vec<String> = c
            .assignments
            .iter()
            .map(|(n, k)| format!("{n}:{k}"))
            .collect();
        let _ = writeln!(
            out,
            "stiffness clusters (log10 E/Pa centroids {:?}): {}",
            c.centroids_log10_pa,
            list.join(" ")
        );
    }
    if l.attempts.is_empty() {
        return;
    }
    let _ = writeln!(out, "attempts: {}", l.attempts.len());
    let _ = writeln!(
        out,
        "  {:>3}  {:<10} {:>6} {:>8}  {:<7} {:<17} {:>7} {:>8} {:>8}",
        "#", "vegetable", "action", "target", "outcome", "reason", "peeled", "F mean", "reward"
    );
    for a in &l.attempts {
        let target = state
            .exec
            .attempt
            .as_ref()
            .filter(|s| s.attempt == a.attempt)
            .map(|s| s.target_force_n);
        // An attempt of a policy without a force skill has no target force.
        let learns = state
            .inference
            .policy
            .as_ref()
            .is_some_and(|p| lfd_sim::learn::learns_force(&p.steps));
        let target = target
            .or_else(|| action_force(state, a.action, a.vegetable))
            .or(Some(a.target_force_n))
            .filter(|_| learns);
        let _ = writeln!(
            out,
            "  {:>3}  {:<10} {:>6} {:>8}  {:<7} {:<17} {:>6.1}% {:>6.2} N {:>+8.1}",
            a.attempt,
            object_name(model, a.vegetable),
            a.action,
            target.map_or("-".to_string(), |f| format!("{f:.2} N")),
            if a.goal_reached { "success" } else { "failed" },
            a.reason.map_or("-", |r| r.name()),
            100.0 * a.peeled_fraction_gained,
            a.mean_normal_force_n,
            a.reward
        );
    }
    advice(state, out);
}

/// What the coach said so far (nothing for a run without a coach).
fn advice(state: &State, out: &mut String) {
    let given = &state.coach.advice;
    if given.is_empty() {
        return;
    }
    let said = given
        .iter()
        .filter(|a| !matches!(a.advice, lfd_core::event::Advice::Nothing))
        .count();
    let _ = writeln!(
        out,
        "coach: advice on {said} of {} attempts asked ({})",
        given.len(),
        given[0].source.describe()
    );
    for a in given
        .iter()
        .filter(|a| a.advice != lfd_core::event::Advice::Nothing)
    {
        let _ = writeln!(out, "  attempt {:>3}: {}", a.attempt, a.advice.describe());
    }
}

fn action_force(state: &State, action: u32, vegetable: u16) -> Option<f64> {
    let class = &state.objects.get(vegetable as usize)?.class;
    let clusters = state.learner.clusters.as_ref()?;
    let k = clusters.assignments.iter().find(|(n, _)| n == class)?.1;
    let t = state.learner.tables.get(k as usize)?;
    t.actions.get(action as usize).map(|a| a.target_force_n)
}

/// The robot now (during and after the execution).
pub fn robot(state: &State, out: &mut String) {
    let r = &state.robot;
    if state.phase == Phase::Execution || state.phase == Phase::Finished {
        let q: Vec<String> = r.q.iter().map(|v| format!("{v:+.3}")).collect();
        let _ = writeln!(out, "robot: arm q [rad] [{}]", q.join(", "));
        let _ = writeln!(
            out,
            "  tool at {} m, normal force {:.3} N, contact {}, blade engaged {}",
            fmt_vec(&r.tool_in_world_m),
            r.normal_force_n,
            r.in_contact,
            r.blade_engaged
        );
    }
}

/// The objects of the robot's world that are in the scene now.
pub fn world(model: &Model, state: &State, out: &mut String) {
    for (i, o) in state.objects.iter().enumerate() {
        if !o.present {
            continue;
        }
        let mut line = format!(
            "  {:<13} {:<13} at {} m, seen `{}`",
            object_name(model, i as u16),
            o.class,
            fmt_vec(&o.position_m),
            o.seen_state
        );
        if let Some(ind) = &o.individual {
            let cells = ind.skin.len().max(1) as f64;
            let _ = write!(
                line,
                ", skin {:.1}% peeled, {:.1}% damaged, visible peeled {:.1}%",
                100.0 * ind.peeled_cells as f64 / cells,
                100.0 * ind.damaged_cells as f64 / cells,
                100.0 * o.seen_peeled_fraction
            );
        }
        if o.contents.is_some() || o.seen_fill_m3.is_some() {
            let ml = |v: f64| format!("{:.1} ml", v * 1e6);
            let _ = write!(
                line,
                ", holds {}",
                o.contents
                    .as_ref()
                    .map_or("nothing".to_string(), |k| format!(
                        "{} of {}",
                        ml(k.volume_m3),
                        k.material
                    ))
            );
            if let Some(f) = o.seen_fill_m3 {
                let _ = write!(line, " (the camera sees {})", ml(f));
            }
        }
        if o.spilled_m3 > 0.0 {
            let _ = write!(
                line,
                ", {:.1} ml fell off it onto the table",
                o.spilled_m3 * 1e6
            );
        }
        let _ = writeln!(out, "{line}");
    }
}

/// Everything: the header line, inference, attempts, the objects in both worlds (at keypoint
/// `pik`, the demonstration as that keypoint saw it).
pub fn full(model: &Model, state: &State, pik: Option<&PikDetected>) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "scenario `{}` seed {} — phase {:?}, seq {}, t {:.3} s",
        model.spec.name,
        state.seed,
        state.phase,
        state.last_seq.map_or("-".to_string(), |s| s.to_string()),
        secs(state.sim_time_ns)
    );
    let d = &state.demo;
    if d.source.is_some() {
        let _ = writeln!(
            out,
            "demonstration: {} of {} frames at {:.0} Hz",
            d.frames.len(),
            d.frame_count,
            d.rate_hz
        );
    }
    inference(model, state, &mut out);
    attempts(model, state, &mut out);
    robot(state, &mut out);
    crate::view::demo_objects(model, state, pik, &mut out);
    crate::view::robot_objects(model, state, &mut out);
    if let Some(f) = &state.finished {
        let _ = writeln!(out, "result: {}", finished_line(model, f));
    }
    out
}

/// Why segment `s` got its skill: the decision path of the classifier, which is trained again
/// from the log's own attached examples (`skills.csv`; training is deterministic, so this is the
/// tree the run used), on the segment's features as the event records them.
pub fn segment_why(model: &Model, segments: &[SegmentClassified], s: &SegmentClassified) -> String {
    let im = match lfd_sim::infer::SkillClassifier::compile(model) {
        Ok(im) => im,
        Err(e) => {
            return format!("  why: the classifier cannot be trained from the log's examples: {e}")
        }
    };
    let prev = segments
        .iter()
        .find(|p| p.index + 1 == s.index)
        .map(|p| p.skill);
    let f = lfd_sim::infer::Features {
        psi: s.psi,
        phi: s.phi,
        u_x: s.u_x,
        u_y: s.u_y,
        prev,
        class: s.object.map(|o| model.object(o).class_name.clone()),
    };
    let x = f.encode(&im.vocab);
    let (skill, path) = im.tree.explain(&x);
    let mut out = format!(
        "  why {} (the tree learned from {} labelled segments):",
        skill.name(),
        im.examples.len()
    );
    for at in path {
        if let Some(lfd_sim::infer::tree::Node::Split { feature, value, .. }) =
            im.tree.nodes.get(at)
        {
            let name = lfd_sim::infer::tree::FEATURES[*feature as usize];
            let shown = match *feature {
                4 => lfd_core::types::Skill::ALL
                    .get((*value as usize).wrapping_sub(1))
                    .map_or("none".to_string(), |k| k.name().to_string()),
                5 => im.vocab.name(*value).to_string(),
                _ => value.to_string(),
            };
            let yes = x[*feature as usize] == *value;
            let _ = write!(
                out,
                " {name} = {shown}? {};",
                if yes { "yes" } else { "no" }
            );
        }
    }
    let _ = write!(out, " -> {}", skill.name());
    out
}

/// A coach's advice on a line (`replay --events`, the summaries, the Foxglove `/log`).
pub fn advice_line(a: &lfd_core::event::AdviceGiven) -> String {
    format!(
        "coach on attempt {} ({}): {}",
        a.attempt,
        a.source.describe(),
        a.advice.describe()
    )
}

/// One attempt's evaluation on a line (replay's marker and the Foxglove `/log`).
pub fn attempt_line(a: &lfd_core::event::AttemptEvaluated) -> String {
    format!(
        "attempt {}: {} — reason {}, reward {:+}, peeled gain {:.1}%, normal force mean {:.2} N (min {:.2}, max {:.2}), engaged {:.0}%",
        a.attempt,
        if a.goal_reached { "goal reached" } else { "goal not reached" },
        a.reason.map_or("-", |r| r.name()),
        a.reward,
        100.0 * a.peeled_fraction_gained,
        a.mean_normal_force_n,
        a.min_normal_force_n,
        a.max_normal_force_n,
        100.0 * a.engaged_fraction
    )
}

/// A skill's start on a line (replay's marker and the Foxglove `/log`).
pub fn skill_line(s: &lfd_core::event::SkillStarted) -> String {
    format!(
        "skill {}: {} (attempt {}, policy step {}), target force {:.2} N",
        s.skill_index,
        s.skill,
        s.attempt,
        s.policy_step + 1,
        s.target_force_n
    )
}
