//! The KIT Bimanual Manipulation Dataset's take CSV, as far as `import` needs it: the header's
//! marker and object columns, and each frame's marker and centroid positions in the file's
//! units (centimetres, the dataset's table-centred frame, z up). It owns the format's
//! conventions (`L_`/`R_` markers, `obj_<name>_x|_y|_z`, a first frame repeated at t = 0);
//! it must not place objects or infer anything.

use std::collections::BTreeMap;

use anyhow::{bail, Context as _};

/// The markers of each arm, as the dataset names them, with the Kinect v2 joint each maps to
/// (the `[demo.columns]` map that the written scenario carries).
pub const MARKERS: [(&str, &str); 5] = [
    ("wrist", "Wrist"),
    ("hand", "Hand"),
    ("handtip", "HandTip"),
    ("elbow", "Elbow"),
    ("shoulder", "Shoulder"),
];

/// Largest take read (bytes): a 10 Hz take of a few minutes is well under 1 MB.
pub const MAX_TAKE_BYTES: u64 = 64 << 20;

/// One frame: its time and every marker and centroid it has (None: not tracked in this row).
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    pub t_s: f64,
    /// `L_hand`, `R_shoulder`, … → position (file units).
    pub markers: BTreeMap<String, [f64; 3]>,
    /// Per object of [`Take::objects`], its centroid (file units).
    pub objects: Vec<Option<[f64; 3]>>,
}

/// A take: its object names in header order and its frames (strictly increasing time).
#[derive(Debug, Clone, PartialEq)]
pub struct Take {
    pub objects: Vec<String>,
    /// The marker groups the header has (`L_wrist`, …), sorted.
    pub markers: Vec<String>,
    pub frames: Vec<Frame>,
}

impl Take {
    /// A marker's position at frame k.
    pub fn marker(&self, k: usize, name: &str) -> Option<[f64; 3]> {
        self.frames.get(k)?.markers.get(name).copied()
    }
}

/// What a column of the header is.
enum Column {
    Time,
    Marker(String, usize),
    Object(usize, usize),
    Ignored,
}

fn axis(s: &str) -> Option<(&str, usize)> {
    ["_x", "_y", "_z"]
        .iter()
        .enumerate()
        .find_map(|(i, suf)| s.strip_suffix(suf).map(|g| (g, i)))
}

fn classify(file: &str, col: &str, objects: &mut Vec<String>) -> anyhow::Result<Column> {
    if col == "t_s" {
        return Ok(Column::Time);
    }
    if col == "frame" || col.starts_with("label_") {
        return Ok(Column::Ignored);
    }
    if let Some((group, a)) = axis(col) {
        if let Some(name) = group.strip_prefix("obj_") {
            let i = match objects.iter().position(|o| o == name) {
                Some(i) => i,
                None => {
                    objects.push(name.to_string());
                    objects.len() - 1
                }
            };
            return Ok(Column::Object(i, a));
        }
        let marker = group
            .strip_prefix("L_")
            .or_else(|| group.strip_prefix("R_"))
            .filter(|m| MARKERS.iter().any(|(k, _)| k == m));
        if marker.is_some() {
            return Ok(Column::Marker(group.to_string(), a));
        }
    }
    let known: Vec<String> = MARKERS.iter().map(|(m, _)| m.to_string()).collect();
    bail!(
        "{file}:1: column `{col}`: unknown column (a KIT take has `frame`, `t_s`, \
         `L_<marker>_x|_y|_z` and `R_<marker>_x|_y|_z` with marker one of {}, \
         `obj_<name>_x|_y|_z` and `label_L`, `label_R`)",
        known.join(", ")
    )
}

