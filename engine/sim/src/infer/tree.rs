//! The skill classifier (paper §III-A): a CART decision tree over the paper's segment features
//! — ψ, φ, u(Ẋ), u(Ẏ), the previous class and the object — learned from labelled segments of
//! real and synthetic demonstrations (`scenarios/skills/skills.csv`, format below), plus the
//! parser of that file. It owns the feature encoding, the training and the prediction; it must
//! not compute features or read files.
//!
//! Why our own CART rather than linfa-trees or smartcore: every feature is categorical (the
//! previous class has 12 values with no order, the object's class dozens), so the natural split
//! is "feature = value" against the rest; both crates split numeric thresholds over an
//! encoding, pull in ndarray and a BLAS-shaped dependency tree, and do not document their
//! tie-breaking, which decides the tree when two splits gain equally. Here the training is exact
//! and deterministic: Gini gain, splits tried in feature order then value order, the first best
//! kept, depth at most [`MAX_DEPTH`], a node of fewer than [`MIN_SPLIT`] segments a leaf, a
//! leaf's class the majority (ties: the lower `Skill` index).
//!
//! Examples file: comment lines start with `#`; the header is
//! `demo,psi,phi,u_x,u_y,prev,object_class,skill`; one row per labelled segment, values only.
//! `demo` names the demonstration the segment comes from (leave-one-demonstration-out
//! evaluation groups by it); binary features are 0/1; `prev` is `none` or a skill name;
//! `object_class` is a database class name or `none`. A class the examples never name is an
//! unseen value at prediction: it follows every split's "other" branch.

use lfd_core::types::Skill;

/// Feature names, in the tree's order.
pub const FEATURES: [&str; 6] = ["psi", "phi", "u_x", "u_y", "prev", "object_class"];
/// The examples file's header.
pub const HEADER: &str = "demo,psi,phi,u_x,u_y,prev,object_class,skill";
/// Deepest split (a bound on what six categorical features can say without memorising).
pub const MAX_DEPTH: usize = 8;
/// Nodes with fewer labelled segments are leaves.
pub const MIN_SPLIT: usize = 2;

/// The features of one segment.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Features {
    pub psi: bool,
    pub phi: bool,
    pub u_x: bool,
    pub u_y: bool,
    pub prev: Option<Skill>,
    /// The segment's object's class (None: no object).
    pub class: Option<String>,
}

/// The object classes the examples name, sorted: their codes are 1 + position (0: none).
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Vocabulary {
    pub classes: Vec<String>,
}

impl Vocabulary {
    /// Code of a class: 0 none, 1.. known, `len + 1` unseen.
    pub fn code(&self, class: Option<&str>) -> u8 {
        match class {
            None => 0,
            // `parse_examples` admits at most MAX_CLASSES, so every code fits; saturate
            // rather than wrap for a vocabulary built by hand.
            Some(c) => match self.classes.binary_search_by(|k| k.as_str().cmp(c)) {
                Ok(i) => u8::try_from(1 + i).unwrap_or(u8::MAX),
                Err(_) => u8::try_from(1 + self.classes.len()).unwrap_or(u8::MAX),
            },
        }
    }

    /// The name of a class code.
    pub fn name(&self, code: u8) -> &str {
        match code {
            0 => "none",
            c => self
                .classes
                .get(c as usize - 1)
                .map_or("(unseen)", |s| s.as_str()),
        }
    }
}

impl Features {
    /// The encoded vector.
    pub fn encode(&self, vocab: &Vocabulary) -> [u8; 6] {
        [
            self.psi as u8,
            self.phi as u8,
            self.u_x as u8,
            self.u_y as u8,
            self.prev.map_or(0, |s| 1 + s.index()),
            vocab.code(self.class.as_deref()),
        ]
    }
}

/// One labelled segment.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Example {
    pub demo: String,
    pub x: [u8; 6],
    pub skill: Skill,
    /// 1-based line in the examples file.
    pub line: usize,
}

