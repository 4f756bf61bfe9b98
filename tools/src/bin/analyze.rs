//! `analyze LOG [--json] [--attempt N] [--plot DIR] [--html FILE]`: which attempts failed, why,
//! and what the robot learned from each — from the log alone (a truncated one too). Exit 0 ok,
//! 1 `--attempt N` is not in the log, 2 error.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context as _;
use clap::Parser;
use lfd_log::LogReader;
use lfd_tools::analyze::{self, html, plot, text};

/// Analyse the attempts of a run.
#[derive(Debug, Parser)]
#[command(version, about)]
struct Args {
    /// The log.
    log: PathBuf,
    /// Print JSON (every float rounded to 1e-6) instead of the table.
    #[arg(long)]
    json: bool,
    /// Zoom into one attempt: its skills, its force trace, what the camera saw.
    #[arg(long, value_name = "N")]
    attempt: Option<u32>,
    /// Write the figures (SVG and PNG) into this folder.
    #[arg(long, value_name = "DIR")]
    plot: Option<PathBuf>,
    /// Write one self-contained HTML page (tables and inline SVG figures).
    #[arg(long, value_name = "FILE")]
    html: Option<PathBuf>,
}

fn main() -> ExitCode {
    lfd_tools::report("analyze", run_cli(Args::parse()))
}

fn run_cli(args: Args) -> anyhow::Result<ExitCode> {
    let reader = LogReader::open(&args.log)?;
    if let Some(t) = reader.truncated() {
        eprintln!("analyze: {}: {}", args.log.display(), t.message);
    }
    let a = analyze::analyze(&reader)?;
    // Look the attempt up before writing anything: a missing one is exit 1 with no files.
    let zoom = args.attempt.map(|n| a.attempt(n)).transpose()?;
    if let Some(dir) = &args.plot {
        let files = plot::write_plots(&a, dir)?;
        eprintln!(
            "analyze: wrote {} figures into {}",
            files.len(),
            dir.display()
        );
    }
    if let Some(file) = &args.html {
        let page = html::page(&a)?;
        lfd_tools::output::write_file(file, page.as_bytes())
            .with_context(|| format!("{}: writing", file.display()))?;
        eprintln!("analyze: wrote {}", file.display());
    }
    if args.json {
        let doc = match zoom {
            Some(r) => a.zoom_json(r),
            None => a.to_json(),
        };
        println!("{}", serde_json::to_string_pretty(&doc)?);
    } else {
        match zoom {
            Some(r) => print!("{}", text::attempt(&a, r)),
            None => print!("{}", text::table(&a)),
        }
    }
    Ok(ExitCode::SUCCESS)
}
