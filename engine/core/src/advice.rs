//! A coach's advice (issue 28, the paper's future work): what a person — or a script, or a
//! simulated coach — says about an attempt, as the payload of `Event::AdviceGiven` on the
//! `/coach` channel (schema version 7). This module owns the advice's vocabulary and its names;
//! it decides nothing (the learner's use of it is `lfd-sim`'s `coach` and `learn` modules).

use serde::{Deserialize, Serialize};

use crate::types::Vec3;

/// A verdict on an attempt: on its completion (`NotPeeled`), its direction (`TooLight`,
/// `TooHard`) or its performance (`Good`, `Uneven`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
pub enum CoachVerdict {
    Good,
    NotPeeled,
    TooLight,
    TooHard,
    Uneven,
}

impl CoachVerdict {
    pub const ALL: [CoachVerdict; 5] = [
        CoachVerdict::Good,
        CoachVerdict::NotPeeled,
        CoachVerdict::TooLight,
        CoachVerdict::TooHard,
        CoachVerdict::Uneven,
    ];

    /// The snake-case name a script and the terminal use.
    pub fn name(self) -> &'static str {
        match self {
            CoachVerdict::Good => "good",
            CoachVerdict::NotPeeled => "not_peeled",
            CoachVerdict::TooLight => "too_light",
            CoachVerdict::TooHard => "too_hard",
            CoachVerdict::Uneven => "uneven",
        }
    }

    /// The verdict named `name` (`too_light`, or with spaces, `too light`).
    pub fn parse(name: &str) -> Option<CoachVerdict> {
        let n = name.trim().replace([' ', '-'], "_");
        Self::ALL.into_iter().find(|v| v.name() == n)
    }
}

/// How strongly the coach says it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
pub enum Strength {
    /// Said without a strength.
    Unsaid,
    ALittle,
    ALot,
}

impl Strength {
    pub const ALL: [Strength; 3] = [Strength::Unsaid, Strength::ALittle, Strength::ALot];

    pub fn name(self) -> &'static str {
        match self {
            Strength::Unsaid => "unsaid",
            Strength::ALittle => "a_little",
            Strength::ALot => "a_lot",
        }
    }

    /// The strength named `name` (`a_lot`, or `a lot`, `lot`, `little`).
    pub fn parse(name: &str) -> Option<Strength> {
        let n = name.trim().replace([' ', '-'], "_");
        match n.as_str() {
            "little" => Some(Strength::ALittle),
            "lot" => Some(Strength::ALot),
            _ => Self::ALL.into_iter().find(|s| s.name() == n),
        }
    }
}

/// What the coach said about an attempt.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Advice {
    /// The coach was asked and gave none (Enter at the terminal, no entry in a script).
    Nothing,
    Verdict {
        verdict: CoachVerdict,
        strength: Strength,
    },
    /// A partial demonstration: a recorded stroke, re-inferred with the demonstration's own
    /// inference. The log holds what the inference made of it (the stroke's trajectory relative
    /// to its object, one sample per frame), so a replay needs no file.
    PartialDemonstration {
        /// The recording as the coach named it.
        path: String,
        /// Frames of the recording.
        frames: u32,
        /// The `move_with_contact` segment's Xᵢ (hand relative to the object's centroid).
        relative_trajectory_m: Vec<Vec3>,
    },
}

impl Advice {
    /// One line for summaries: `too_light a_lot`, `partial demonstration stroke.csv (41 frames)`.
    pub fn describe(&self) -> String {
        match self {
            Advice::Nothing => "no advice".into(),
            Advice::Verdict {
                verdict,
                strength: Strength::Unsaid,
            } => verdict.name().into(),
            Advice::Verdict { verdict, strength } => {
                format!("{} {}", verdict.name(), strength.name())
            }
            Advice::PartialDemonstration { path, frames, .. } => {
                format!("partial demonstration {path} ({frames} frames)")
            }
        }
    }
}

/// Who gave the advice.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum CoachSource {
    /// A TOML script of advice by attempt (`--coach script:FILE`, the path as written).
    Script { path: String },
    /// A person at the terminal (`--coach tty`).
    Person,
    /// The simulated coach (`--coach sim:ERROR`), who judges from the world's truth and is
    /// wrong with probability `error`.
    Simulated { error: f64 },
}

impl CoachSource {
    pub fn describe(&self) -> String {
        match self {
            CoachSource::Script { path } => format!("script {path}"),
            CoachSource::Person => "person".into(),
            CoachSource::Simulated { error } => format!("simulated coach (error {error})"),
        }
    }
}

/// The coach's advice on attempt `attempt`, given after the attempt's closing retract and
/// before its `AttemptEvaluated` (so a performance verdict shapes that attempt's reward and a
/// completion verdict its verdict); its direction and a partial demonstration shape the next.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AdviceGiven {
    pub attempt: u32,
    pub source: CoachSource,
    pub advice: Advice,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_parse_back() {
        for v in CoachVerdict::ALL {
            assert_eq!(CoachVerdict::parse(v.name()), Some(v));
        }
        for s in Strength::ALL {
            assert_eq!(Strength::parse(s.name()), Some(s));
        }
        assert_eq!(
            CoachVerdict::parse("too light"),
            Some(CoachVerdict::TooLight)
        );
        assert_eq!(Strength::parse("a lot"), Some(Strength::ALot));
        assert_eq!(CoachVerdict::parse("perfect"), None);
    }
}
