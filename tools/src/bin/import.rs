//! `import kit TAKE.csv [--labels TAKE.json] -o SCENARIO.toml [--scenarios DIR]`: writes a
//! scenario from a recorded take alone (lfd_tools::import has the rules), prints what it found
//! and, with `--labels`, scores the scenario's contact keypoints against the labels beside the
//! naive 8 cm rule. Exit 0 ok, 2 an error (the message names the file and the place).

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context as _;
use clap::{Parser, Subcommand};
use lfd_tools::import::{self, score, Request};

/// Write a scenario from a recorded demonstration.
#[derive(Debug, Parser)]
#[command(version, about)]
struct Args {
    #[command(subcommand)]
    format: Format,
}

#[derive(Debug, Subcommand)]
enum Format {
    /// A take of the KIT Bimanual Manipulation Dataset (CSV: `t_s`, `L_*`/`R_*` markers,
    /// `obj_<name>_x|_y|_z`, centimetres).
    Kit {
        /// The take.
        take: PathBuf,
        /// The take's labels (`<take>.json`): only to score the written scenario.
        #[arg(long)]
        labels: Option<PathBuf>,
        /// The scenario to write.
        #[arg(short, long)]
        output: PathBuf,
        /// The folder whose object database, robot and skills the scenario names.
        #[arg(long, default_value = "scenarios")]
        scenarios: PathBuf,
    },
}

fn main() -> ExitCode {
    lfd_tools::report("import", run())
}

fn run() -> anyhow::Result<ExitCode> {
    let Format::Kit {
        take,
        labels,
        output,
        scenarios,
    } = Args::parse().format;
    let labels = labels.map(|p| score::Labels::read(&p)).transpose()?;
    let req = Request {
        take: take.clone(),
        output: output.clone(),
        scenarios,
    };
    let imported = import::import_kit(&req)?;
    for w in &imported.warnings {
        eprintln!("import: warning: {w}");
    }
    import::write_atomically(&output, &imported.toml)?;
    println!("{}", import::report::found(&imported));
    println!("wrote {}", output.display());
    if let Some(labels) = labels {
        let text = import::report::scored(&output, &labels)
            .with_context(|| format!("{}: scoring", output.display()))?;
        println!("{text}");
    }
    Ok(ExitCode::SUCCESS)
}
