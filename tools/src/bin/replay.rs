//! `replay LOG [--until MARKER] [--json [--full]] [--events [--channel TOPIC]…] [--verify]`:
//! reconstructs the State at a point of a run by folding the log (from the nearest snapshot)
//! through the same reducer as the live run, and shows it. Exit 0 ok, 1 the marker is not in
//! the log (an index, a seq or a time past the end), 2 error.
//!
//! Output: a summary for a person; with `--json` one JSON document (the marker, its event and
//! a summary of the State; `--full` adds the whole State; `--verify`'s checks go into it).
//! With `--events`, the events up to the marker instead, one readable line each (JSON Lines
//! with `--json`), filtered by `--channel`. Notices go to stderr. A closed stdout (`| head`)
//! ends the output quietly.

use std::io::Write as _;
use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{bail, Context as _};
use clap::Parser;
use lfd_core::{Channel, Envelope, Event, Marker, Model};
use lfd_log::{LogReader, Replayed};
use lfd_tools::{events, run, summary, view};

/// Reconstruct and show the state of a run at a marker.
#[derive(Debug, Parser)]
#[command(version, about)]
struct Args {
    /// The log.
    log: PathBuf,
    /// Where to stop: `PIK 3`, `segment 2`, `skill 1`, `attempt 2`, `t 12.5`, `seq 10000`, `end`.
    #[arg(long, num_args = 1..=2, value_names = ["KIND", "N"], allow_hyphen_values = true)]
    until: Vec<String>,
    /// Print JSON instead of text: one document (the marker's event and a summary of the
    /// State; with --verify its results), or with --events one event per line (JSON Lines).
    #[arg(long)]
    json: bool,
    /// With --json: the whole State (every demonstration frame, every skin cell) under `state`.
    #[arg(long, requires = "json")]
    full: bool,
    /// Print the events up to the marker, one per line, instead of the state.
    #[arg(long)]
    events: bool,
    /// With --events: only the events of this channel (`/learn/q`, `/infer/pik`, …; repeatable).
    #[arg(long, value_name = "TOPIC", requires = "events")]
    channel: Vec<String>,
    /// Check every snapshot against the folded state and re-simulate from the log's own
    /// sources and seed: the result must equal the log byte for byte.
    #[arg(long)]
    verify: bool,
}

fn main() -> ExitCode {
    lfd_tools::report("replay", run_cli(Args::parse()))
}

/// Writes to stdout; a closed pipe (`| head`) is the reader's choice, not an error.
fn emit(text: &str) -> bool {
    let mut out = std::io::stdout().lock();
    out.write_all(text.as_bytes())
        .and_then(|_| out.flush())
        .is_ok()
}

fn channels(args: &Args) -> anyhow::Result<Vec<Channel>> {
    args.channel
        .iter()
        .map(|t| {
            Channel::from_topic(t)
                .filter(|c| *c != Channel::Snapshot)
                .ok_or_else(|| {
                    let all: Vec<&str> = Channel::ALL
                        .iter()
                        .filter(|c| **c != Channel::Snapshot)
                        .map(|c| c.topic())
                        .collect();
                    anyhow::anyhow!(
                        "--channel {t}: no such channel (the log's event channels: {})",
                        all.join(", ")
                    )
                })
        })
        .collect()
}

fn run_cli(args: Args) -> anyhow::Result<ExitCode> {
    let marker = Marker::parse(&args.until).map_err(|e| anyhow::anyhow!("--until: {e}"))?;
    let only = channels(&args)?;
    let reader = LogReader::open(&args.log)?;
    if let Some(t) = reader.truncated() {
        eprintln!("replay: {}: {}", args.log.display(), t.message);
    }
    let model = reader.compile_model()?;
    let mut verified = Vec::new();
    if args.verify {
        verified = verify(&args, &reader, &model)?;
        if !args.json || args.events {
            let text: String = verified.iter().map(|l| format!("verify: {l}\n")).collect();
            if args.json {
                eprint!("{text}"); // stdout holds only the JSON Lines
            } else {
                emit(&text);
            }
        }
        if args.until.is_empty() && !args.events && !args.json {
            return Ok(ExitCode::SUCCESS);
        }
    }
    let replayed = lfd_log::replay_until(&reader, &model, marker)?;
    if args.events {
        print_events(&reader, &model, &replayed, &only, args.json)?;
    } else if args.json {
        let mut doc = serde_json::json!({
            "log": args.log.display().to_string(),
            "marker": marker.to_string(),
            "seq": replayed.last.as_ref().map(|e| e.seq),
            "sim_time_ns": replayed.state.sim_time_ns,
            "folded_from_seq": replayed.folded_from_seq,
            "events_folded": replayed.events_folded,
            "event": replayed.hit.as_ref().or(replayed.last.as_ref()).map(events::json),
            "summary": view::summary_json(&model, &replayed.state),
        });
        if args.full {
            doc["state"] = serde_json::to_value(&replayed.state)?;
        }
        if args.verify {
            doc["verify"] = serde_json::json!(verified);
        }
        let mut text = serde_json::to_string_pretty(&doc)?;
        text.push('\n');
        emit(&text);
    } else {
        emit(&human(&model, marker, &replayed));
    }
    Ok(ExitCode::SUCCESS)
}

