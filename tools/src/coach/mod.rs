//! `--coach SPEC` (issue 28): which coach advises a run — `script:FILE` (a TOML list of advice
//! by attempt, [`script`]), `tty` (the person at the terminal, [`tty`]) or `sim[:ERROR]` (the
//! simulated coach, wrong with probability ERROR, default 0) — and how a log names its coach
//! in `lfd.run` so `simulate --resume` goes on with the same one. It builds coaches; the
//! loop that asks them is `lfd_sim::run_coached`, and what the learner does with their
//! advice is `lfd_sim::learn::coached`.

pub mod plot;
pub mod script;
pub mod tty;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use anyhow::{bail, Context as _};
use lfd_sim::coach::{Coach, Simulated};
use lfd_sim::Sim;

/// A parsed `--coach`.
#[derive(Debug, Clone, PartialEq)]
pub enum CoachSpec {
    Script(PathBuf),
    Tty,
    Sim { error: f64 },
}

impl CoachSpec {
    /// Parses `script:FILE`, `tty`, `sim` or `sim:ERROR`.
    pub fn parse(s: &str) -> anyhow::Result<CoachSpec> {
        let s = s.trim();
        if let Some(file) = s.strip_prefix("script:") {
            if file.is_empty() {
                bail!("--coach script:FILE needs a file");
            }
            return Ok(CoachSpec::Script(PathBuf::from(file)));
        }
        if s == "tty" {
            return Ok(CoachSpec::Tty);
        }
        if s == "sim" {
            return Ok(CoachSpec::Sim { error: 0.0 });
        }
        if let Some(e) = s.strip_prefix("sim:") {
            let error: f64 = e
                .parse()
                .ok()
                .filter(|e: &f64| (0.0..=1.0).contains(e))
                .with_context(|| {
                    format!("--coach {s}: `{e}` is not an error probability in [0, 1]")
                })?;
            return Ok(CoachSpec::Sim { error });
        }
        bail!("--coach `{s}`: expected script:FILE, tty, sim or sim:ERROR (e.g. sim:0.1)")
    }

    /// The spec as `lfd.run` records it. A script is named by its file name, so a log does not
    /// depend on where the script was when the run was made (same seed, same bytes).
    pub fn to_text(&self) -> String {
        match self {
            CoachSpec::Script(p) => format!("script:{}", script_name(p)),
            CoachSpec::Tty => "tty".into(),
            CoachSpec::Sim { error } => format!("sim:{error}"),
        }
    }
}

/// A script's name in the log: its file name.
pub fn script_name(path: &Path) -> String {
    path.file_name().map_or_else(
        || path.display().to_string(),
        |n| n.to_string_lossy().into_owned(),
    )
}

/// The `lfd.run` keys of a coach (`coach`, and a script's texts under `coach.file.<name>`).
pub fn meta_of(spec: &CoachSpec, files: &BTreeMap<String, String>) -> BTreeMap<String, String> {
    let mut m = BTreeMap::new();
    m.insert(lfd_log::meta::COACH_KEY.to_string(), spec.to_text());
    for (name, text) in files {
        m.insert(
            format!("{}.file.{name}", lfd_log::meta::COACH_KEY),
            text.clone(),
        );
    }
    m
}

/// A coach ready to advise, with the `lfd.run` keys that name it.
pub struct Built {
    pub coach: Box<dyn Coach>,
    pub meta: BTreeMap<String, String>,
    /// The terminal coach's force trace, which the run's sink fills.
    pub trace: Option<tty::ForceTrace>,
}

impl std::fmt::Debug for Built {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Built")
            .field("meta", &self.meta.keys())
            .finish()
    }
}

/// Builds the coach of `spec` for `sim`'s run, reading a script and its recordings from disk.
pub fn build(spec: &CoachSpec, sim: &Sim) -> anyhow::Result<Built> {
    match spec {
        CoachSpec::Script(path) => {
            let (coach, files) = script::Script::load(path, sim)?;
            Ok(Built {
                coach: Box::new(coach),
                meta: meta_of(spec, &files),
                trace: None,
            })
        }
        CoachSpec::Tty => {
            let t = tty::Tty::stdio();
            Ok(Built {
                trace: Some(t.trace()),
                coach: Box::new(t),
                meta: meta_of(spec, &BTreeMap::new()),
            })
        }
        CoachSpec::Sim { error } => Ok(Built {
            coach: Box::new(Simulated { error: *error }),
            meta: meta_of(spec, &BTreeMap::new()),
            trace: None,
        }),
    }
}

/// Builds the coach a log's `lfd.run` names (None: the run had no coach), a script from the
/// texts the log holds, so a resumed run needs no file.
pub fn from_meta(
    meta: &BTreeMap<String, String>,
    sim: &Sim,
    log: &Path,
) -> anyhow::Result<Option<Box<dyn Coach>>> {
    let Some(text) = meta.get(lfd_log::meta::COACH_KEY) else {
        return Ok(None);
    };
    let spec = CoachSpec::parse(text)
        .with_context(|| format!("{}: the coach its lfd.run names", log.display()))?;
    let prefix = format!("{}.file.", lfd_log::meta::COACH_KEY);
    let files: BTreeMap<String, String> = meta
        .iter()
        .filter_map(|(k, v)| k.strip_prefix(&prefix).map(|n| (n.to_string(), v.clone())))
        .collect();
    Ok(Some(match spec {
        CoachSpec::Script(path) => {
            let name = script_name(&path);
            Box::new(
                script::Script::from_texts(&name, &files, sim).with_context(|| {
                    format!("{}: the coach script its lfd.run holds", log.display())
                })?,
            )
        }
        CoachSpec::Tty => Box::new(tty::Tty::stdio()),
        CoachSpec::Sim { error } => Box::new(Simulated { error }),
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn specs_parse_and_print_back() {
        for s in ["tty", "sim:0.1", "sim:0", "script:coach.toml"] {
            assert_eq!(CoachSpec::parse(s).unwrap().to_text(), s);
        }
        assert_eq!(
            CoachSpec::parse("sim").unwrap(),
            CoachSpec::Sim { error: 0.0 }
        );
        for bad in ["sim:1.5", "sim:x", "script:", "person", ""] {
            assert!(CoachSpec::parse(bad).is_err(), "{bad}");
        }
    }
}