/// A problem with the examples file.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ExamplesError {
    #[error("{file}: no header line (expected `{HEADER}`)")]
    Empty { file: String },
    #[error("{file}:{line}: header must be `{HEADER}`, got `{got}`")]
    Header {
        file: String,
        line: usize,
        got: String,
    },
    #[error("{file}:{line}: {got} fields but the header has 8")]
    FieldCount {
        file: String,
        line: usize,
        got: usize,
    },
    #[error("{file}:{line}: column `{column}`: `{value}` is not one of: {allowed}")]
    BadValue {
        file: String,
        line: usize,
        column: String,
        value: String,
        allowed: String,
    },
    #[error("{file}: no labelled segment: the classifier learns from examples")]
    NoExamples { file: String },
    #[error("{file}: {count} labelled segments; at most {max}")]
    TooMany {
        file: String,
        count: usize,
        max: usize,
    },
    /// Class codes are one byte (0 none, 1.. the classes, one more for an unseen class).
    #[error("{file}: {count} object classes; at most {MAX_CLASSES} (their codes are one byte)")]
    TooManyClasses { file: String, count: usize },
}

/// Most object classes the examples may name: codes 1..=254, 255 for an unseen class.
pub const MAX_CLASSES: usize = u8::MAX as usize - 1;

/// Most labelled segments a file may hold (every loop over them is bounded).
pub const MAX_EXAMPLES: usize = 100_000;

fn skill_names() -> String {
    Skill::ALL
        .iter()
        .map(|s| s.name())
        .collect::<Vec<_>>()
        .join(", ")
}

/// Parses the examples and their class vocabulary.
pub fn parse_examples(file: &str, text: &str) -> Result<(Vec<Example>, Vocabulary), ExamplesError> {
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim()))
        .filter(|(_, l)| !l.is_empty() && !l.starts_with('#'));
    let Some((hl, header)) = lines.next() else {
        return Err(ExamplesError::Empty { file: file.into() });
    };
    let got: Vec<&str> = header.split(',').map(str::trim).collect();
    if got.join(",") != HEADER {
        return Err(ExamplesError::Header {
            file: file.into(),
            line: hl,
            got: header.into(),
        });
    }
    let rows: Vec<(usize, Vec<&str>)> = lines
        .map(|(n, l)| (n, l.split(',').map(str::trim).collect()))
        .collect();
    if rows.len() > MAX_EXAMPLES {
        return Err(ExamplesError::TooMany {
            file: file.into(),
            count: rows.len(),
            max: MAX_EXAMPLES,
        });
    }
    let mut classes: Vec<String> = rows
        .iter()
        .filter_map(|(_, f)| f.get(6).filter(|c| **c != "none").map(|c| c.to_string()))
        .collect();
    classes.sort();
    classes.dedup();
    if classes.len() > MAX_CLASSES {
        return Err(ExamplesError::TooManyClasses {
            file: file.into(),
            count: classes.len(),
        });
    }
    let vocab = Vocabulary { classes };
    let mut out = Vec::with_capacity(rows.len());
    for (line, f) in rows {
        out.push(parse_row(file, line, &f, &vocab)?);
    }
    if out.is_empty() {
        return Err(ExamplesError::NoExamples { file: file.into() });
    }
    Ok((out, vocab))
}

fn parse_row(
    file: &str,
    line: usize,
    f: &[&str],
    vocab: &Vocabulary,
) -> Result<Example, ExamplesError> {
    if f.len() != 8 {
        return Err(ExamplesError::FieldCount {
            file: file.into(),
            line,
            got: f.len(),
        });
    }
    let bad = |column: &str, value: &str, allowed: String| ExamplesError::BadValue {
        file: file.into(),
        line,
        column: column.into(),
        value: value.into(),
        allowed,
    };
    let mut x = [0u8; 6];
    for c in 0..4 {
        x[c] = match f[1 + c] {
            "0" => 0,
            "1" => 1,
            v => return Err(bad(FEATURES[c], v, "0, 1".into())),
        };
    }
    x[4] = match f[5] {
        "none" => 0,
        v => match Skill::from_name(v) {
            Some(s) => 1 + s.index(),
            None => return Err(bad("prev", v, format!("none, {}", skill_names()))),
        },
    };
    x[5] = vocab.code((f[6] != "none").then_some(f[6]));
    let Some(skill) = Skill::from_name(f[7]) else {
        return Err(bad("skill", f[7], skill_names()));
    };
    if f[0].is_empty() {
        return Err(bad("demo", "", "a demonstration name".into()));
    }
    Ok(Example {
        demo: f[0].to_string(),
        x,
        skill,
        line,
    })
}

/// A node of the tree.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Node {
    Leaf(Skill),
    /// `x[feature] == value` goes to `yes`, else `no` (indices into the node list).
    Split {
        feature: u8,
        value: u8,
        yes: u32,
        no: u32,
    },
}

