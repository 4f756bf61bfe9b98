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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn resampling_keeps_the_ends_and_the_duration() {
        let xs: Vec<Vec3> = (0..61).map(|i| [i as f64 / 60.0, 0.0, 1.0]).collect();
        let ys = resample(&xs, 60.0, 30.0);
        assert_eq!(ys.len(), 31);
        assert_eq!(ys[0], xs[0]);
        assert!((ys[30][0] - 1.0).abs() < 1e-12);
        assert!((ys[15][0] - 0.5).abs() < 1e-12);
        assert_eq!(resample(&xs, 30.0, 30.0), xs);
    }
}

/// What the inference made of a partial demonstration.
#[derive(Debug, Clone, PartialEq)]
pub struct PartialStroke {
    pub frames: u32,
    /// The `move_with_contact` segment's Xᵢ (hand relative to the object's centroid).
    pub relative_trajectory_m: Vec<Vec3>,
}

/// `xs` sampled at `from_hz`, linearly interpolated at `to_hz` over the same duration.
pub fn resample(xs: &[Vec3], from_hz: f64, to_hz: f64) -> Vec<Vec3> {
    let valid = from_hz > 0.0 && to_hz > 0.0 && from_hz.is_finite() && to_hz.is_finite();
    if xs.len() < 2 || !valid || from_hz == to_hz {
        return xs.to_vec();
    }
    let duration_s = (xs.len() - 1) as f64 / from_hz;
    let n = (duration_s * to_hz).round() as usize + 1;
    (0..n)
        .map(|k| {
            let u = (k as f64 / to_hz * from_hz).min((xs.len() - 1) as f64);
            let i = (u.floor() as usize).min(xs.len() - 2);
            let w = u - i as f64;
            core::array::from_fn(|d| xs[i][d] + w * (xs[i + 1][d] - xs[i][d]))
        })
        .collect()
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
    // The skills play a segment's samples at the demonstration's frame rate: a recording of
    // another rate is resampled to it.
    let to_hz = sim.demo.started().rate_hz;
    match stroke {
        Some(s) => Ok(PartialStroke {
            frames: demo.frame_count,
            relative_trajectory_m: resample(&s.relative_trajectory_m, demo.rate_hz, to_hz),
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
