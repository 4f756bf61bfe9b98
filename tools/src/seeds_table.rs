//! The `seeds` tables: per method the means of the runs' outcomes with their 95% confidence
//! intervals, the self-evaluation's disagreement footer, the table against the `oracle` and
//! `paper` rows, the per-run JSON lines and the per-run CSV. In-memory runs (`seeds`) and a
//! sweep's runs (`seeds --from-runs`) reach the text through [`table`] alike, so the same runs
//! print the same bytes. Nothing here runs a simulation or folds a log: it formats
//! [`RunOutcome`]s, with the statistics of [`crate::stats`].
//!
//! A run that yields no value for a metric (e.g. no vegetable peeled), or that failed, is left
//! out of that metric, and the cell says how many runs it averages (`(n=…)`).

use std::fmt::Write as _;

use lfd_core::scenario::Method;

use crate::method::MethodRun;
use crate::seeds_outcome::RunOutcome;
use crate::stats::{mean_ci, ratio_ci};

fn cell(xs: &[f64], total: usize) -> String {
    match mean_ci(xs) {
        None => "—".into(),
        Some((m, Some(h))) if xs.len() == total => format!("{m:.2} ± {h:.2}"),
        Some((m, Some(h))) => format!("{m:.2} ± {h:.2} (n={})", xs.len()),
        Some((m, None)) => format!("{m:.2} (n={})", xs.len()),
    }
}

/// A run that gave no result, with why.
#[derive(Debug, Clone, PartialEq)]
pub struct FailedRun {
    pub method: MethodRun,
    pub seed: u64,
    pub reason: String,
}

/// The learning overrides of in-memory runs (`seeds --alpha/--epsilon`), named in the header.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Overrides {
    pub alpha: Option<f64>,
    pub epsilon: Option<f64>,
}

/// What the table is made of.
#[derive(Debug)]
pub struct TableInput<'a> {
    /// The scenario as the user typed it (the header names it so).
    pub scenario: &'a str,
    pub seeds: u32,
    pub first_seed: u64,
    pub overrides: Overrides,
    /// Per method, the runs that gave a result, in seed order.
    pub by_method: &'a [(MethodRun, Vec<RunOutcome>)],
    /// The runs that did not; any makes the table INCOMPLETE, in its header and its footnote.
    pub failed: &'a [FailedRun],
    /// The coach of the `+coach` rows (`seeds --coach`), named in the header.
    pub coach: Option<&'a str>,
}