fn human(model: &Model, marker: Marker, r: &Replayed) -> String {
    let mut out = format!(
        "{marker}: seq {}, run time {:.3} s (folded {} events from seq {})\n",
        r.last.as_ref().map_or(0, |e| e.seq),
        summary::secs(r.state.sim_time_ns),
        r.events_folded,
        r.folded_from_seq
    );
    let mut pik = None;
    if let Some(hit) = &r.hit {
        let line = match &hit.event {
            Event::PikDetected(p) => {
                pik = Some(p);
                format!(
                    "{}\n  (the inference detected it at run time {:.3} s, after perceiving the whole demonstration)",
                    summary::pik_line(model, p),
                    summary::secs(hit.sim_time_ns)
                )
            }
            Event::SegmentClassified(s) => format!(
                "{}\n{}",
                summary::segment_line(model, s),
                summary::segment_why(model, &r.state.inference.segments, s)
            ),
            Event::SkillStarted(s) => summary::skill_line(s),
            Event::AttemptEvaluated(a) => summary::attempt_line(a),
            _ => String::new(),
        };
        if !line.is_empty() {
            out.push_str(&line);
            out.push('\n');
        }
    }
    out.push('\n');
    out.push_str(&summary::full(model, &r.state, pik));
    out
}

/// `--events`: every event from seq 0 up to the replayed one, of the chosen channels.
fn print_events(
    reader: &LogReader,
    model: &Model,
    r: &Replayed,
    only: &[Channel],
    json: bool,
) -> anyhow::Result<()> {
    let Some(end) = r.last.as_ref().map(|e| e.seq) else {
        return Ok(());
    };
    let mut out = std::io::BufWriter::new(std::io::stdout().lock());
    for env in reader.events_from(0)? {
        let env: Envelope = env?;
        if env.seq > end {
            break;
        }
        if !only.is_empty() && !only.contains(&env.event.channel()) {
            continue;
        }
        let line = if json {
            events::json(&env).to_string()
        } else {
            events::line(model, &env)
        };
        if writeln!(out, "{line}").is_err() {
            return Ok(()); // a closed pipe (`| head`)
        }
    }
    let _ = out.flush();
    Ok(())
}

/// `--verify` of a schema-version-2 log: it holds the events a version-3 log holds, in plain
/// bincode, so the re-simulation is compared with it event for event (decoded), the version
/// its `RunStarted` names aside; the bytes cannot be equal (this build writes version 3).
fn verify_v2(args: &Args, reader: &LogReader) -> anyhow::Result<String> {
    let seed = reader.run_meta().seed;
    let sim = run::compile(&reader.sources(), Some(seed))?;
    let (bytes, _) = run::simulate_to_bytes(&sim, &args.log.display().to_string())?;
    let fresh = LogReader::from_bytes(bytes)?;
    let (mut old, mut new) = (reader.events_from(0)?, fresh.events_from(0)?);
    let mut n = 0u64;
    loop {
        let (a, b) = match (old.next().transpose()?, new.next().transpose()?) {
            (None, None) => break,
            (Some(a), Some(b)) => (a, b),
            (a, _) => bail!(
                "{}: re-simulation differs from the log (seed {seed}): {} ends at seq {n}",
                args.log.display(),
                if a.is_none() {
                    "the log"
                } else {
                    "the re-simulation"
                }
            ),
        };
        let same = match (&a.event, &b.event) {
            (Event::RunStarted(x), Event::RunStarted(y)) => {
                let mut x = x.clone();
                x.schema_version = y.schema_version;
                a.seq == b.seq && a.sim_time_ns == b.sim_time_ns && x == *y
            }
            _ => a == b,
        };
        if !same {
            bail!(
                "{}: re-simulation differs from the log (seed {seed}): first divergent event: seq {} ({} vs {})",
                args.log.display(),
                a.seq,
                a.event.name(),
                b.event.name()
            );
        }
        n += 1;
    }
    Ok(format!(
        "re-simulation from the log's sources (seed {seed}) equals the log event for event ({n} \
         events; a schema-version-2 log, this build writes version 3, so the events are compared \
         decoded, not the bytes)"
    ))
}

