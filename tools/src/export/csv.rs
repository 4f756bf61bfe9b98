//! `export --csv DIR`: one CSV file per event type (`world_stepped.csv`, `wrench_sampled.csv`,
//! `q_updated.csv`, …; a log channel such as `/exec/skill` carries two event types with
//! different fields, so each type gets its own file), each with a header row, plus
//! `index.csv` (file, topic, event, rows, first and last seq) and `log.csv` (where the log
//! ends, and whether it was truncated). Every data row is one event: the rows of all files add
//! up to the log's event count. Snapshots are not events and are not exported.
//!
//! Columns: `seq`, `sim_time_ns`, `sim_time_s`, then the event's fields flattened from its serde
//! form — nested structs as `parent.field`, vectors of three as `name_x_unit`/`_y_`/`_z_`
//! (`contact_force_x_n`), joint vectors by joint name (`q_right_s0_rad`, `tau_nm` →
//! `tau_right_s0_nm`), the hand's fingers as `finger_f1_rad` and `tactile_f1_proximal_n`, an
//! enum as its variant name in one column with the variant's fields beside it
//! (`change` = `CellsPeeled`, `change.cells`), an absent optional value as an empty cell, and
//! every variable-length list (skeleton joints, cell indices, the policy's steps) as one JSON
//! text cell. Units are those of the field names (DESIGN's naming rule); joint vectors without
//! a unit in their name are radians (`q`, `desired_q`, …) or rad/s (`qd`); the controller's
//! feedback error `error` keeps no unit (joint space for trajectory skills). The header of a
//! file is the union of the columns of its rows (two passes over the log; within a struct the
//! fields are in alphabetical order, as serde_json orders them, a column first seen later is
//! appended),
//! so a field that is sometimes absent still has its column. Numbers are written in their
//! shortest round-trip form; text cells with a comma, a quote or a newline are quoted
//! (RFC 4180). It only reads the log.

use std::collections::BTreeMap;
use std::io::Write as _;
use std::path::{Path, PathBuf};

use lfd_core::types::{DOF, NS_PER_S};
use lfd_core::Envelope;
use lfd_log::LogReader;
use serde_json::Value;

use super::{io_err, snake_case, truncation_of, ExportError, Written};
use crate::output::{write_file, Staged};

/// Joint vectors among the event fields (named by joint in the columns).
const JOINT_KEYS: [&str; 10] = [
    "q",
    "qd",
    "tau_applied_nm",
    "tau_nm",
    "error",
    "error_filtered",
    "desired_q",
    "phase_start_q",
    "start_q",
    "transfer_q",
];

/// Unit suffixes recognised at the end of a field name, longest first.
const UNITS: [&str; 13] = [
    "_m_per_s",
    "_rad_per_s",
    "_n_per_m",
    "_log10_pa",
    "_nm",
    "_ns",
    "_hz",
    "_pa",
    "_rad",
    "_n",
    "_m",
    "_s",
    "_j",
];

/// Units of the `Vec3` fields (positions, forces, torques, velocities).
const VECTOR_UNITS: [&str; 5] = ["_m", "_n", "_nm", "_m_per_s", "_rad_per_s"];

/// Splits `contact_force_n` into (`contact_force`, `_n`); a unit-less joint vector gets its
/// implied unit (`q` → `_rad`).
fn split_unit(key: &str) -> (&str, &str) {
    match key {
        "q" | "desired_q" | "phase_start_q" | "start_q" | "transfer_q" => return (key, "_rad"),
        "qd" => return (key, "_rad_per_s"),
        _ => {}
    }
    for u in UNITS {
        if let Some(base) = key.strip_suffix(u) {
            if !base.is_empty() {
                return (base, u);
            }
        }
    }
    (key, "")
}

/// Column naming context: the arm's joint names.
#[derive(Debug, Clone)]
pub struct Columns {
    joints: [String; DOF],
}

