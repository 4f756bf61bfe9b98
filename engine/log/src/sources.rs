//! Reads a scenario and every file it names (database, robot, skills, recorded demo) into
//! [`Sources`], the texts a model compiles from and a log attaches, and assembles them back
//! from a log's attachments (the roles `lfd.run` names, in the writer's order: one assembly for
//! the reader and for resume). Paths in a scenario are relative to the scenario file's folder.
//! Every error names the file that failed. Every file is read under a size cap
//! ([`MAX_SOURCE_BYTES`]), a recorded demonstration under a row cap ([`MAX_DEMO_ROWS`]).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use lfd_core::scenario::{references, ScenarioError, SourceFile, Sources};

use crate::error::{LogError, Place};
use crate::meta::RUN_METADATA;
use crate::writer::ROLES;

/// A source that could not be read.
#[derive(Debug, thiserror::Error)]
pub enum SourceError {
    /// The scenario itself could not be read (`hint`: the scenarios beside a missing one).
    #[error("{path}: cannot read: {why}{hint}")]
    Read {
        path: String,
        why: String,
        hint: String,
    },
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

/// The largest source file read (a scenario, database, robot, skills or demo file). The
/// largest real one is a few tens of kB; the bound keeps a scenario that names a huge file or
/// a device (`/dev/zero`) from exhausting memory before anything can say what is wrong.
pub const MAX_SOURCE_BYTES: u64 = 64 << 20;

/// The most data rows of a recorded demonstration CSV: an hour at 240 Hz is 864,000 rows; a
/// longer file is refused with its count before it is parsed.
pub const MAX_DEMO_ROWS: usize = 1_000_000;

/// Reads a text file of at most `cap` bytes; a larger file (or an endless device) is an error
/// saying so, read no further than one byte past the cap.
pub fn read_capped(path: &Path, cap: u64) -> std::io::Result<String> {
    use std::io::Read as _;
    let mut text = String::new();
    std::fs::File::open(path)?
        .take(cap + 1)
        .read_to_string(&mut text)?;
    if text.len() as u64 > cap {
        return Err(std::io::Error::other(format!(
            "larger than the {} MiB a source file may have (a device, or the wrong file?)",
            cap >> 20
        )));
    }
    Ok(text)
}

/// Refuses a recorded demonstration of more than [`MAX_DEMO_ROWS`] rows.
fn check_rows(text: &str) -> Result<(), String> {
    let rows = text.lines().count().saturating_sub(1);
    if rows > MAX_DEMO_ROWS {
        return Err(format!(
            "{rows} data rows, more than the {MAX_DEMO_ROWS} a recorded demonstration may have"
        ));
    }
    Ok(())
}

fn read(path: &Path) -> Result<String, SourceError> {
    // The io::Error is kept as text, not as a `source`, so the message is printed once.
    read_capped(path, MAX_SOURCE_BYTES).map_err(|e| SourceError::Read {
        path: path.display().to_string(),
        hint: if e.kind() == std::io::ErrorKind::NotFound {
            scenarios_beside(path)
        } else {
            String::new()
        },
        why: e.to_string(),
    })
}

/// For a scenario path that does not exist (a typo): the scenarios in its folder, so the user
/// can pick the one they meant. A `.toml` file counts when it names its sources as a scenario
/// does (the object database beside them does not).
fn scenarios_beside(path: &Path) -> String {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let Ok(entries) = std::fs::read_dir(&dir) else {
        return format!("; the folder {}/ does not exist either", dir.display());
    };
    let mut names: Vec<String> = entries
        .filter_map(Result::ok)
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .filter(|p| {
            std::fs::read_to_string(p)
                .is_ok_and(|t| references(&p.display().to_string(), &t).is_ok())
        })
        .filter_map(|p| p.file_name().map(|n| n.to_string_lossy().into_owned()))
        .collect();
    names.sort();
    if names.is_empty() {
        format!("; {}/ holds no scenario", dir.display())
    } else {
        format!(
            "; the scenarios in {}/ are {}",
            dir.display(),
            names.join(", ")
        )
    }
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
        let refused = |why: String| SourceError::Reference {
            scenario: named_by.clone(),
            field,
            named: rel.to_string(),
            path: path.display().to_string(),
            why,
        };
        let text = read_capped(&path, MAX_SOURCE_BYTES).map_err(|e| refused(e.to_string()))?;
        if field == "demo.csv" {
            check_rows(&text).map_err(refused)?;
        }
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

/// Sources with every file empty (filled role by role).
pub(crate) fn empty_sources() -> Sources {
    let f = || SourceFile {
        path: String::new(),
        text: String::new(),
    };
    Sources {
        scenario: f(),
        database: f(),
        robot: f(),
        skills: f(),
        demo_csv: None,
    }
}

/// The source roles `lfd.run` names (`source.<role>` = the path), in the writer's role order.
pub(crate) fn named_roles(run_map: &BTreeMap<String, String>) -> Vec<(&'static str, &String)> {
    ROLES
        .iter()
        .filter_map(|r| run_map.get(&format!("source.{r}")).map(|p| (*r, p)))
        .collect()
}

/// Why an attachment cannot fill the role `lfd.run` names for it.
#[derive(Debug)]
pub(crate) enum RoleMismatch {
    /// `lfd.run` names `path` as the `role` source, the attachment is `name`.
    OtherFile {
        role: &'static str,
        path: String,
        name: String,
    },
    /// The attachment `name` is not UTF-8 text.
    NotUtf8 { name: String },
}

/// Fills the named roles pairwise with the attachments (name, data), in order; the counts are
/// the caller's to check (attachments past the roles are not read).
pub(crate) fn fill_roles(
    roles: Vec<(&'static str, &String)>,
    files: Vec<(String, Vec<u8>)>,
) -> Result<Sources, RoleMismatch> {
    let mut out = empty_sources();
    for ((role, path), (name, data)) in roles.into_iter().zip(files) {
        if *path != name {
            return Err(RoleMismatch::OtherFile {
                role,
                path: path.clone(),
                name,
            });
        }
        let Ok(text) = String::from_utf8(data) else {
            return Err(RoleMismatch::NotUtf8 { name });
        };
        let sf = SourceFile { path: name, text };
        match role {
            "scenario" => out.scenario = sf,
            "database" => out.database = sf,
            "robot" => out.robot = sf,
            "skills" => out.skills = sf,
            _ => out.demo_csv = Some(sf),
        }
    }
    Ok(out)
}

/// Matches a complete log's attachments (in file order) to the source roles `lfd.run` names.
pub(crate) fn assemble_sources(
    file: &str,
    run_map: &BTreeMap<String, String>,
    files: Vec<(String, Vec<u8>)>,
) -> Result<Sources, LogError> {
    let roles = named_roles(run_map);
    if roles.len() != files.len() || roles.len() < 4 {
        return Err(LogError::corrupt(
            file,
            Place::Metadata(RUN_METADATA.into()),
            format!(
                "`lfd.run` names {} source files, the log attaches {}",
                roles.len(),
                files.len()
            ),
        ));
    }
    fill_roles(roles, files).map_err(|e| match e {
        RoleMismatch::OtherFile { role, path, name } => LogError::corrupt(
            file,
            Place::Attachment(name),
            format!("`lfd.run` names `{path}` as the {role} source here"),
        ),
        RoleMismatch::NotUtf8 { name } => {
            LogError::corrupt(file, Place::Attachment(name), "not UTF-8 text")
        }
    })
}
