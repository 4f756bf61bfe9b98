//! The human views of an [`Analysis`]: the attempt table with the per-vegetable summary, and
//! the zoom into one attempt (`--attempt N`). Pure formatting: every number is one the
//! analysis already holds.

use std::fmt::Write as _;

use super::{Analysis, AttemptRow, ForceStats, ForceTrace};

fn opt_f(v: Option<f64>, prec: usize) -> String {
    v.map_or("-".to_string(), |x| format!("{x:.prec$}"))
}

fn pct(x: f64) -> String {
    format!("{:.0}%", 100.0 * x)
}

fn q_text(r: &AttemptRow) -> String {
    match (r.q_before, r.q_after) {
        (Some(a), Some(b)) => format!("{a:+.3} → {b:+.3}"),
        _ => "-".to_string(),
    }
}

/// The header line: which log, which run, where it ends.
pub fn header(a: &Analysis) -> String {
    format!(
        "analyze {}: scenario `{}`, seed {}, method {}, {} events\n{}\n",
        a.log,
        a.scenario,
        a.seed,
        a.method,
        a.events,
        a.end_line()
    )
}

/// The attempt table and the per-vegetable summary.
pub fn table(a: &Analysis) -> String {
    let mut out = header(a);
    if !a.policy.is_empty() {
        let _ = writeln!(out, "policy: {}", a.policy.join(" → "));
    }
    if a.attempts.is_empty() {
        let _ = writeln!(out, "attempts: none in this log");
        return out;
    }
    let _ = writeln!(
        out,
        "attempts: {} (normal force = F/T-sensed, over the stroke's steady ticks in contact)",
        a.attempts.len()
    );
    let _ = writeln!(
        out,
        "  {:>3}  {:<10} {:>2} {:>3} {:>7}  {:>6} {:>6} {:>6}  {:>7} {:>6} {:>7}  {:<10} {:<17} {:>6}  Q before → after",
        "#",
        a.object_noun,
        "cl",
        "act",
        "target",
        "F mean",
        "F min",
        "F max",
        "engaged",
        "losses",
        "peeled",
        "outcome",
        "reason",
        "reward",
    );
    let peels = a.goal_state == PEELED;
    for r in &a.attempts {
        let (f, engaged, whole) = shown_force(r);
        let mark = if whole { "*" } else { " " };
        let _ = writeln!(
            out,
            "  {:>3}  {:<10} {:>2} {:>3} {:>7}  {:>6.3} {:>6.3} {:>6.3}{mark} {:>7} {:>6} {:>7}  {:<10} {:<17} {:>6}  {}",
            r.attempt,
            r.vegetable,
            r.cluster,
            r.action,
            target_text(r),
            f.mean_n,
            f.min_n,
            f.max_n,
            pct(engaged),
            r.contact_losses,
            r.peeled_fraction_gained
                .filter(|_| peels)
                .map_or("-".to_string(), |p| format!("{:.1}%", 100.0 * p)),
            r.outcome,
            r.reason.as_deref().unwrap_or("-"),
            r.reward.map_or("-".to_string(), |x| format!("{x:+.1}")),
            q_text(r)
        );
    }
    for r in &a.attempts {
        for note in notes(a, r) {
            let _ = writeln!(out, "  {note}");
        }
    }
    coach_lines(a, &mut out);
    camera_vs_truth(&mut out, a);
    world_vs_database(&mut out, a);
    let _ = writeln!(out, "{}s:", a.object_noun);
    for v in &a.vegetables {
        let first = match (v.attempts_to_first_success, v.first_success_attempt) {
            (Some(k), Some(n)) => format!(
                "first success after {k} attempt{} (run attempt {n})",
                if k == 1 { "" } else { "s" }
            ),
            _ => "no success".to_string(),
        };
        let fails: Vec<String> = v
            .failures_by_reason
            .iter()
            .map(|(r, k)| format!("{r} ×{k}"))
            .collect();
        // An attempt the log cuts off is counted apart, so this line and the table agree.
        let cut = a
            .attempts
            .iter()
            .find(|r| r.slot == v.slot && r.outcome == "incomplete")
            .map_or(String::new(), |r| {
                format!(
                    " and attempt {} incomplete (the log ends inside it)",
                    r.attempt
                )
            });
        let first = if cut.is_empty() || v.first_success_attempt.is_some() {
            first
        } else {
            "no success yet".to_string()
        };
        let _ = writeln!(
            out,
            "  {:>2}  {:<10} ({}, cluster {}): {} attempt{} evaluated{cut}, {}{}",
            v.slot + 1,
            v.vegetable,
            v.class,
            v.cluster,
            v.attempts,
            if v.attempts == 1 { "" } else { "s" },
            first,
            if fails.is_empty() {
                String::new()
            } else {
                format!("; failures: {}", fails.join(", "))
            }
        );
    }
    if let Some(r) = a.attempts.iter().find(|r| r.outcome == "incomplete") {
        let _ = writeln!(
            out,
            "attempt {} is incomplete: the log ends inside it (its statistics are partial)",
            r.attempt
        );
    }
    out
}