impl Columns {
    /// Joint columns named after `joint_names` (the URDF's movable joints, in chain order).
    pub fn new(joint_names: [String; DOF]) -> Columns {
        Columns {
            joints: joint_names,
        }
    }

    /// Joint columns named `j0` … `j6` (when the log's URDF cannot be read).
    pub fn numbered() -> Columns {
        Columns {
            joints: std::array::from_fn(|i| format!("j{i}")),
        }
    }

    /// The flattened `(column, text)` cells of one event (the `seq` and time columns first).
    pub fn row(&self, env: &Envelope) -> Result<Vec<(String, String)>, String> {
        let v = serde_json::to_value(&env.event).map_err(|e| e.to_string())?;
        let mut out = vec![
            ("seq".to_string(), env.seq.to_string()),
            ("sim_time_ns".to_string(), env.sim_time_ns.to_string()),
            ("sim_time_s".to_string(), seconds(env.sim_time_ns)),
        ];
        // The payload of the externally tagged `Event` enum.
        let body = match &v {
            Value::Object(m) if m.len() == 1 => m.values().next().cloned().unwrap_or(Value::Null),
            other => other.clone(),
        };
        match &body {
            Value::Object(m) => {
                for (k, x) in m {
                    self.flatten("", k, x, &mut out);
                }
            }
            other => self.flatten("", "value", other, &mut out),
        }
        Ok(out)
    }

    fn flatten(&self, prefix: &str, key: &str, v: &Value, out: &mut Vec<(String, String)>) {
        let name = if prefix.is_empty() {
            key.to_string()
        } else {
            format!("{prefix}.{key}")
        };
        match v {
            Value::Null => out.push((name, String::new())),
            Value::Bool(b) => out.push((name, b.to_string())),
            Value::Number(n) => out.push((name, n.to_string())),
            Value::String(s) => out.push((name, escape(s))),
            Value::Array(items) => self.flatten_array(prefix, key, &name, items, out),
            Value::Object(m) => {
                let variant = (m.len() == 1)
                    .then(|| m.iter().next())
                    .flatten()
                    .filter(|(k, _)| k.as_bytes().first().is_some_and(u8::is_ascii_uppercase));
                match variant {
                    // An externally tagged enum variant with data: the variant's name in the
                    // column, its fields beside it.
                    Some((variant, inner)) => {
                        out.push((name.clone(), escape(variant)));
                        match inner {
                            Value::Object(fields) => {
                                for (k, x) in fields {
                                    self.flatten(&name, k, x, out);
                                }
                            }
                            other => self.flatten(&name, "value", other, out),
                        }
                    }
                    None => {
                        for (k, x) in m {
                            self.flatten(&name, k, x, out);
                        }
                    }
                }
            }
        }
    }

    fn flatten_array(
        &self,
        prefix: &str,
        key: &str,
        name: &str,
        items: &[Value],
        out: &mut Vec<(String, String)>,
    ) {
        let numeric = items.iter().all(Value::is_number);
        let col = |base: &str, part: &str, unit: &str| {
            let c = format!("{base}_{part}{unit}");
            if prefix.is_empty() {
                c
            } else {
                format!("{prefix}.{c}")
            }
        };
        let cells: Option<Vec<String>> = if !numeric {
            None
        } else if key == "model_digest" {
            let hex: String = items
                .iter()
                .map(|x| format!("{:02x}", x.as_u64().unwrap_or(0)))
                .collect();
            out.push((name.to_string(), hex));
            return;
        } else if items.len() == DOF && JOINT_KEYS.contains(&key) {
            let (base, unit) = split_unit(key);
            Some(self.joints.iter().map(|j| col(base, j, unit)).collect())
        } else if key == "finger_rad" && items.len() == 3 {
            Some(
                (1..=3)
                    .map(|f| col("finger", &format!("f{f}"), "_rad"))
                    .collect(),
            )
        } else if key == "tactile_n" && items.len() == 9 {
            let mut v = Vec::with_capacity(9);
            for f in 1..=3 {
                for cell in ["proximal", "middle", "distal"] {
                    v.push(col("tactile", &format!("f{f}_{cell}"), "_n"));
                }
            }
            Some(v)
        } else if items.len() == 3 && VECTOR_UNITS.contains(&split_unit(key).1) {
            // A `Vec3` field (every one has a length, force or velocity unit in its name);
            // a variable-length list that happens to hold three numbers does not.
            let (base, unit) = split_unit(key);
            Some(["x", "y", "z"].iter().map(|a| col(base, a, unit)).collect())
        } else {
            None
        };
        match cells {
            Some(cols) => {
                for (c, x) in cols.into_iter().zip(items) {
                    out.push((c, x.to_string()));
                }
            }
            None => out.push((
                name.to_string(),
                escape(&serde_json::to_string(items).unwrap_or_default()),
            )),
        }
    }
}