/// A trained tree.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Tree {
    pub nodes: Vec<Node>,
}

fn gini(counts: &[u32]) -> f64 {
    let n: u32 = counts.iter().sum();
    if n == 0 {
        return 0.0;
    }
    let n = n as f64;
    1.0 - counts
        .iter()
        .map(|c| (*c as f64 / n) * (*c as f64 / n))
        .sum::<f64>()
}

fn counts(ex: &[&Example]) -> Vec<u32> {
    let mut c = vec![0u32; Skill::ALL.len()];
    for e in ex {
        c[e.skill.index() as usize] += 1;
    }
    c
}

fn majority(ex: &[&Example]) -> Skill {
    let c = counts(ex);
    let best = c.iter().copied().max().unwrap_or(0);
    Skill::ALL[c.iter().position(|v| *v == best).unwrap_or(0)]
}

/// The best split of a node's examples: (gain, feature, value), None when nothing gains.
fn best_split(ex: &[&Example]) -> Option<(f64, u8, u8)> {
    let parent = gini(&counts(ex));
    let mut best: Option<(f64, u8, u8)> = None;
    for f in 0..6u8 {
        let mut values: Vec<u8> = ex.iter().map(|e| e.x[f as usize]).collect();
        values.sort_unstable();
        values.dedup();
        for v in values {
            let (yes, no): (Vec<&Example>, Vec<&Example>) =
                ex.iter().partition(|e| e.x[f as usize] == v);
            if yes.is_empty() || no.is_empty() {
                continue;
            }
            let n = ex.len() as f64;
            let child = (yes.len() as f64 / n) * gini(&counts(&yes))
                + (no.len() as f64 / n) * gini(&counts(&no));
            let gain = parent - child;
            if gain > 1e-12 && best.is_none_or(|(g, _, _)| gain > g + 1e-12) {
                best = Some((gain, f, v));
            }
        }
    }
    best
}

impl Tree {
    /// CART (module doc).
    pub fn train(examples: &[Example]) -> Tree {
        let mut nodes: Vec<Node> = vec![Node::Leaf(Skill::Approach)];
        // (node index, depth, its examples); an explicit stack bounds the recursion.
        let mut stack: Vec<(usize, usize, Vec<&Example>)> = vec![(0, 0, examples.iter().collect())];
        while let Some((at, depth, ex)) = stack.pop() {
            nodes[at] = Node::Leaf(majority(&ex));
            if depth >= MAX_DEPTH || ex.len() < MIN_SPLIT {
                continue;
            }
            let Some((_, f, v)) = best_split(&ex) else {
                continue;
            };
            let (yes, no): (Vec<&Example>, Vec<&Example>) =
                ex.iter().partition(|e| e.x[f as usize] == v);
            let (yi, ni) = (nodes.len(), nodes.len() + 1);
            nodes.push(Node::Leaf(majority(&yes)));
            nodes.push(Node::Leaf(majority(&no)));
            nodes[at] = Node::Split {
                feature: f,
                value: v,
                yes: yi as u32,
                no: ni as u32,
            };
            stack.push((ni, depth + 1, no));
            stack.push((yi, depth + 1, yes));
        }
        Tree { nodes }
    }

    /// The class of a feature vector and the nodes it passed (the decision path).
    pub fn explain(&self, x: &[u8; 6]) -> (Skill, Vec<usize>) {
        let mut at = 0usize;
        let mut path = Vec::new();
        for _ in 0..=self.nodes.len() {
            path.push(at);
            match self.nodes.get(at) {
                Some(Node::Leaf(s)) => return (*s, path),
                Some(Node::Split {
                    feature,
                    value,
                    yes,
                    no,
                }) => {
                    at = if x[*feature as usize] == *value {
                        *yes as usize
                    } else {
                        *no as usize
                    };
                }
                None => break,
            }
        }
        (Skill::Approach, path)
    }

    /// The class of a feature vector.
    pub fn predict(&self, x: &[u8; 6]) -> Skill {
        self.explain(x).0
    }

    /// Depth of the tree (a leaf alone: 0).
    pub fn depth(&self) -> usize {
        let mut best = 0;
        let mut stack = vec![(0usize, 0usize)];
        while let Some((at, d)) = stack.pop() {
            best = best.max(d);
            if let Some(Node::Split { yes, no, .. }) = self.nodes.get(at) {
                stack.push((*yes as usize, d + 1));
                stack.push((*no as usize, d + 1));
            }
        }
        best
    }

