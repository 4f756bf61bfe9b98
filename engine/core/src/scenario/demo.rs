//! The demonstration part of a scenario: a synthetic demonstrator script (rendered through the
//! Kinect model by lfd-sim) or a recorded CSV (parsed here, pure). This module owns the schema;
//! it never renders, reads files or draws noise.

use serde::{Deserialize, Serialize};

use crate::types::Vec3;

/// Where the demonstration comes from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "source", rename_all = "snake_case", deny_unknown_fields)]
pub enum DemoSpec {
    Synthetic(SyntheticDemo),
    Recorded { csv: String },
}

/// Noise of the Kinect v2 model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct KinectNoise {
    /// Hand jitter standard deviation range (metres); each run draws one value in it.
    #[serde(default = "default_hand_jitter")]
    pub hand_jitter_m: [f64; 2],
    /// Probability that a frame's skeleton is untracked.
    #[serde(default = "default_dropout")]
    pub dropout_probability: f64,
    /// Object centroid noise (1σ, metres).
    #[serde(default = "default_object_noise")]
    pub object_noise_m: f64,
}

fn default_hand_jitter() -> [f64; 2] {
    [0.005, 0.015]
}
fn default_dropout() -> f64 {
    0.02
}
fn default_object_noise() -> f64 {
    0.003
}

impl Default for KinectNoise {
    fn default() -> Self {
        KinectNoise {
            hand_jitter_m: default_hand_jitter(),
            dropout_probability: default_dropout(),
            object_noise_m: default_object_noise(),
        }
    }
}

/// What the demonstrator does in one step of the script.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DemoAction {
    /// Move the hand to `to_m` (relative to `object`'s centroid, or world if none).
    Move,
    /// Close the hand on `object` (it then moves with the hand).
    Grasp,
    /// Open the hand (the held object stays where it is).
    Release,
    /// Stroke a held tool along `object`'s surface to `to_m` (peeling).
    Stroke,
    /// Hold still.
    Pause,
}

/// One step of the demonstrator script.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DemoStep {
    pub action: DemoAction,
    #[serde(default)]
    pub object: Option<String>,
    #[serde(default)]
    pub to_m: Option<Vec3>,
    pub duration_s: f64,
}

/// A synthetic demonstration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SyntheticDemo {
    #[serde(default)]
    pub noise: KinectNoise,
    /// The hand's start position (world).
    pub start_hand_m: Vec3,
    /// An object held from the start (a tool already in the hand).
    #[serde(default)]
    pub holding: Option<String>,
    pub steps: Vec<DemoStep>,
}