/// Integer nanoseconds as exact decimal seconds (`22.15`, not `22.150000000000002`).
fn seconds(t_ns: u64) -> String {
    let frac = t_ns % NS_PER_S;
    if frac == 0 {
        return format!("{}", t_ns / NS_PER_S);
    }
    let s = format!("{}.{frac:09}", t_ns / NS_PER_S);
    s.trim_end_matches('0').to_string()
}

/// One CSV field: quoted (RFC 4180) when it holds a comma, a quote or a line break. Text
/// cells are escaped when they are made; numbers never need it.
fn escape(s: &str) -> String {
    if s.bytes().any(|b| matches!(b, b',' | b'"' | b'\n' | b'\r')) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// Appends one CSV line of already escaped fields.
fn push_line<'a>(out: &mut String, cells: impl IntoIterator<Item = &'a str>) {
    for (i, c) in cells.into_iter().enumerate() {
        if i > 0 {
            out.push(',');
        }
        out.push_str(c);
    }
    out.push('\n');
}

/// One CSV line of raw text fields.
fn line(cells: impl IntoIterator<Item = impl AsRef<str>>) -> String {
    let cells: Vec<String> = cells.into_iter().map(|c| escape(c.as_ref())).collect();
    let mut s = String::new();
    push_line(&mut s, cells.iter().map(String::as_str));
    s
}

/// The row's columns are exactly `columns`, in order (the common case: skips the lookups).
fn same_shape(row: &[(String, String)], columns: &[String]) -> bool {
    row.len() == columns.len() && row.iter().zip(columns).all(|((c, _), k)| c == k)
}

/// The columns of one event type.
#[derive(Debug, Default)]
struct Table {
    topic: &'static str,
    columns: Vec<String>,
    index: BTreeMap<String, usize>,
    rows: u64,
    first_seq: u64,
    last_seq: u64,
}

fn encode_err(dir: &Path, env: &Envelope, message: String) -> ExportError {
    ExportError::Encode {
        file: dir.display().to_string(),
        what: format!("event {} as CSV", env.event.name()),
        seq: env.seq,
        message,
    }
}

