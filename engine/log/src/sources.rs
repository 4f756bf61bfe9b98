//! Reads a scenario and every file it names (database, robot, skills, recorded demo) into
//! [`Sources`], the texts a model compiles from and a log attaches. Paths in a scenario are
//! relative to the scenario file's folder. Every error names the file that failed.

use std::path::{Path, PathBuf};

use lfd_core::scenario::{references, ScenarioError, SourceFile, Sources};

/// A source that could not be read.
#[derive(Debug, thiserror::Error)]
pub enum SourceError {
    #[error("{path}: {source}")]
    Read {
        path: String,
        source: std::io::Error,
    },
    #[error("{0}")]
    Scenario(#[from] ScenarioError),
}

fn read(path: &Path) -> Result<String, SourceError> {
    std::fs::read_to_string(path).map_err(|source| SourceError::Read {
        path: path.display().to_string(),
        source,
    })
}

/// Loads a scenario and its references.
pub fn load_sources(scenario: &Path) -> Result<Sources, SourceError> {
    let scenario_path = scenario.display().to_string();
    let text = read(scenario)?;
    let refs = references(&scenario_path, &text)?;
    let dir: PathBuf = scenario.parent().map(Path::to_path_buf).unwrap_or_default();
    let load = |rel: &str| -> Result<SourceFile, SourceError> {
        Ok(SourceFile {
            path: rel.to_string(),
            text: read(&dir.join(rel))?,
        })
    };
    Ok(Sources {
        scenario: SourceFile {
            path: scenario_path,
            text,
        },
        database: load(&refs.database)?,
        robot: load(&refs.robot)?,
        skills: load(&refs.skills)?,
        demo_csv: refs.demo_csv.as_deref().map(load).transpose()?,
    })
}