/// Every `AdviceGiven` of the log, in order.
fn logged_advice(reader: &LogReader) -> anyhow::Result<Vec<lfd_core::event::AdviceGiven>> {
    let mut out = Vec::new();
    for env in reader.events_from(0)? {
        if let lfd_core::Event::AdviceGiven(a) = env?.event {
            out.push(a);
        }
    }
    Ok(out)
}

/// `--verify`: the lines it reports (without the `verify: ` prefix), or the first failure.
fn verify(args: &Args, reader: &LogReader, model: &Model) -> anyhow::Result<Vec<String>> {
    let mut lines = Vec::new();
    reader.check_integrity()?;
    let chunks = reader.chunk_count();
    lines.push(match reader.truncated() {
        // A recovered log's chunks were checked one by one when it was opened; it has no
        // data-section or summary CRC to check.
        Some(t) => format!(
            "the {chunks} recovered chunks decode and their CRCs are intact (through seq {}; a truncated log has no summary to check)",
            t.last_seq
        ),
        None => format!("every CRC is intact: {chunks} chunks, the data section, the summary"),
    });
    let snapshots = lfd_log::verify_snapshots(reader, model)?;
    lines.push(format!(
        "{snapshots} snapshots equal the state folded from seq 0"
    ));
    if let Some(t) = reader.truncated() {
        if !args.json {
            let text: String = lines.iter().map(|l| format!("verify: {l}\n")).collect();
            emit(&text);
        }
        bail!(
            "{}: not re-simulated: the log is truncated after seq {}, and a re-simulation can only be compared with a complete log (`simulate --resume {}` completes it; then verify again)",
            args.log.display(),
            t.last_seq,
            args.log.display()
        );
    }
    let version = reader.run_meta().schema_version;
    if version == 2 {
        lines.push(verify_v2(args, reader)?);
        return Ok(lines);
    }
    if version != lfd_core::SCHEMA_VERSION {
        bail!(
            "{}: its {snapshots} snapshots equal the folded state, but it is a schema-version-{version} log and this build writes version {}: a re-simulation cannot equal it, byte for byte or event for event (its RunStarted's model digest hashed the scenario's path as typed; since version 2 the sources are named relative to the scenario); re-run the scenario with `simulate` to get a log that verifies",
            args.log.display(),
            lfd_core::SCHEMA_VERSION
        );
    }
    let sim = run::compile(&reader.sources(), Some(reader.run_meta().seed))?;
    // A coached run re-simulates from the advice its log holds: no coach is asked. (An
    // uncoached log's events are not read for advice: its run asked none.)
    let coached = !reader.run_meta().coach.is_empty();
    let advice = if coached {
        logged_advice(reader)?
    } else {
        Vec::new()
    };
    let mut logged = lfd_sim::coach::Logged::new(advice, None);
    let coaching = run::Coaching {
        coach: coached.then_some(&mut logged as &mut dyn lfd_sim::coach::Coach),
        meta: reader.run_meta().coach.clone(),
    };
    let (bytes, _) =
        run::simulate_to_bytes_coached(&sim, &args.log.display().to_string(), coaching)?;
    let file =
        std::fs::read(&args.log).with_context(|| format!("{}: reading", args.log.display()))?;
    if bytes != file {
        let at = bytes
            .iter()
            .zip(&file)
            .position(|(a, b)| a != b)
            .unwrap_or(bytes.len().min(file.len()));
        let fresh = LogReader::from_bytes(bytes)?;
        let first = run::first_divergence(reader, &fresh)?;
        bail!(
            "{}: re-simulation differs from the log (seed {}): first at byte {at}; {first}",
            args.log.display(),
            reader.run_meta().seed
        );
    }
    lines.push(format!(
        "re-simulation from the log's sources (seed {}) equals the log byte for byte ({} bytes)",
        reader.run_meta().seed,
        file.len()
    ));
    Ok(lines)
}