/// The extractors of the table's metric columns, in column order.
type Column = (&'static str, fn(&RunOutcome) -> Option<f64>);
const COLUMNS: [Column; 6] = [
    ("attempts_to_first_success", |r| r.attempts_to_first_success),
    ("failed_attempts", |r| Some(f64::from(r.failed_attempts))),
    ("damaged_vegetables", |r| Some(f64::from(r.damaged))),
    ("first_try_success_later", |r| r.first_try_later),
    ("peeled_vegetables", |r| Some(f64::from(r.peeled))),
    ("self_eval_agreement", |r| r.self_eval_agreement),
];

/// The per-run counts of the CSV after the metric columns, in column order.
type Count = (&'static str, fn(&RunOutcome) -> u32);
const COUNTS: [Count; 7] = [
    ("attempts", |r| r.attempts),
    ("vegetables", |r| r.vegetables),
    ("disagreements", |r| r.disagreements),
    ("false_success", |r| r.false_success),
    ("missed_success", |r| r.missed_success),
    ("false_damage", |r| r.false_damage),
    ("missed_damage", |r| r.missed_damage),
];

/// The whole table as `seeds` prints it.
pub fn table(t: &TableInput) -> String {
    let mut s = header(t);
    s.push_str("| method | attempts to first success | failed attempts | damaged vegetables | first-try success, later vegetables of a cluster | peeled vegetables | self-evaluation agrees with truth |\n");
    s.push_str("|---|---|---|---|---|---|---|\n");
    for (m, runs) in t.by_method {
        // A failed run still counts in the total, so its cells say `(n=…)`.
        let n = t.seeds as usize;
        let cells: Vec<String> = COLUMNS
            .iter()
            .map(|(_, f)| cell(&runs.iter().filter_map(f).collect::<Vec<_>>(), n))
            .collect();
        let _ = writeln!(s, "| {} | {} |", m.label(), cells.join(" | "));
    }
    s.push('\n');
    disagreements(&mut s, t.by_method);
    relative(&mut s, t);
    if !t.failed.is_empty() {
        let _ = writeln!(
            s,
            "\nINCOMPLETE — these runs gave no result and are not in the table:"
        );
        for f in t.failed {
            let _ = writeln!(s, "- {} seed {}: {}", f.method.label(), f.seed, f.reason);
        }
    }
    s
}

/// The first line (scenario, seeds, overrides, INCOMPLETE) and the blank line after it.
fn header(t: &TableInput) -> String {
    let mut header = format!(
        "{} — {} seeds per method (from {}), 95% CI (Student t)",
        t.scenario, t.seeds, t.first_seed
    );
    let Overrides { alpha, epsilon } = t.overrides;
    if alpha.is_some() || epsilon.is_some() {
        let or_scenario = |v: Option<f64>| v.map_or("scenario".into(), |v| v.to_string());
        let _ = write!(
            header,
            "; α = {}, ε = {}",
            or_scenario(alpha),
            or_scenario(epsilon)
        );
    }
    if let Some(c) = t.coach {
        let _ = write!(header, "; the +coach rows coached by --coach {c}");
    }
    if !t.failed.is_empty() {
        let total = t.by_method.len() * t.seeds as usize;
        let _ = write!(
            header,
            " — INCOMPLETE: {} of {total} runs failed (see the end)",
            t.failed.len()
        );
    }
    format!("{header}\n\n")
}

/// The footer: per method, the attempts whose self-evaluation differs from the truth, by kind,
/// so a rounded 1.00 in the agreement column cannot hide a disagreement.
fn disagreements(s: &mut String, by_method: &[(MethodRun, Vec<RunOutcome>)]) {
    for (m, runs) in by_method {
        let sum = |f: fn(&RunOutcome) -> u32| -> u64 { runs.iter().map(|r| u64::from(f(r))).sum() };
        let _ = writeln!(
            s,
            "{}: the self-evaluation differs from the world's truth on {} of {} attempts \
             (goal seen but not reached {}, reached but not seen {}; damage seen or felt but \
             none {}, damage not seen {})",
            m.label(),
            sum(|r| r.disagreements),
            sum(|r| r.attempts),
            sum(|r| r.false_success),
            sum(|r| r.missed_success),
            sum(|r| r.false_damage),
            sum(|r| r.missed_damage),
        );
    }
}

/// The runs of the plain (no `@F`) row of `method`, if it was run.
fn row_of(by_method: &[(MethodRun, Vec<RunOutcome>)], method: Method) -> Option<&[RunOutcome]> {
    by_method
        .iter()
        .find(|(m, _)| m.method == method && m.fixed_force_n.is_none())
        .map(|(_, runs)| runs.as_slice())
}

/// `f` of the runs of `runs` and of `other` with the same seed, pair by pair (a seed that one
/// of the two lacks — a failed run — pairs with nothing).
fn paired(
    runs: &[RunOutcome],
    other: &[RunOutcome],
    f: fn(&RunOutcome) -> f64,
) -> (Vec<f64>, Vec<f64>) {
    runs.iter()
        .filter_map(|r| {
            other
                .iter()
                .find(|o| o.seed == r.seed)
                .map(|o| (f(r), f(o)))
        })
        .unzip()
}

/// A run's failed attempts in excess of the oracle's on the same seed (None: no oracle run of
/// that seed).
fn excess_over_oracle(r: &RunOutcome, oracle: Option<&[RunOutcome]>) -> Option<f64> {
    let o = oracle?.iter().find(|o| o.seed == r.seed)?;
    Some(f64::from(r.failed_attempts) - f64::from(o.failed_attempts))
}

/// Every method against the oracle (failed attempts in excess of it, paired by seed) and against
/// the faithful paper (ratio of the means over the seeds both ran, delta-method CI), when those
/// rows were run.
fn relative(s: &mut String, t: &TableInput) {
    let (oracle, paper) = (
        row_of(t.by_method, Method::Oracle),
        row_of(t.by_method, Method::Paper),
    );
    if oracle.is_none() && paper.is_none() {
        return;
    }
    s.push_str("\n| method | failed attempts in excess of the oracle | failed attempts / paper's | damaged vegetables / paper's |\n");
    s.push_str("|---|---|---|---|\n");
    for (m, runs) in t.by_method {
        let excess = oracle.map_or("—".into(), |o| {
            let d: Vec<f64> = runs
                .iter()
                .filter_map(|r| excess_over_oracle(r, Some(o)))
                .collect();
            cell(&d, t.seeds as usize)
        });
        let ratio = |f: fn(&RunOutcome) -> f64| {
            paper
                .and_then(|p| {
                    let (x, y) = paired(runs, p, f);
                    ratio_ci(&x, &y)
                })
                .map_or("—".into(), |(r, h)| format!("{r:.2} ± {h:.2}"))
        };
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} |",
            m.label(),
            excess,
            ratio(|r| f64::from(r.failed_attempts)),
            ratio(|r| f64::from(r.damaged))
        );
    }
}