    /// The tree as indented text, one node a line (`psi = 1?`, `-> approach`): what a log
    /// attaches so that a replay can say why a segment got its skill.
    pub fn render(&self, vocab: &Vocabulary) -> String {
        let value = |f: u8, v: u8| -> String {
            match f {
                4 if v == 0 => "none".into(),
                4 => Skill::ALL
                    .get(v as usize - 1)
                    .map_or("?".into(), |s| s.name().to_string()),
                5 => vocab.name(v).to_string(),
                _ => v.to_string(),
            }
        };
        let mut out = String::new();
        let mut stack = vec![(0usize, 0usize, String::new())];
        while let Some((at, d, label)) = stack.pop() {
            let pad = "  ".repeat(d);
            match self.nodes.get(at) {
                Some(Node::Leaf(s)) => out.push_str(&format!("{pad}{label}-> {}\n", s.name())),
                Some(Node::Split {
                    feature,
                    value: v,
                    yes,
                    no,
                }) => {
                    let f = FEATURES[*feature as usize];
                    out.push_str(&format!("{pad}{label}{f} = {}?\n", value(*feature, *v)));
                    stack.push((*no as usize, d + 1, "no: ".into()));
                    stack.push((*yes as usize, d + 1, "yes: ".into()));
                }
                None => {}
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rows(body: &str) -> String {
        format!("# c\n{HEADER}\n{body}")
    }

    #[test]
    fn learns_a_separable_set_deterministically() {
        let text = rows(
            "a,0,1,0,0,none,cucumber,approach\n\
             a,1,1,0,0,approach,cucumber,move_with_contact\n\
             a,0,1,1,1,move_with_contact,cucumber,retract\n\
             b,0,1,0,0,none,apple,approach\n\
             b,1,1,0,0,approach,apple,grasp\n",
        );
        let (ex, vocab) = parse_examples("s.csv", &text).unwrap();
        assert_eq!(vocab.classes, vec!["apple", "cucumber"]);
        let a = Tree::train(&ex);
        assert_eq!(a, Tree::train(&ex));
        for e in &ex {
            assert_eq!(a.predict(&e.x), e.skill, "line {}", e.line);
        }
        assert!(a.depth() <= MAX_DEPTH);
        let r = a.render(&vocab);
        assert!(r.contains("-> grasp"), "{r}");
        // An unseen class follows the "other" branches.
        let f = Features {
            psi: false,
            phi: true,
            u_x: false,
            u_y: false,
            prev: None,
            class: Some("tablespoon".into()),
        };
        assert_eq!(a.predict(&f.encode(&vocab)), Skill::Approach);
    }

    #[test]
    fn conflicting_labels_take_the_majority_and_bad_values_name_the_line() {
        let text = rows(
            "a,1,0,0,0,none,cup,scoop\n\
             b,1,0,0,0,none,cup,scoop\n\
             c,1,0,0,0,none,cup,transport\n",
        );
        let (ex, _) = parse_examples("s.csv", &text).unwrap();
        assert_eq!(Tree::train(&ex).predict(&ex[2].x), Skill::Scoop);
        let e = parse_examples("s.csv", &rows("a,1,0,0,2,none,cup,scoop\n"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("s.csv:3: column `u_y`: `2`"), "{e}");
        let e = parse_examples("s.csv", &rows("a,1,0,0,0,none,cup,pour\n"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("column `skill`: `pour`"), "{e}");
        let e = parse_examples("s.csv", &rows("")).unwrap_err().to_string();
        assert!(e.contains("no labelled segment"), "{e}");
    }

    #[test]
    fn more_classes_than_a_byte_codes_are_refused_not_wrapped() {
        let body = |n: usize| -> String {
            (0..n)
                .map(|i| format!("a,0,1,0,0,none,class{i:03},approach\n"))
                .collect()
        };
        let (_, vocab) = parse_examples("s.csv", &rows(&body(MAX_CLASSES))).unwrap();
        assert_eq!(vocab.code(Some("class253")), 254);
        assert_eq!(vocab.code(Some("unseen")), 255);
        let e = parse_examples("s.csv", &rows(&body(MAX_CLASSES + 1)))
            .unwrap_err()
            .to_string();
        assert_eq!(
            e,
            "s.csv: 255 object classes; at most 254 (their codes are one byte)"
        );
    }
}
