//! The skill classifier (paper §III-A): a CART decision tree over categorical segment features
//! (ψ, φ, u(Ẋ), the previous class, the object's kind, whether a tool is held), trained from the
//! labelled examples of `scenarios/skills/` (CSV, format below), plus the parser of that file.
//! It owns the feature encoding, the training and the prediction; it must not compute features.
//!
//! Why our own CART rather than linfa-trees or smartcore: every feature is categorical (the
//! previous class has 12 values with no order), so the natural split is "feature = value"
//! against the rest; both crates split numeric thresholds over an encoding, pull in ndarray and
//! a BLAS-shaped dependency tree, and do not document their tie-breaking, which decides the tree
//! when two splits gain equally. Here the training is exact and deterministic: Gini gain, splits
//! tried in feature order then value order, the first best kept; nodes are split until pure.
//!
//! Examples file: comment lines start with `#`; the header is
//! `psi,phi,u_x,prev,object_kind,tool,skill`. A field is a value, `a|b|c` (one example per
//! alternative) or `*` (one example per possible value). Binary features are 0/1; `prev` is
//! `none` or a skill name; `object_kind` is `produce`, `tool`, `container`, `fixture` or `none`.
//! Two examples with equal features and different skills are an error naming both lines; so is
//! a skill of `Skill::ALL` without an example.

use lfd_core::scenario::objects::ObjectKind;
use lfd_core::types::Skill;

/// Feature names, in the tree's order.
pub const FEATURES: [&str; 6] = ["psi", "phi", "u_x", "prev", "object_kind", "tool"];
/// Object kinds as the classifier sees them (index = value).
pub const KINDS: [&str; 5] = ["none", "produce", "tool", "container", "fixture"];

/// Number of values of each feature.
const CARD: [u8; 6] = [2, 2, 2, 1 + Skill::ALL.len() as u8, KINDS.len() as u8, 2];

/// The features of one segment.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Features {
    pub psi: bool,
    pub phi: bool,
    pub u_x: bool,
    pub prev: Option<Skill>,
    pub kind: Option<ObjectKind>,
    pub tool: bool,
}

/// Classifier value of an object kind.
pub fn kind_value(k: Option<ObjectKind>) -> u8 {
    match k {
        None => 0,
        Some(ObjectKind::Produce) => 1,
        Some(ObjectKind::Tool) => 2,
        Some(ObjectKind::Container) => 3,
        Some(ObjectKind::Fixture) => 4,
    }
}

impl Features {
    /// The encoded vector.
    pub fn encode(&self) -> [u8; 6] {
        [
            self.psi as u8,
            self.phi as u8,
            self.u_x as u8,
            self.prev.map_or(0, |s| 1 + s.index()),
            kind_value(self.kind),
            self.tool as u8,
        ]
    }
}

/// One labelled example (expanded).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Example {
    pub x: [u8; 6],
    pub skill: Skill,
    /// 1-based line in the examples file.
    pub line: usize,
}

/// A problem with the examples file.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ExamplesError {
    #[error("{file}: no header line (expected `{}`)", FEATURES.join(",") + ",skill")]
    Empty { file: String },
    #[error("{file}:{line}: header must be `{expected}`, got `{got}`")]
    Header {
        file: String,
        line: usize,
        expected: String,
        got: String,
    },
    #[error("{file}:{line}: {got} fields but the header has 7")]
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
    #[error("{file}:{line}: contradicts line {other}: the same features are labelled `{skill}` here and `{other_skill}` there")]
    Conflict {
        file: String,
        line: usize,
        other: usize,
        skill: Skill,
        other_skill: Skill,
    },
    #[error(
        "{file}: no example of skill `{skill}`: the classifier must know every a-priori skill"
    )]
    MissingSkill { file: String, skill: Skill },
    #[error("{file}: the tree does not reproduce the example of line {line} (a bug)")]
    NotReproduced { file: String, line: usize },
}

fn allowed_values(column: usize) -> Vec<String> {
    match column {
        0..=2 | 5 => vec!["0".into(), "1".into()],
        3 => std::iter::once("none".to_string())
            .chain(Skill::ALL.iter().map(|s| s.name().to_string()))
            .collect(),
        4 => KINDS.iter().map(|s| s.to_string()).collect(),
        _ => Skill::ALL.iter().map(|s| s.name().to_string()).collect(),
    }
}