/// Reads a take from its text; `file` names it in errors (`file:line: …`).
pub fn parse(file: &str, text: &str) -> anyhow::Result<Take> {
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty());
    let Some((_, header)) = lines.next() else {
        bail!("{file}: empty file: a KIT take starts with a header line (`frame,t_s,L_wrist_x,…`)");
    };
    let mut objects = Vec::new();
    let cols: Vec<Column> = header
        .split(',')
        .map(|c| classify(file, c.trim(), &mut objects))
        .collect::<anyhow::Result<_>>()?;
    if !cols.iter().any(|c| matches!(c, Column::Time)) {
        bail!("{file}:1: no `t_s` column: every frame needs its time in seconds");
    }
    let mut frames: Vec<Frame> = Vec::new();
    for (i, line) in lines {
        let line_no = i + 1;
        let cells: Vec<&str> = line.split(',').collect();
        if cells.len() != cols.len() {
            bail!(
                "{file}:{line_no}: {} cells, the header has {} columns",
                cells.len(),
                cols.len()
            );
        }
        let frame = parse_row(file, line_no, header, &cols, &cells, objects.len())?;
        // The dataset repeats its first frame at t = 0 in some takes: a row whose time does
        // not increase is that copy.
        if frames.last().is_some_and(|f| frame.t_s <= f.t_s) {
            continue;
        }
        frames.push(frame);
    }
    if frames.len() < 2 {
        bail!(
            "{file}: {} frame(s): a take needs at least two",
            frames.len()
        );
    }
    let mut markers: Vec<String> = cols
        .iter()
        .filter_map(|c| match c {
            Column::Marker(g, _) => Some(g.clone()),
            _ => None,
        })
        .collect();
    markers.sort();
    markers.dedup();
    Ok(Take {
        objects,
        markers,
        frames,
    })
}

fn parse_row(
    file: &str,
    line_no: usize,
    header: &str,
    cols: &[Column],
    cells: &[&str],
    n_objects: usize,
) -> anyhow::Result<Frame> {
    let names: Vec<&str> = header.split(',').collect();
    let mut t_s = f64::NAN;
    let mut markers: BTreeMap<String, [f64; 3]> = BTreeMap::new();
    let mut partial: BTreeMap<String, [Option<f64>; 3]> = BTreeMap::new();
    let mut objs: Vec<[Option<f64>; 3]> = vec![[None; 3]; n_objects];
    for ((col, cell), name) in cols.iter().zip(cells).zip(&names) {
        let cell = cell.trim();
        if matches!(col, Column::Ignored) {
            continue;
        }
        // An empty cell or NaN is a sample the tracker lost.
        let v: Option<f64> = if cell.is_empty() || cell.eq_ignore_ascii_case("nan") {
            None
        } else {
            let v: f64 = cell.parse().with_context(|| {
                format!(
                    "{file}:{line_no}: column `{}`: `{cell}` is not a number",
                    name.trim()
                )
            })?;
            if !v.is_finite() {
                bail!(
                    "{file}:{line_no}: column `{}`: `{cell}` is not finite",
                    name.trim()
                );
            }
            Some(v)
        };
        match col {
            Column::Time => t_s = v.unwrap_or(f64::NAN),
            Column::Marker(g, a) => partial.entry(g.clone()).or_default()[*a] = v,
            Column::Object(o, a) => objs[*o][*a] = v,
            Column::Ignored => {}
        }
    }
    if !t_s.is_finite() {
        bail!("{file}:{line_no}: column `t_s`: every frame needs its time");
    }
    for (g, p) in partial {
        if let [Some(x), Some(y), Some(z)] = p {
            markers.insert(g, [x, y, z]);
        }
    }
    let objects = objs
        .into_iter()
        .map(|p| match p {
            [Some(x), Some(y), Some(z)] => Some([x, y, z]),
            _ => None,
        })
        .collect();
    Ok(Frame {
        t_s,
        markers,
        objects,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_repeated_first_frame_is_skipped_and_objects_keep_header_order() {
        let text = "frame,t_s,R_hand_x,R_hand_y,R_hand_z,obj_b_x,obj_b_y,obj_b_z,obj_a_x,obj_a_y,obj_a_z,label_R\n\
                    0,0.0,1,2,3,4,5,6,7,8,9,Idle\n0,0.0,1,2,3,4,5,6,7,8,9,Idle\n1,0.1,1,2,3,,5,6,7,8,9,Idle\n";
        let t = parse("t.csv", text).unwrap();
        assert_eq!(t.objects, ["b", "a"]);
        assert_eq!(t.frames.len(), 2);
        assert_eq!(t.frames[1].objects[0], None);
        assert_eq!(t.frames[1].objects[1], Some([7.0, 8.0, 9.0]));
        assert_eq!(t.marker(0, "R_hand"), Some([1.0, 2.0, 3.0]));
    }

    #[test]
    fn an_unknown_marker_names_the_file_and_the_column() {
        let e = parse("t.csv", "t_s,R_knee_x\n0,1\n")
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("t.csv:1: column `R_knee_x`: unknown column"),
            "{e}"
        );
        let e = parse("t.csv", "t_s,R_hand_x\n0,1\n0.1,x\n")
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("t.csv:3: column `R_hand_x`: `x` is not a number"),
            "{e}"
        );
    }
}