/// Writes one CSV per event type of `reader` into `dir` (created if needed), plus
/// `index.csv` and `log.csv`.
pub fn export_csv(reader: &LogReader, cols: &Columns, dir: &Path) -> Result<Written, ExportError> {
    std::fs::create_dir_all(dir).map_err(io_err(dir, "creating the output directory"))?;
    let mut tables: BTreeMap<&'static str, Table> = BTreeMap::new();
    let mut written = Written::nothing_yet(Vec::new(), truncation_of(reader));
    let has_events = reader.toc().last_seq.is_some();
    // Pass 1: the columns of every event type (the union over its rows, first-seen order).
    if has_events {
        for env in reader.events_from(0)? {
            let env = env?;
            let row = cols.row(&env).map_err(|m| encode_err(dir, &env, m))?;
            let t = tables.entry(env.event.name()).or_default();
            if t.rows == 0 {
                t.topic = env.event.channel().topic();
                t.first_seq = env.seq;
            }
            t.rows += 1;
            t.last_seq = env.seq;
            if same_shape(&row, &t.columns) {
                continue;
            }
            for (c, _) in row {
                if !t.index.contains_key(&c) {
                    t.index.insert(c.clone(), t.columns.len());
                    t.columns.push(c);
                }
            }
        }
    }
    // Pass 2: the rows.
    // Each file is staged beside its path and renamed into place only after every file is
    // whole: a failure leaves the folder as it was.
    let mut files: BTreeMap<&'static str, (PathBuf, Staged)> = BTreeMap::new();
    for (name, t) in &tables {
        let path = dir.join(format!("{}.csv", snake_case(name)));
        let mut w = Staged::create(&path).map_err(io_err(&path, "creating"))?;
        w.write_all(line(&t.columns).as_bytes())
            .map_err(io_err(&path, "writing the header"))?;
        files.insert(name, (path, w));
    }
    if has_events {
        let mut cells: Vec<String> = Vec::new();
        let mut text = String::new();
        for env in reader.events_from(0)? {
            let env = env?;
            let name = env.event.name();
            let (Some(t), Some((path, w))) = (tables.get(name), files.get_mut(name)) else {
                return Err(encode_err(
                    dir,
                    &env,
                    "the event was not seen in the first pass over the log (the log changed while it was read?)".into(),
                ));
            };
            let row = cols.row(&env).map_err(|m| encode_err(dir, &env, m))?;
            text.clear();
            if same_shape(&row, &t.columns) {
                push_line(&mut text, row.iter().map(|(_, x)| x.as_str()));
            } else {
                cells.clear();
                cells.resize(t.columns.len(), String::new());
                for (c, x) in row {
                    if let Some(&i) = t.index.get(&c) {
                        cells[i] = x;
                    }
                }
                push_line(&mut text, cells.iter().map(String::as_str));
            }
            w.write_all(text.as_bytes())
                .map_err(io_err(path, "writing"))?;
            written.events += 1;
            written.records += 1;
            written.last_seq = Some(env.seq);
            written.last_sim_time_ns = env.sim_time_ns;
        }
    }
    for (_, (path, w)) in files {
        w.commit()
            .map_err(io_err(&path, "syncing and renaming the finished file"))?;
        written.files.push(path);
    }
    let index_path = dir.join("index.csv");
    let mut index = line(["file", "topic", "event", "rows", "first_seq", "last_seq"]);
    for (name, t) in &tables {
        index.push_str(&line([
            format!("{}.csv", snake_case(name)),
            t.topic.to_string(),
            name.to_string(),
            t.rows.to_string(),
            t.first_seq.to_string(),
            t.last_seq.to_string(),
        ]));
    }
    write_file(&index_path, index.as_bytes()).map_err(io_err(&index_path, "writing"))?;
    written.files.push(index_path);
    let log_path = dir.join("log.csv");
    let mut log = line([
        "log",
        "events",
        "last_seq",
        "last_sim_time_ns",
        "truncated",
        "note",
    ]);
    log.push_str(&line([
        reader.name().to_string(),
        written.events.to_string(),
        written.last_seq.map_or(String::new(), |s| s.to_string()),
        written.last_sim_time_ns.to_string(),
        written.truncated.is_some().to_string(),
        written.truncated.clone().unwrap_or_default(),
    ]));
    write_file(&log_path, log.as_bytes()).map_err(io_err(&log_path, "writing"))?;
    written.files.push(log_path);
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::*;
    use lfd_core::event::{ObjectChange, ObjectChanged, SkillEnded, SkillOutcome, WorldStepped};
    use lfd_core::types::FailureReason;
    use lfd_core::Event;

    fn cols() -> Columns {
        Columns::new(std::array::from_fn(|i| format!("right_{i}")))
    }

    fn names(row: &[(String, String)]) -> Vec<&str> {
        row.iter().map(|(c, _)| c.as_str()).collect()
    }

    #[test]
    fn vectors_joints_and_units_get_named_columns() {
        let env = Envelope {
            seq: 7,
            sim_time_ns: 1_500_000,
            event: Event::WorldStepped(WorldStepped {
                q: [0.1; DOF],
                qd: [0.0; DOF],
                tau_applied_nm: [1.0; DOF],
                contact_force_n: [0.0, 0.0, 2.5],
                normal_force_n: 2.5,
                in_contact: true,
                blade_engaged: false,
                tool_in_world_m: [0.7, -0.4, -0.1],
                contact_object: Some(1),
                held_object_in_world_m: [0.7, -0.4, -0.1],
                finger_rad: [0.0; 3],
                tactile_n: [0.0; 9],
                hand_velocity_m_per_s: [0.0; 3],
                hand_angular_velocity_rad_per_s: [0.0; 3],
            }),
        };
        let row = cols().row(&env).unwrap();
        let n = names(&row);
        for want in [
            "seq",
            "sim_time_ns",
            "sim_time_s",
            "q_right_0_rad",
            "qd_right_6_rad_per_s",
            "tau_applied_right_3_nm",
            "contact_force_z_n",
            "normal_force_n",
            "tool_in_world_x_m",
            "contact_object",
            "finger_f2_rad",
            "tactile_f3_distal_n",
            "hand_angular_velocity_y_rad_per_s",
        ] {
            assert!(n.contains(&want), "no column {want} in {n:?}");
        }
        let get = |c: &str| row.iter().find(|(k, _)| k == c).unwrap().1.clone();
        assert_eq!(get("seq"), "7");
        assert_eq!(get("sim_time_s"), "0.0015");
        assert_eq!(get("contact_force_z_n"), "2.5");
        assert_eq!(get("in_contact"), "true");
    }

    #[test]
    fn enums_become_a_variant_column_and_lists_json_text() {
        let env = Envelope {
            seq: 1,
            sim_time_ns: 0,
            event: Event::ObjectChanged(ObjectChanged {
                object: 1,
                change: ObjectChange::CellsPeeled {
                    cells: vec![3, 4, 5],
                },
            }),
        };
        let row = cols().row(&env).unwrap();
        assert!(
            row.contains(&("change".into(), "CellsPeeled".into())),
            "{row:?}"
        );
        assert!(
            row.contains(&("change.cells".into(), "\"[3,4,5]\"".into())),
            "{row:?}"
        );
        let env = Envelope {
            seq: 2,
            sim_time_ns: 0,
            event: Event::SkillEnded(SkillEnded {
                skill_index: 3,
                outcome: SkillOutcome::Failed(FailureReason::Damage),
                ticks: 10,
            }),
        };
        let row = cols().row(&env).unwrap();
        assert!(
            row.contains(&("outcome".into(), "Failed".into())),
            "{row:?}"
        );
        assert!(
            row.contains(&("outcome.value".into(), "damage".into())),
            "{row:?}"
        );
    }

    #[test]
    fn fields_are_quoted_only_when_needed() {
        assert_eq!(line(["a", "b,c", "d\"e"]), "a,\"b,c\",\"d\"\"e\"\n");
        assert_eq!(seconds(22_150_000_000), "22.15");
        assert_eq!(seconds(3_000_000_000), "3");
        assert_eq!(seconds(1_500_000), "0.0015");
        assert_eq!(split_unit("contact_force_n"), ("contact_force", "_n"));
        assert_eq!(
            split_unit("hand_velocity_m_per_s"),
            ("hand_velocity", "_m_per_s")
        );
        assert_eq!(split_unit("tau_nm"), ("tau", "_nm"));
        assert_eq!(split_unit("error"), ("error", ""));
    }
}
