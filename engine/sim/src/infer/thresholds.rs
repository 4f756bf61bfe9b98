//! Every threshold of the contact detector (`pik`) and the hold detector (`grip`), in one
//! place, each with its unit and its reasoning. None is fitted to a demonstration: each is an
//! estimate of a physical quantity (a hand's size, a human motion's duration, a marker's
//! offset) or of the noise the recording itself shows (the `NOISE_K` multiple of the σ each
//! recording is measured to have). Windows are seconds, so 10–60 Hz recordings are treated
//! alike. This module holds numbers only; it must not compute anything.

// ---- contact (ψ of the bare hand, φ between objects): pik.rs ----

/// Radius of the hand capsule (m; half a hand's thickness, estimate).
pub const HAND_RADIUS_M: f64 = 0.02;
/// The hand's region of interest (m; estimate: about 1.5 hand lengths).
pub const ROI_RADIUS_M: f64 = 0.15;
/// Contact thresholds: a floor, a fraction of the object's scale, the multiple of the measured
/// noise, and the hysteresis width (estimates, not tuned to a demonstrator: see module doc).
pub const BASE_M: f64 = 0.005;
pub const SIZE_FRACTION: f64 = 0.1;
pub const NOISE_K: f64 = 3.0;
pub const HYST_M: f64 = 0.01;
/// Smoothing windows (s): a median against outliers, then a mean against jitter.
pub const MEDIAN_S: f64 = 0.1;
pub const MEAN_S: f64 = 0.2;
/// Minimum dwell of a contact state (s): a human contact lasts longer.
pub const DWELL_S: f64 = 0.2;
/// Closest a held tool's centroid may be to the hand for the line between them to give the
/// tool's direction (m; estimate: nearer, a few millimetres of noise turn it by tens of degrees,
/// and a tool held in a fist need not point along the index finger).
pub const TOOL_DIR_MIN_M: f64 = 0.04;
/// Flips closer than this are one keypoint (s).
pub const MERGE_S: f64 = 0.2;
/// A φ flip of a held object this close to its grasp or release is part of picking it up or
/// putting it down (the lift-off, the set-down, and the change of its shape model from lying to
/// held), not a keypoint of its own (s; the keypoint tolerance of the evaluation).
pub const PICK_S: f64 = 0.3;
/// How far the mean of markers on an object's surface may lie off its shape's centre, as a
/// fraction of its largest extent (estimate: markers on one side of a body shift their mean by
/// about a tenth of its size). Added to the contact thresholds of a `centroids = "markers"`
/// recording.
pub const MARKER_CENTROID_FRACTION: f64 = 0.1;

// ---- holding (grasp and release): grip.rs ----

/// Near the hand: on below, off above (m, beyond the object's grip radius; estimates: a
/// grasping hand's fingers reach about 5 cm beyond the wrist–tip line, markers sit on the back
/// of the hand).
pub const NEAR_ON_M: f64 = 0.06;
pub const NEAR_OFF_M: f64 = 0.10;
/// An object moving faster than this is carried (m/s; a hand carrying something moves at
/// 0.1–1 m/s, marker noise at rest is below 0.01 m/s).
pub const V_MOVING_M_PER_S: f64 = 0.05;
/// A carried object's distances to the hand change by less than this fraction of its own
/// displacement (estimate: a rigid hold keeps them exactly; marker noise and a regrip change
/// them by millimetres against centimetres of travel; an object the hand passes or the other
/// hand carries changes them by about its displacement).
pub const CO_MOTION_FRACTION: f64 = 0.5;
/// Lowest onset speed of a grasp (m/s).
pub const V_ONSET_M_PER_S: f64 = 0.015;
/// How far the hand must move off the object at rest to have let go (m).
pub const RELEASE_SEPARATION_M: f64 = 0.012;
/// Half window of the central-difference speed (s).
pub const SPEED_HALF_S: f64 = 0.1;
