//! `--coach script:FILE`: a TOML list of advice by attempt, for tests and teaching.
//!
//! ```toml
//! [[advice]]
//! attempt = 1
//! verdict = "too_light"        # good, not_peeled, too_light, too_hard, uneven
//! strength = "a_lot"           # optional: a_little, a_lot
//!
//! [[advice]]
//! attempt = 2
//! partial_demonstration = "stroke.csv"   # a recorded stroke, beside the script
//! ```
//!
//! An attempt the script does not name gets no advice. Every error names the file, the line
//! and the column. A partial demonstration is read and inferred when the script is loaded, so
//! a bad recording stops the run before it starts.

use std::collections::BTreeMap;
use std::path::Path;

use anyhow::{anyhow, bail, Context as _};
use lfd_core::event::{Advice, AdviceGiven, CoachSource, CoachVerdict, Strength};
use lfd_sim::coach::{partial, Asked, Coach, CoachError};
use lfd_sim::Sim;
use serde::Deserialize;
use toml::Spanned;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ScriptFile {
    #[serde(default)]
    advice: Vec<Entry>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Entry {
    attempt: Spanned<i64>,
    verdict: Option<Spanned<String>>,
    strength: Option<Spanned<String>>,
    partial_demonstration: Option<Spanned<String>>,
}

/// A loaded script: the advice of each attempt it names.
#[derive(Debug, Clone)]
pub struct Script {
    name: String,
    advice: BTreeMap<u32, Advice>,
}

/// `file:line:column` of a byte offset.
fn place(file: &str, text: &str, offset: usize) -> String {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let col = before
        .rfind('\n')
        .map_or(before.len(), |i| before.len() - i - 1)
        + 1;
    format!("{file}:{line}:{col}")
}

impl Script {
    /// Reads the script at `path` and the recordings it names (relative to its folder); returns
    /// it and every text read, by the name the log keeps them under.
    pub fn load(path: &Path, sim: &Sim) -> anyhow::Result<(Script, BTreeMap<String, String>)> {
        let shown = path.display().to_string();
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("{shown}: cannot read the coach script"))?;
        let dir = path.parent().unwrap_or(Path::new(""));
        let mut files = BTreeMap::new();
        // Errors name the file as the user typed it; the log names it by its file name.
        let mut script = Self::parse(&shown, &text, sim, |csv| {
            let p = dir.join(csv);
            let t = std::fs::read_to_string(&p).with_context(|| {
                format!("{}: cannot read the partial demonstration", p.display())
            })?;
            files.insert(csv.to_string(), t.clone());
            Ok(t)
        })?;
        script.name = super::script_name(path);
        files.insert(script.name.clone(), text);
        Ok((script, files))
    }

    /// The script `name` from texts a log holds (`name` and its recordings).
    pub fn from_texts(
        name: &str,
        files: &BTreeMap<String, String>,
        sim: &Sim,
    ) -> anyhow::Result<Script> {
        let text = files
            .get(name)
            .ok_or_else(|| anyhow!("the log holds no text of the coach script {name}"))?;
        Self::parse(name, text, sim, |csv| {
            files
                .get(csv)
                .cloned()
                .ok_or_else(|| anyhow!("the log holds no text of the recording {csv}"))
        })
    }

    /// Parses a script; `read` gives the text of a recording it names.
    pub fn parse(
        name: &str,
        text: &str,
        sim: &Sim,
        mut read: impl FnMut(&str) -> anyhow::Result<String>,
    ) -> anyhow::Result<Script> {
        let file: ScriptFile = toml::from_str(text).map_err(|e| {
            let at = e
                .span()
                .map_or(name.to_string(), |s| place(name, text, s.start));
            anyhow!("{at}: {}", e.message())
        })?;
        let mut advice = BTreeMap::new();
        for e in file.advice {
            let at = |s: std::ops::Range<usize>| place(name, text, s.start);
            let n = *e.attempt.get_ref();
            let attempt = u32::try_from(n).ok().filter(|a| *a >= 1).ok_or_else(|| {
                anyhow!(
                    "{}: attempt {n}: attempts count from 1",
                    at(e.attempt.span())
                )
            })?;
            let a = match (&e.verdict, &e.partial_demonstration) {
                (Some(v), None) => {
                    let verdict = CoachVerdict::parse(v.get_ref()).ok_or_else(|| {
                        anyhow!(
                            "{}: unknown verdict `{}` (good, not_peeled, too_light, too_hard, uneven)",
                            at(v.span()),
                            v.get_ref()
                        )
                    })?;
                    let strength = match &e.strength {
                        None => Strength::Unsaid,
                        Some(s) => Strength::parse(s.get_ref()).ok_or_else(|| {
                            anyhow!(
                                "{}: unknown strength `{}` (a_little, a_lot)",
                                at(s.span()),
                                s.get_ref()
                            )
                        })?,
                    };
                    Advice::Verdict { verdict, strength }
                }
                (None, Some(p)) => {
                    if let Some(s) = &e.strength {
                        bail!("{}: a partial demonstration has no strength", at(s.span()));
                    }
                    let csv = p.get_ref();
                    let stroke = partial::infer_stroke(
                        sim,
                        csv,
                        &read(csv).map_err(|err| anyhow!("{}: {err:#}", at(p.span())))?,
                    )
                    .map_err(|err| anyhow!("{}: {err}", at(p.span())))?;
                    Advice::PartialDemonstration {
                        path: csv.clone(),
                        frames: stroke.frames,
                        relative_trajectory_m: stroke.relative_trajectory_m,
                    }
                }
                (Some(v), Some(_)) => bail!(
                    "{}: attempt {attempt}: give a verdict or a partial_demonstration, not both",
                    at(v.span())
                ),
                (None, None) => bail!(
                    "{}: attempt {attempt}: no verdict and no partial_demonstration",
                    at(e.attempt.span())
                ),
            };
            if advice.insert(attempt, a).is_some() {
                bail!(
                    "{}: attempt {attempt} is advised twice",
                    at(e.attempt.span())
                );
            }
        }
        Ok(Script {
            name: name.to_string(),
            advice,
        })
    }
}

impl Coach for Script {
    fn advise(&mut self, asked: &Asked<'_>) -> Result<AdviceGiven, CoachError> {
        let attempt = asked.attempt.attempt;
        Ok(AdviceGiven {
            attempt,
            source: CoachSource::Script {
                path: self.name.clone(),
            },
            advice: self
                .advice
                .get(&attempt)
                .cloned()
                .unwrap_or(Advice::Nothing),
        })
    }
}