/// One JSON line per run (`seeds --json`).
pub fn json_line(method: &MethodRun, r: &RunOutcome) -> String {
    let opt = |v: Option<f64>| v.map_or("null".into(), |v| format!("{v:.4}"));
    format!(
        "{{\"method\":\"{}\",\"seed\":{},\"attempts\":{},\"failed_attempts\":{},\"vegetables\":{},\"peeled\":{},\"damaged\":{},\"attempts_to_first_success\":{},\"first_try_later\":{},\"self_eval_agreement\":{},\"disagreements\":{},\"sim_time_s\":{:.3}}}",
        method.label(),
        r.seed,
        r.attempts,
        r.failed_attempts,
        r.vegetables,
        r.peeled,
        r.damaged,
        opt(r.attempts_to_first_success),
        opt(r.first_try_later),
        opt(r.self_eval_agreement),
        r.disagreements,
        r.sim_time_s
    )
}

/// The per-run CSV: method, seed, status, every metric column of the table (the run's own
/// value, empty where the run has none), the run's failed attempts in excess of the oracle's on
/// its seed (empty without an oracle run of that seed), the attempt, vegetable and disagreement
/// counts (by kind, as in the footer), the simulated time and the reason of a failure. The
/// ratio-to-paper columns are means over seeds, not per-run values: the CSV has what they are
/// computed from (`failed_attempts`, `damaged_vegetables` and the seed).
pub fn csv(by_method: &[(MethodRun, Vec<RunOutcome>)], failed: &[FailedRun]) -> String {
    let mut s = String::from("method,seed,status");
    for (name, _) in COLUMNS {
        let _ = write!(s, ",{name}");
    }
    s.push_str(",failed_attempts_in_excess_of_oracle");
    for (name, _) in COUNTS {
        let _ = write!(s, ",{name}");
    }
    s.push_str(",sim_time_s,reason\n");
    let oracle = row_of(by_method, Method::Oracle);
    let quote = |t: &str| format!("\"{}\"", t.replace('"', "\"\""));
    let value = |v: Option<f64>| v.map_or(String::new(), |v| format!("{v:.4}"));
    let mut rows: Vec<(usize, u64, String)> = Vec::new();
    for (i, (m, runs)) in by_method.iter().enumerate() {
        for r in runs {
            let mut row = format!("{},{},ok", quote(&m.label()), r.seed);
            for (_, f) in COLUMNS {
                let _ = write!(row, ",{}", value(f(r)));
            }
            let _ = write!(row, ",{}", value(excess_over_oracle(r, oracle)));
            for (_, f) in COUNTS {
                let _ = write!(row, ",{}", f(r));
            }
            let _ = write!(row, ",{:.3},", r.sim_time_s);
            rows.push((i, r.seed, row));
        }
        for f in failed.iter().filter(|f| f.method == *m) {
            let empty = COLUMNS.len() + 1 + COUNTS.len() + 1;
            let row = format!(
                "{},{},failed{},{}",
                quote(&m.label()),
                f.seed,
                ",".repeat(empty),
                quote(&f.reason)
            );
            rows.push((i, f.seed, row));
        }
    }
    rows.sort_by_key(|(i, seed, _)| (*i, *seed));
    for (_, _, row) in rows {
        s.push_str(&row);
        s.push('\n');
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::method::parse_method_run;
    use crate::seeds_outcome::test_verdict as verdict;

    /// A run of `seed` on one vegetable that fails `failures` times and then succeeds.
    fn run(seed: u64, failures: usize) -> RunOutcome {
        let mut attempts = vec![verdict(0, false); failures];
        attempts.push(verdict(0, true));
        RunOutcome::from_attempts(seed, &attempts, 1.0)
    }

    fn input<'a>(
        seeds: u32,
        by_method: &'a [(MethodRun, Vec<RunOutcome>)],
        failed: &'a [FailedRun],
    ) -> TableInput<'a> {
        TableInput {
            scenario: "s.toml",
            seeds,
            first_seed: 1,
            overrides: Overrides::default(),
            coach: None,
            by_method,
            failed,
        }
    }

    #[test]
    fn a_failed_run_makes_the_table_incomplete() {
        let m = parse_method_run("paper").unwrap();
        let by_method = vec![(m.clone(), vec![run(1, 0)])];
        let failed = vec![FailedRun {
            method: m,
            seed: 2,
            reason: "simulate was killed".into(),
        }];
        let text = table(&input(2, &by_method, &failed));
        assert!(
            text.lines()
                .next()
                .unwrap()
                .contains("INCOMPLETE: 1 of 2 runs failed"),
            "{text}"
        );
        assert!(
            text.contains("- paper seed 2: simulate was killed"),
            "{text}"
        );
        assert!(text.contains("| paper | 1.00 (n=1) |"), "{text}");
        let complete = table(&input(1, &by_method, &[]));
        assert!(!complete.contains("INCOMPLETE"), "{complete}");
    }

    #[test]
    fn the_header_names_the_overrides() {
        let by_method = vec![(parse_method_run("fixed").unwrap(), vec![run(1, 0)])];
        let mut t = input(1, &by_method, &[]);
        assert!(!table(&t).lines().next().unwrap().contains('α'));
        t.overrides.alpha = Some(0.3);
        let first = table(&t).lines().next().unwrap().to_string();
        assert!(first.ends_with("; α = 0.3, ε = scenario"), "{first}");
    }

    #[test]
    fn excess_over_the_oracle_pairs_by_seed() {
        // The paper row lacks seed 1 (a failed run): its seeds 2 and 3 pair with the oracle's
        // seeds 2 and 3 (excess 3 − 1 and 5 − 2), not with its seeds 1 and 2.
        let by_method = vec![
            (
                parse_method_run("oracle").unwrap(),
                vec![run(1, 0), run(2, 1), run(3, 2)],
            ),
            (
                parse_method_run("paper").unwrap(),
                vec![run(2, 3), run(3, 5)],
            ),
        ];
        let text = table(&input(3, &by_method, &[]));
        assert!(
            text.contains("| oracle | 0.00 ± 0.00 | 0.3"),
            "the oracle's own excess is 0 on every seed:\n{text}"
        );
        assert!(text.contains("| paper | 2.50 ± "), "{text}");
        assert!(text.contains(" (n=2) | 1.00 ± 0.00 | — |"), "{text}");
        let rows = csv(&by_method, &[]);
        let excess: Vec<&str> = rows
            .lines()
            .skip(1)
            .map(|l| l.split(',').nth(9).unwrap())
            .collect();
        assert_eq!(
            excess,
            ["0.0000", "0.0000", "0.0000", "2.0000", "3.0000"],
            "{rows}"
        );
        let fields = rows.lines().next().unwrap().split(',').count();
        assert!(
            rows.lines().all(|l| l.split(',').count() == fields),
            "{rows}"
        );
    }
}