/// Parses and expands the examples.
pub fn parse_examples(file: &str, text: &str) -> Result<Vec<Example>, ExamplesError> {
    let expected = FEATURES.join(",") + ",skill";
    let mut lines = text.lines().enumerate().map(|(i, l)| (i + 1, l.trim()));
    let (hl, header) = loop {
        match lines.next() {
            None => return Err(ExamplesError::Empty { file: file.into() }),
            Some((_, l)) if l.is_empty() || l.starts_with('#') => continue,
            Some(x) => break x,
        }
    };
    let got: Vec<&str> = header.split(',').map(str::trim).collect();
    if got.join(",") != expected {
        return Err(ExamplesError::Header {
            file: file.into(),
            line: hl,
            expected,
            got: header.into(),
        });
    }
    let mut out: Vec<Example> = Vec::new();
    for (line, l) in lines {
        if l.is_empty() || l.starts_with('#') {
            continue;
        }
        let fields: Vec<&str> = l.split(',').map(str::trim).collect();
        if fields.len() != 7 {
            return Err(ExamplesError::FieldCount {
                file: file.into(),
                line,
                got: fields.len(),
            });
        }
        let mut choices: Vec<Vec<u8>> = Vec::with_capacity(6);
        for (c, field) in fields.iter().take(6).enumerate() {
            let allowed = allowed_values(c);
            let vals: Vec<u8> = if *field == "*" {
                (0..CARD[c]).collect()
            } else {
                let mut v = Vec::new();
                for alt in field.split('|').map(str::trim) {
                    match allowed.iter().position(|a| a == alt) {
                        Some(i) => v.push(i as u8),
                        None => {
                            return Err(ExamplesError::BadValue {
                                file: file.into(),
                                line,
                                column: FEATURES[c].into(),
                                value: alt.into(),
                                allowed: allowed.join(", "),
                            })
                        }
                    }
                }
                v
            };
            choices.push(vals);
        }
        let Some(skill) = Skill::from_name(fields[6]) else {
            return Err(ExamplesError::BadValue {
                file: file.into(),
                line,
                column: "skill".into(),
                value: fields[6].into(),
                allowed: allowed_values(6).join(", "),
            });
        };
        // Cartesian product, in lexicographic order.
        let mut idx = [0usize; 6];
        loop {
            let mut x = [0u8; 6];
            for c in 0..6 {
                x[c] = choices[c][idx[c]];
            }
            if let Some(o) = out.iter().find(|e| e.x == x) {
                if o.skill != skill {
                    return Err(ExamplesError::Conflict {
                        file: file.into(),
                        line,
                        other: o.line,
                        skill,
                        other_skill: o.skill,
                    });
                }
            } else {
                out.push(Example { x, skill, line });
            }
            let mut c = 5;
            loop {
                idx[c] += 1;
                if idx[c] < choices[c].len() {
                    break;
                }
                idx[c] = 0;
                if c == 0 {
                    break;
                }
                c -= 1;
            }
            if idx.iter().all(|i| *i == 0) {
                break;
            }
        }
    }
    for s in Skill::ALL {
        if !out.iter().any(|e| e.skill == s) {
            return Err(ExamplesError::MissingSkill {
                file: file.into(),
                skill: s,
            });
        }
    }
    Ok(out)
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

impl Tree {
    /// CART: Gini, categorical one-vs-rest splits, deterministic tie-breaking, split to purity.
    pub fn train(examples: &[Example]) -> Tree {
        let mut nodes: Vec<Node> = vec![Node::Leaf(Skill::Approach)];
        // (node index, its examples); an explicit stack bounds the recursion.
        let mut stack: Vec<(usize, Vec<&Example>)> = vec![(0, examples.iter().collect())];
        while let Some((at, ex)) = stack.pop() {
            let c = counts(&ex);
            let parent = gini(&c);
            if parent == 0.0 || ex.is_empty() {
                nodes[at] = Node::Leaf(majority(&ex));
                continue;
            }
            let mut best: Option<(f64, u8, u8)> = None;
            for f in 0..6u8 {
                for v in 0..CARD[f as usize] {
                    let (yes, no): (Vec<&Example>, Vec<&Example>) =
                        ex.iter().partition(|e| e.x[f as usize] == v);
                    if yes.is_empty() || no.is_empty() {
                        continue;
                    }
                    let n = ex.len() as f64;
                    let child = (yes.len() as f64 / n) * gini(&counts(&yes))
                        + (no.len() as f64 / n) * gini(&counts(&no));
                    let gain = parent - child;
                    if best.is_none_or(|(g, _, _)| gain > g + 1e-12) {
                        best = Some((gain, f, v));
                    }
                }
            }
            let Some((_, f, v)) = best else {
                nodes[at] = Node::Leaf(majority(&ex));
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
            stack.push((ni, no));
            stack.push((yi, yes));
        }
        Tree { nodes }
    }

    /// The class of a feature vector.
    pub fn predict(&self, x: &[u8; 6]) -> Skill {
        let mut at = 0usize;
        for _ in 0..=self.nodes.len() {
            match self.nodes.get(at) {
                Some(Node::Leaf(s)) => return *s,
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
        Skill::Approach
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
}

#[cfg(test)]
mod tests {
    use super::*;

    const HEAD: &str = "psi,phi,u_x,prev,object_kind,tool,skill\n";

    fn all_skills_rows() -> String {
        // One distinct example per skill, by the previous class.
        let mut s = String::from(HEAD);
        for (i, sk) in Skill::ALL.iter().enumerate() {
            let prev = if i == 0 {
                "none".to_string()
            } else {
                Skill::ALL[i - 1].name().to_string()
            };
            s.push_str(&format!("0,0,0,{prev},none,0,{}\n", sk.name()));
        }
        s
    }

    #[test]
    fn trains_to_purity_and_is_deterministic() {
        let mut text = all_skills_rows();
        text.push_str("1,*,*,*,produce,1,move_with_contact\n");
        let ex = parse_examples("s.csv", &text).unwrap();
        let a = Tree::train(&ex);
        let b = Tree::train(&ex);
        assert_eq!(a, b);
        for e in &ex {
            assert_eq!(a.predict(&e.x), e.skill, "line {}", e.line);
        }
    }

    #[test]
    fn conflicts_and_bad_values_name_the_lines() {
        let mut text = all_skills_rows();
        text.push_str("0,0,0,none,none,0,retract\n");
        let e = parse_examples("s.csv", &text).unwrap_err().to_string();
        assert!(e.starts_with("s.csv:13: contradicts line 2"), "{e}");
        let bad = format!("{HEAD}0,0,0,none,bucket,0,approach\n");
        let e = parse_examples("s.csv", &bad).unwrap_err().to_string();
        assert!(e.contains("s.csv:2: column `object_kind`: `bucket`"), "{e}");
        let e = parse_examples("s.csv", &format!("{HEAD}0,0,0,none,none,0,approach\n"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("no example of skill `grasp`"), "{e}");
    }
}