/// The F/T statistics and engaged fraction the table shows for an attempt, and whether they are
/// the whole stroke's (a stroke that ended before its steady phase, marked `*`) rather than the
/// steady phase's the evaluation read.
pub fn shown_force(r: &AttemptRow) -> (ForceStats, f64, bool) {
    if r.stroke_ended_before_steady() {
        let w = &r.whole_stroke;
        (w.normal_force, w.engaged_fraction, true)
    } else {
        (r.normal_force, r.engaged_fraction, false)
    }
}

/// `normal force mean … N (min …, max …)`.
fn force_text(f: &ForceStats) -> String {
    format!(
        "normal force mean {:.3} N (min {:.3}, max {:.3})",
        f.mean_n, f.min_n, f.max_n
    )
}

/// The goal state of a peeling task (its goal is a peeled gain, not a seen label).
pub const PEELED: &str = "peeled";

/// What a row of the table cannot say in its columns: a stroke that ended before its steady
/// phase (its F/T columns are over the whole stroke, marked `*`), an object visual servoing did
/// not find (why, and where it looked), and a success whose F/T did not read the blade engaged
/// on most of the stroke (why that is no contradiction).
pub fn notes(a: &Analysis, r: &AttemptRow) -> Vec<String> {
    let mut out = Vec::new();
    let t = &r.truth;
    if r.stroke_ended_before_steady() {
        let w = &r.whole_stroke;
        let ended = r
            .skills
            .iter()
            .rev()
            .find(|s| s.skill == "move_with_contact" || s.skill == "scoop")
            .map_or("ended".to_string(), |s| format!("ended ({})", s.outcome));
        out.push(format!(
            "* attempt {}: the stroke {ended} after {} commands, inside its force ramp and before \
             the steady phase the evaluation reads; its F/T columns are over the stroke's {} \
             commands in sensed contact (the world's truth: mean {:.3} N, max {:.3} N over {} \
             contact ticks)",
            r.attempt,
            w.commands,
            w.contact_commands,
            t.normal_force.mean_n,
            t.normal_force.max_n,
            t.contact_ticks
        ));
    }
    if let Some(note) = not_found_note(r) {
        out.push(note);
    }
    if let Some(note) = contents_note(r) {
        out.push(note);
    }
    if r.outcome == "success" && a.goal_state == PEELED && r.engaged_fraction < ENGAGED_ENOUGH {
        let world = if t.contact_ticks == 0 {
            String::new()
        } else {
            let frac = t.engaged_ticks as f64 / t.contact_ticks as f64;
            let engage = r.produce.map_or(String::new(), |p| {
                format!(" (it engages at {:.2} N)", p.engage_force_n)
            });
            let verdict = if frac >= r.engaged_fraction + 0.3 {
                "the F/T read less cutting than the world did"
            } else {
                "the blade bit where the force swung above its engagement force, and that peeled enough"
            };
            format!(
                "; the world had the blade engaged on {} of the stroke's contact ticks{engage}: {verdict}",
                pct(frac)
            )
        };
        out.push(format!(
            "attempt {} succeeded with {} engaged: success is the camera's verdict (a peeled gain \
             of {} against the {:.0}% goal); `engaged` is the wrist F/T's reading of the blade \
             cutting (the tangential force above the blade's friction by half the class's cutting \
             resistance), which only names a failure (`too_little_force`, under {:.0}%){world}",
            r.attempt,
            pct(r.engaged_fraction),
            r.peeled_fraction_gained
                .map_or("-".to_string(), |p| format!("{:.1}%", 100.0 * p)),
            100.0 * lfd_sim::world::sensors::PEELED_STATE_FRACTION,
            100.0 * ENGAGED_ENOUGH
        ));
    }
    out
}

