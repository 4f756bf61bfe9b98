//! Reads a scenario and every file it names (database, robot, skills, recorded demo) into
//! [`Sources`], the texts a model compiles from and a log attaches. Paths in a scenario are
//! relative to the scenario file's folder. Every error names the file that failed.

use std::path::{Path, PathBuf};

use lfd_core::scenario::{references, ScenarioError, SourceFile, Sources};

/// A source that could not be read.
#[derive(Debug, thiserror::Error)]
pub enum SourceError {
    /// The scenario itself could not be read.
    #[error("{path}: cannot read: {why}")]
    Read { path: String, why: String },
    /// A file the scenario names could not be read (the path as resolved, relative to the
    /// scenario's folder).
    #[error("{scenario}: {field} = \"{named}\": cannot read {path}: {why}")]
    Reference {
        scenario: String,
        field: &'static str,
        named: String,
        path: String,
        why: String,
    },
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
}

fn read(path: &Path) -> Result<String, SourceError> {
    // The io::Error is kept as text, not as a `source`, so the message is printed once.
    std::fs::read_to_string(path).map_err(|e| SourceError::Read {
        path: path.display().to_string(),
        why: e.to_string(),
    })
}

/// Loads a scenario and its references.
pub fn load_sources(scenario: &Path) -> Result<Sources, SourceError> {
    let scenario_path = scenario.display().to_string();
    let text = read(scenario)?;
    let refs = references(&scenario_path, &text)?;
    let dir: PathBuf = scenario.parent().map(Path::to_path_buf).unwrap_or_default();
    let named_by = scenario_path.clone();
    let load = |field: &'static str, rel: &str| -> Result<SourceFile, SourceError> {
        let path = dir.join(rel);
        let text = std::fs::read_to_string(&path).map_err(|e| SourceError::Reference {
            scenario: named_by.clone(),
            field,
            named: rel.to_string(),
            path: path.display().to_string(),
            why: e.to_string(),
        })?;
        Ok(SourceFile {
            path: rel.to_string(),
            text,
        })
    };
    Ok(Sources {
        scenario: SourceFile {
            path: scenario_path,
            text,
        },
        database: load("database", &refs.database)?,
        robot: load("robot", &refs.robot)?,
        skills: load("skills", &refs.skills)?,
        demo_csv: refs
            .demo_csv
            .as_deref()
            .map(|p| load("demo.csv", p))
            .transpose()?,
    })
}
