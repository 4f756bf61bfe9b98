//! A partial demonstration (issue 28): a recording of one stroke, in the format of a recorded
//! demonstration (`scenarios/README.md`: metres, the arm's base frame, the scene's object
//! ids), read and inferred with the demonstration's own inference (keypoints, segments, the
//! decision tree). Its `move_with_contact` segment's trajectory is what replaces the policy's
//! stroke. This module owns that re-inference; it reads no file (the caller hands it the text)
//! and it proposes no event.

use lfd_core::scenario::csv::{self, CsvError};
use lfd_core::scenario::recording::RecordingFormat;
use lfd_core::types::{Skill, Vec3};

use crate::infer::InferError;
use crate::pipeline::Sim;

/// Why a partial demonstration gives no stroke.
#[derive(Debug, thiserror::Error)]
pub enum PartialError {
    #[error("partial demonstration {0}")]
    Csv(Box<CsvError>),
    #[error("partial demonstration {path}: {source}")]
    Infer {
        path: String,
        source: Box<InferError>,
    },
    #[error(
        "partial demonstration {path}: the inference found no move_with_contact segment in it \
         (its segments: {found}); record the stroke from before the tool touches the object to \
         after it leaves it, the tool in the hand throughout"
    )]
    NoStroke { path: String, found: String },
}

/// What the inference made of a partial demonstration.
#[derive(Debug, Clone, PartialEq)]
pub struct PartialStroke {
    pub frames: u32,
    /// The `move_with_contact` segment's Xᵢ (hand relative to the object's centroid).
    pub relative_trajectory_m: Vec<Vec3>,
}

/// Infers the stroke of the recording `text` (named `path` in errors) for `sim`'s scene.
pub fn infer_stroke(sim: &Sim, path: &str, text: &str) -> Result<PartialStroke, PartialError> {
    let model = &sim.model;
    let rec = csv::parse_with(path, text, &model.objects, &RecordingFormat::default())
        .map_err(|e| PartialError::Csv(Box::new(e)))?;
    let plan = crate::demo::DemoPlan::from_recording(path.to_string(), &rec);
    let demo = plan.perceive_all(model.seed);
    let inf = crate::infer::infer(model, &sim.infer, &demo).map_err(|e| PartialError::Infer {
        path: path.to_string(),
        source: Box::new(e),
    })?;
    let stroke = inf
        .segments
        .iter()
        .filter(|s| s.skill == Skill::MoveWithContact)
        .max_by_key(|s| s.relative_trajectory_m.len());
    match stroke {
        Some(s) => Ok(PartialStroke {
            frames: demo.frame_count,
            relative_trajectory_m: s.relative_trajectory_m.clone(),
        }),
        None => Err(PartialError::NoStroke {
            path: path.to_string(),
            found: inf
                .segments
                .iter()
                .map(|s| s.skill.to_string())
                .collect::<Vec<_>>()
                .join(", "),
        }),
    }
}