/// Why an attempt is `object_not_found`: the visual servoing the executor inserted before a grasp
/// did not find its object in its search window.
fn not_found_note(r: &AttemptRow) -> Option<String> {
    let s = r
        .skills
        .iter()
        .find(|s| s.skill == "visual_servoing" && s.outcome == "object_not_found")?;
    let object = s.object.as_deref().unwrap_or("its object");
    Some(format!(
        "attempt {}: `object_not_found`: the camera saw `{object}` away from where the approach \
         had taken the hand (the approach goes where the demonstration left an object), so the \
         executor inserted visual servoing before the grasp; the servo looks for its object within \
         {:.2} m of where the demonstration left it, and the camera did not see `{object}` there \
         (it was moved after the demonstration, or is gone): nothing was grasped, and the rest of \
         the policy was skipped",
        r.attempt,
        lfd_sim::skills::gains::SERVO_SEARCH_RADIUS_M
    ))
}

/// Why a scoop's attempt is `too_little_scooped` or `spilled`: how deep the bowl went, what it
/// lifted, where it went, against the demonstrated amount.
fn contents_note(r: &AttemptRow) -> Option<String> {
    let k = r.contents.as_ref()?;
    let ml = |v: f64| format!("{:.1} ml", v * 1e6);
    let seen = |v: Option<f64>| v.map_or("-".to_string(), ml);
    let why = match r.reason.as_deref() {
        Some("too_little_scooped") => {
            "too little: a lighter press leaves the bowl shallower in the material (its bearing \
             grows with depth), and a bowl lifts what lies above its deepest point"
        }
        Some("spilled") => {
            "spilled: a harder press takes the bowl deeper and it comes out heaped; the heap \
             above what the bowl's tilt lets stand at the material's angle of repose slides off, \
             and what does not fall into a container lands on the table"
        }
        _ => return None,
    };
    Some(format!(
        "attempt {}: `{}`: at {:.2} N the bowl went {:.1} mm under the surface and lifted {}; \
         {} went into the cup, {} into other containers, {} onto the table (the world's truth); \
         the camera saw the cup gain {} against the demonstrated {} — {why}",
        r.attempt,
        r.reason.as_deref().unwrap_or(""),
        r.target_force_n,
        k.deepest_dip_m * 1e3,
        ml(k.scooped_m3),
        ml(k.into_task_m3),
        ml(k.into_other_m3),
        ml(k.spilled_m3),
        seen(k.seen_gain_m3),
        seen(k.demonstrated_m3),
    ))
}

/// Each advice of a coached run beside the attempt it judged and the cluster's next attempt.
fn coach_lines(a: &Analysis, out: &mut String) {
    for r in a.attempts.iter().filter(|r| r.advice.is_some()) {
        let next = a
            .attempts
            .iter()
            .find(|n| n.attempt > r.attempt && n.cluster == r.cluster)
            .map_or(String::new(), |n| {
                format!(
                    " → attempt {} at {} ({})",
                    n.attempt,
                    target_text(n),
                    n.choice
                )
            });
        let _ = writeln!(out, "  {}{next}", r.advice.as_deref().unwrap_or_default());
    }
}

/// The engaged fraction under which a stroke that missed its goal is `too_little_force`.
const ENGAGED_ENOUGH: f64 = 0.95;

/// Mean true normal force per `bin_s` bin over a trace's ticks (0 for an empty bin).
pub fn binned(tr: &ForceTrace, bin_s: f64) -> Vec<f64> {
    let Some(last) = tr.points.last() else {
        return Vec::new();
    };
    let n = (last.t_s / bin_s).floor() as usize + 1;
    let mut sum = vec![0.0; n];
    let mut count = vec![0u32; n];
    for p in &tr.points {
        let i = ((p.t_s / bin_s).floor() as usize).min(n - 1);
        sum[i] += p.normal_true_n;
        count[i] += 1;
    }
    sum.iter()
        .zip(&count)
        .map(|(s, c)| if *c == 0 { 0.0 } else { s / *c as f64 })
        .collect()
}

