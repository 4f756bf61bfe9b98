//! The learning-method override of `seeds --methods` and `simulate --method`: parsing a token
//! (`paper`, `paper_eager`, `epsilon_greedy`, `fixed`, `fixed@F`, `signature`, `oracle`), its table label, and — for a
//! run that writes a log — the scenario source rewritten with the method, so the log's own
//! attachments say which method ran and `replay --verify` re-simulates the same run. It never
//! touches the scenario file on disk.

use anyhow::{bail, Context as _};
use lfd_core::scenario::Method;
use lfd_core::Sources;

/// One method of a comparison, with its optional fixed-force override.
#[derive(Debug, Clone, PartialEq)]
pub struct MethodRun {
    /// The token as the user typed it (trimmed): the name of its result files in a sweep.
    pub token: String,
    pub method: Method,
    pub fixed_force_n: Option<f64>,
    /// `METHOD+coach` (`seeds --coach SPEC`): the method with a coach's advice (issue 28).
    pub coached: bool,
}

impl MethodRun {
    /// The label of the table's rows: `paper`, `fixed (1.5 N)`.
    pub fn label(&self) -> String {
        let base = match self.fixed_force_n {
            Some(f) => format!("{} ({f} N)", method_name(self.method)),
            None => method_name(self.method).to_string(),
        };
        if self.coached {
            format!("{base}+coach")
        } else {
            base
        }
    }
}

/// Parses one token of `--methods` / `--method`.
pub fn parse_method_run(s: &str) -> anyhow::Result<MethodRun> {
    let s = s.trim();
    if let Some(base) = s.strip_suffix("+coach") {
        let m = parse_method_run(base)?;
        if m.coached {
            bail!("method `{s}`: `+coach` twice");
        }
        return Ok(MethodRun {
            token: s.to_string(),
            coached: true,
            ..m
        });
    }
    if let Some(force) = s.strip_prefix("fixed@") {
        let f: f64 = force
            .parse()
            .with_context(|| format!("method `{s}`: `{force}` is not a force in newtons"))?;
        if !(f.is_finite() && f > 0.0) {
            bail!("method `{s}`: the fixed force must be > 0 N");
        }
        return Ok(MethodRun {
            token: s.to_string(),
            method: Method::Fixed,
            fixed_force_n: Some(f),
            coached: false,
        });
    }
    Ok(MethodRun {
        token: s.to_string(),
        method: parse_method(s)?,
        fixed_force_n: None,
        coached: false,
    })
}

/// Parses a comma-separated `--methods` list; the same token twice is refused (its runs would
/// be indistinguishable in the table and in a sweep's files).
pub fn parse_method_list(list: &str) -> anyhow::Result<Vec<MethodRun>> {
    let methods: Vec<MethodRun> = list
        .split(',')
        .map(parse_method_run)
        .collect::<anyhow::Result<_>>()?;
    for (i, m) in methods.iter().enumerate() {
        if methods[..i].iter().any(|o| o.token == m.token) {
            bail!("--methods names `{}` twice", m.token);
        }
    }
    Ok(methods)
}

fn parse_method(s: &str) -> anyhow::Result<Method> {
    Ok(match s.trim() {
        "paper" => Method::Paper,
        "epsilon_greedy" => Method::EpsilonGreedy,
        "fixed" => Method::Fixed,
        "signature" => Method::Signature,
        "paper_eager" => Method::PaperEager,
        "oracle" => Method::Oracle,
        other => {
            bail!("unknown method `{other}` (expected paper, paper_eager, epsilon_greedy, fixed, fixed@F, signature or oracle)")
        }
    })
}

/// The scenario's name of a method (`[learning] method = …`).
pub fn method_name(m: Method) -> &'static str {
    match m {
        Method::Paper => "paper",
        Method::EpsilonGreedy => "epsilon_greedy",
        Method::Fixed => "fixed",
        Method::Signature => "signature",
        Method::PaperEager => "paper_eager",
        Method::Oracle => "oracle",
    }
}

/// Rewrites the scenario source of `sources` so its `[learning]` table names `method` (and its
/// fixed force, for `fixed@F`). The text is re-serialised from the parsed TOML, so the log
/// attaches the scenario the run really used; comments are not kept.
pub fn apply_to_sources(sources: &mut Sources, method: &MethodRun) -> anyhow::Result<()> {
    let path = sources.scenario.path.clone();
    if method.coached {
        bail!(
            "method `{}`: a run's coach is `--coach SPEC`, not part of its method",
            method.token
        );
    }
    let mut doc: toml::Table = toml::from_str(&sources.scenario.text)
        .with_context(|| format!("{path}: not a TOML scenario"))?;
    let learning = doc
        .entry("learning")
        .or_insert_with(|| toml::Value::Table(toml::Table::new()));
    let Some(learning) = learning.as_table_mut() else {
        bail!("{path}: `learning` is not a table");
    };
    learning.insert(
        "method".into(),
        toml::Value::String(method_name(method.method).into()),
    );
    if let Some(f) = method.fixed_force_n {
        learning.insert("fixed_force_n".into(), toml::Value::Float(f));
    }
    sources.scenario.text =
        toml::to_string(&doc).with_context(|| format!("{path}: re-serialising the scenario"))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tokens_parse_and_label() {
        let m = parse_method_run(" fixed@1.5 ").unwrap();
        assert_eq!(m.token, "fixed@1.5");
        assert_eq!(m.label(), "fixed (1.5 N)");
        assert_eq!(
            parse_method_run("epsilon_greedy").unwrap().label(),
            "epsilon_greedy"
        );
        assert!(parse_method_run("fixed@-1").is_err());
        assert!(parse_method_run("greedy").is_err());
        assert!(parse_method_list("paper,fixed,paper").is_err());
        assert_eq!(parse_method_list("paper,fixed@2").unwrap().len(), 2);
        let c = parse_method_run("signature+coach").unwrap();
        assert!(c.coached && c.method == Method::Signature);
        assert_eq!(c.label(), "signature+coach");
        assert!(parse_method_run("paper+coach+coach").is_err());
        assert!(parse_method_list("paper,paper+coach").is_ok());
    }
}
