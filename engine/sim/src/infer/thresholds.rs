//! Every threshold of the contact detector (`pik`) and the hold detector (`grip`), in one
//! place, each with its unit and its reasoning. None is fitted to a demonstration: each is an
//! estimate of a physical quantity (a hand's size, a human motion's duration, a marker's
//! offset) or of the noise the recording itself shows (the `NOISE_K` multiple of the σ each
//! recording is measured to have). Windows are seconds, so 10–60 Hz recordings are treated
//! alike. This module holds numbers only (and [`Thresholds`], the same numbers as one value a
//! study can vary); it must not compute anything.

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
/// A carried object's distance to the hand changes by less than this fraction of its own
/// displacement (estimate: a rigid hold keeps it exactly; marker noise and a regrip change it
/// by millimetres against centimetres of travel; an object the hand passes or the other hand
/// carries changes it by about its displacement).
pub const CO_MOTION_FRACTION: f64 = 0.5;
/// Lowest onset speed of a grasp (m/s).
pub const V_ONSET_M_PER_S: f64 = 0.015;
/// How far the hand must move off the object at rest to have let go (m).
pub const RELEASE_SEPARATION_M: f64 = 0.012;
/// Half window of the central-difference speed (s).
pub const SPEED_HALF_S: f64 = 0.1;

// ---- the same numbers as values ----

/// Every threshold above as a value, so that a study can vary one at a time (the
/// leave-one-take-out report of `tests/src/kit_thresholds.rs`). The inference runs on
/// [`Thresholds::DEFAULT`], which is the constants above, field by field.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Thresholds {
    pub hand_radius_m: f64,
    pub roi_radius_m: f64,
    pub base_m: f64,
    pub size_fraction: f64,
    pub noise_k: f64,
    pub hyst_m: f64,
    pub median_s: f64,
    pub mean_s: f64,
    pub dwell_s: f64,
    pub tool_dir_min_m: f64,
    pub merge_s: f64,
    pub pick_s: f64,
    pub marker_centroid_fraction: f64,
    pub near_on_m: f64,
    pub near_off_m: f64,
    pub v_moving_m_per_s: f64,
    pub co_motion_fraction: f64,
    pub v_onset_m_per_s: f64,
    pub release_separation_m: f64,
    pub speed_half_s: f64,
}

/// The names of [`Thresholds`]' fields, in [`Thresholds::get`] order (the constants' names).
pub const THRESHOLD_NAMES: [&str; 20] = [
    "HAND_RADIUS_M",
    "ROI_RADIUS_M",
    "BASE_M",
    "SIZE_FRACTION",
    "NOISE_K",
    "HYST_M",
    "MEDIAN_S",
    "MEAN_S",
    "DWELL_S",
    "TOOL_DIR_MIN_M",
    "MERGE_S",
    "PICK_S",
    "MARKER_CENTROID_FRACTION",
    "NEAR_ON_M",
    "NEAR_OFF_M",
    "V_MOVING_M_PER_S",
    "CO_MOTION_FRACTION",
    "V_ONSET_M_PER_S",
    "RELEASE_SEPARATION_M",
    "SPEED_HALF_S",
];

impl Thresholds {
    pub const DEFAULT: Thresholds = Thresholds {
        hand_radius_m: HAND_RADIUS_M,
        roi_radius_m: ROI_RADIUS_M,
        base_m: BASE_M,
        size_fraction: SIZE_FRACTION,
        noise_k: NOISE_K,
        hyst_m: HYST_M,
        median_s: MEDIAN_S,
        mean_s: MEAN_S,
        dwell_s: DWELL_S,
        tool_dir_min_m: TOOL_DIR_MIN_M,
        merge_s: MERGE_S,
        pick_s: PICK_S,
        marker_centroid_fraction: MARKER_CENTROID_FRACTION,
        near_on_m: NEAR_ON_M,
        near_off_m: NEAR_OFF_M,
        v_moving_m_per_s: V_MOVING_M_PER_S,
        co_motion_fraction: CO_MOTION_FRACTION,
        v_onset_m_per_s: V_ONSET_M_PER_S,
        release_separation_m: RELEASE_SEPARATION_M,
        speed_half_s: SPEED_HALF_S,
    };

    fn fields(&mut self) -> [&mut f64; 20] {
        [
            &mut self.hand_radius_m,
            &mut self.roi_radius_m,
            &mut self.base_m,
            &mut self.size_fraction,
            &mut self.noise_k,
            &mut self.hyst_m,
            &mut self.median_s,
            &mut self.mean_s,
            &mut self.dwell_s,
            &mut self.tool_dir_min_m,
            &mut self.merge_s,
            &mut self.pick_s,
            &mut self.marker_centroid_fraction,
            &mut self.near_on_m,
            &mut self.near_off_m,
            &mut self.v_moving_m_per_s,
            &mut self.co_motion_fraction,
            &mut self.v_onset_m_per_s,
            &mut self.release_separation_m,
            &mut self.speed_half_s,
        ]
    }

    /// Field `i` (see [`THRESHOLD_NAMES`]).
    pub fn get(&self, i: usize) -> f64 {
        *self.clone().fields()[i]
    }

    /// These thresholds with field `i` set to `v`.
    pub fn with(&self, i: usize, v: f64) -> Thresholds {
        let mut t = *self;
        *t.fields()[i] = v;
        t
    }
}

impl Default for Thresholds {
    fn default() -> Self {
        Thresholds::DEFAULT
    }
}