/// An attempt's target force, `-` for an attempt that repeats a policy without a force skill.
fn target_text(r: &AttemptRow) -> String {
    if r.choice == "repeat" {
        "-".to_string()
    } else {
        format!("{:.2} N", r.target_force_n)
    }
}

/// The time bins of the zoom's force trace line.
pub const TRACE_BIN_S: f64 = 0.25;

/// The zoom into one attempt: its skills, its force trace, what the camera saw.
pub fn attempt(a: &Analysis, r: &AttemptRow) -> String {
    let mut out = header(a);
    let _ = writeln!(
        out,
        "attempt {}: {} ({}, {} {} of the sequence, its attempt {}), cluster {}, action {} ({}), target force {}",
        r.attempt,
        r.vegetable,
        r.class,
        a.object_noun,
        r.slot + 1,
        r.slot_attempt,
        r.cluster,
        r.action,
        r.choice,
        target_text(r)
    );
    let _ = writeln!(
        out,
        "  t {:.3}–{} s; outcome {}{}; reward {}; Q {}",
        r.start_s,
        opt_f(r.end_s, 3),
        r.outcome,
        r.reason
            .as_deref()
            .map_or(String::new(), |x| format!(" ({x})")),
        r.reward.map_or("-".to_string(), |x| format!("{x:+.1}")),
        q_text(r)
    );
    if let Some(advice) = &r.advice {
        let _ = writeln!(out, "  {advice}");
    }
    let _ = writeln!(out, "skills:");
    for s in &r.skills {
        let _ = writeln!(
            out,
            "  skill {:>3}  {:<18} {:<10} F_d {:>5.2} N  t {:>8.3}–{:>8} s  {:>6} ticks  {}{}",
            s.skill_index,
            s.skill,
            s.object.as_deref().unwrap_or("-"),
            s.target_force_n,
            s.start_s,
            opt_f(s.end_s, 3),
            s.ticks.map_or("-".to_string(), |t| t.to_string()),
            s.outcome,
            if s.appended { " (appended)" } else { "" }
        );
    }
    if r.skills.iter().any(|s| s.appended) {
        let _ = writeln!(
            out,
            "  (appended: the executor's closing retract after every attempt, not a second policy \
             step: the policy's own retract leaves the surface; this one lifts the tool clear of \
             the board, takes the arm home so that every attempt starts from the same posture, \
             and waits for the camera's view of the result)"
        );
    }
    let _ = writeln!(out, "force (the stroke):");
    let _ = writeln!(
        out,
        "  F/T sensed (what the evaluation read): {} commands, {} in contact, {}, σ {:.3} N, blade engaged {} of the sliding contact ticks, {} contact losses",
        r.stroke_ticks,
        pct(r.contact_fraction),
        force_text(&r.normal_force),
        r.normal_force.std_n,
        pct(r.engaged_fraction),
        r.contact_losses
    );
    let w = &r.whole_stroke;
    let _ = writeln!(
        out,
        "  F/T sensed over the whole stroke (its force ramp included, whatever ended it): {} commands, {} in sensed contact, {}, blade engaged {} of the sliding contact commands",
        w.commands,
        w.contact_commands,
        force_text(&w.normal_force),
        pct(w.engaged_fraction)
    );
    let t = &r.truth;
    let _ = writeln!(
        out,
        "  world truth: {} ticks, {} in contact, {}, blade engaged {} of the contact ticks",
        t.ticks,
        t.contact_ticks,
        force_text(&t.normal_force),
        if t.contact_ticks == 0 {
            "0%".to_string()
        } else {
            pct(t.engaged_ticks as f64 / t.contact_ticks as f64)
        }
    );
    if let Some(p) = &r.produce {
        let _ = writeln!(
            out,
            "  the individual's thresholds: blade engages at {:.3} N (releases below {:.3} N), gouges above {:.3} N; {} stroke ticks above the damage force",
            p.engage_force_n, p.release_force_n, p.damage_force_n, t.ticks_above_damage
        );
    }
    for note in notes(a, r) {
        let _ = writeln!(out, "  {note}");
    }
    if let Some(tr) = a.trace(r.attempt).filter(|tr| !tr.points.is_empty()) {
        let bins: Vec<String> = binned(tr, TRACE_BIN_S)
            .iter()
            .map(|f| format!("{f:.2}"))
            .collect();
        let _ = writeln!(
            out,
            "  true normal force [N] per {TRACE_BIN_S} s from the first contact skill's start ({} ticks): {}",
            tr.points.len(),
            bins.join(" ")
        );
    } else {
        let _ = writeln!(out, "  no contact skill ran");
    }
    let c = &r.camera;
    let _ = writeln!(out, "camera:");
    let _ = writeln!(
        out,
        "  {} frames ({}–{}); {} seen `{}` {} → `{}` {}",
        c.frames,
        c.first_frame.map_or("-".to_string(), |f| f.to_string()),
        c.last_frame.map_or("-".to_string(), |f| f.to_string()),
        r.vegetable,
        c.state_first.as_deref().unwrap_or("-"),
        c.visible_peeled_first
            .map_or("-".to_string(), |x| format!("{:.1}%", 100.0 * x)),
        c.state_last.as_deref().unwrap_or("-"),
        c.visible_peeled_last
            .map_or("-".to_string(), |x| format!("{:.1}%", 100.0 * x)),
    );
    for (frame, t_s, state) in &c.state_changes {
        let _ = writeln!(out, "  frame {frame} (t {t_s:.3} s): seen `{state}`");
    }
    let _ = writeln!(
        out,
        "  peeled gain credited to this attempt {}; the world peeled {} and gouged {} skin cells; damage seen {}, true {}",
        r.peeled_fraction_gained
            .map_or("-".to_string(), |p| format!("{:.1}%", 100.0 * p)),
        r.cells_peeled,
        r.cells_damaged,
        r.damage_seen.map_or("-".to_string(), |b| b.to_string()),
        r.damaged_true.map_or("-".to_string(), |b| b.to_string())
    );
    out
}

/// The attempts whose self-evaluation (camera and F/T) differs from the world's truth (issue 17:
/// the camera can be wrong), or a line saying there are none.
fn camera_vs_truth(out: &mut String, a: &Analysis) {
    let yes_no = |b: bool| if b { "yes" } else { "no" };
    let rows: Vec<String> = a
        .attempts
        .iter()
        .filter_map(|r| {
            let seen = r.outcome == "success";
            let goal = r.goal_reached_true?;
            let (dmg_seen, dmg) = (r.damage_seen?, r.damaged_true?);
            (seen != goal || dmg_seen != dmg).then(|| {
                format!(
                    "  attempt {}: goal seen {}, reached {}; damage seen {}, true {}; credited gain {}",
                    r.attempt,
                    yes_no(seen),
                    yes_no(goal),
                    yes_no(dmg_seen),
                    yes_no(dmg),
                    r.peeled_fraction_gained
                        .map_or("-".to_string(), |p| format!("{:.1}%", 100.0 * p)),
                )
            })
        })
        .collect();
    if rows.is_empty() {
        let _ = writeln!(
            out,
            "camera vs truth: the self-evaluation agrees with the world on every evaluated attempt"
        );
    } else {
        let _ = writeln!(
            out,
            "camera vs truth: the self-evaluation differs from the world on {} attempt{}:",
            rows.len(),
            if rows.len() == 1 { "" } else { "s" }
        );
        for row in rows {
            let _ = writeln!(out, "{row}");
        }
    }
}

/// The world's classes beside the robot's database: the error the learner had to absorb.
fn world_vs_database(out: &mut String, a: &Analysis) {
    if a.world_classes.is_empty() {
        return;
    }
    let _ = writeln!(
        out,
        "the world's classes (drawn around the database: world / database value):"
    );
    let mut classes: Vec<&str> = a.world_classes.iter().map(|r| r.class.as_str()).collect();
    classes.dedup();
    for class in classes {
        let ratios: Vec<String> = a
            .world_classes
            .iter()
            .filter(|r| r.class == class)
            .map(|r| format!("{} ×{:.2}", r.field, r.world / r.database))
            .collect();
        let _ = writeln!(out, "  {class:<16} {}", ratios.join(", "));
    }
}
