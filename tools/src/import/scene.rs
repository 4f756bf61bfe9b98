//! The scene of a take: where each object is at the first frame it is tracked, in the arm's
//! base frame, resting on what is under it. It owns the frame map of an imported take (the
//! demonstrator's facing turned to the robot's +x, the anchor object put in front of the arm,
//! the take's table on the robot's table) and the support rule; it must not infer contacts or
//! choose the task.
//!
//! Support, judged at each object's first tracked position, lowest object first: an object
//! rests on the highest object below it whose footprint (the database's shape, unturned) is
//! under its centroid — a cutting board under its footprint only, a bottle under its lid — or
//! else on the table. It is placed with its bottom on that support's top. An object whose
//! bottom is more than [`REST_GAP_M`] above its support while a hand reaches it is held at the
//! first frame and stays where it is. An object of the generic class gets its height from the
//! gap between its centroid and its support (twice it), and its radius from the closest a hand
//! comes to its centroid during the take (less the hand's radius; at most half its height).

use lfd_core::scenario::objects::{ObjectClass, ObjectKind, Shape};
use lfd_sim::infer::geometry::V3;
use lfd_sim::infer::grip::reach_m;
use lfd_sim::infer::thresholds::NEAR_ON_M;

use super::kit::Take;

/// The robot's table top (m, base frame): the default scenario's board stands on it.
pub const TABLE_TOP_Z_M: f64 = -0.17;
/// Where the anchor object (the task's target) is put on the table (m, base frame x, y): in
/// front of the right arm, where the default scenario's cucumber lies.
pub const ANCHOR_XY_M: [f64; 2] = [0.65, -0.30];
/// An object whose bottom is this far above what is under it does not lie on it (m; estimate:
/// a marker centroid lies off a body's centre by about a tenth of its size, under 3 cm for a
/// kitchen object).
pub const REST_GAP_M: f64 = 0.03;
/// A generic object's estimated height is kept in this range (m): from a coin to a pot.
pub const GENERIC_HEIGHT_M: (f64, f64) = (0.02, 0.40);
/// The hand capsule's radius, for the table estimate (m; as the contact detector's).
use lfd_sim::infer::thresholds::HAND_RADIUS_M;

/// A frame map from the file to the base frame: `R_z(rotate_z_rad)·(scale·p) + translate_m`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrameMap {
    pub scale: f64,
    pub rotate_z_rad: f64,
    pub translate_m: [f64; 3],
}

impl FrameMap {
    fn turn(&self, p: [f64; 3]) -> V3 {
        let (s, c) = (libm::sin(self.rotate_z_rad), libm::cos(self.rotate_z_rad));
        let q = [p[0] * self.scale, p[1] * self.scale, p[2] * self.scale];
        V3::new(c * q[0] - s * q[1], s * q[0] + c * q[1], q[2])
    }

    pub fn apply(&self, p: [f64; 3]) -> V3 {
        self.turn(p) + V3::from(self.translate_m)
    }
}

/// One placed object.
#[derive(Debug, Clone, PartialEq)]
pub struct Placed {
    pub position_m: V3,
    /// The generic class's estimated extents.
    pub size_m: Option<[f64; 3]>,
    /// What it rests on: `table`, an object's name, or `held`.
    pub support: String,
}

/// An object's first tracked position (file units) and frame.
pub fn first_seen(take: &Take, o: usize) -> Option<(usize, [f64; 3])> {
    take.frames
        .iter()
        .enumerate()
        .find_map(|(k, f)| f.objects[o].map(|p| (k, p)))
}

/// The demonstrator's facing in the file (rad), from the shoulder markers (recording.rs's
/// estimate, so the scene and the demonstration turn alike).
pub fn facing_rad(take: &Take, scale: f64) -> Option<f64> {
    let s = |p: [f64; 3]| [p[0] * scale, p[1] * scale, p[2] * scale];
    let pairs: Vec<_> = take
        .frames
        .iter()
        .filter_map(|f| {
            Some((
                s(*f.markers.get("L_shoulder")?),
                s(*f.markers.get("R_shoulder")?),
            ))
        })
        .collect();
    lfd_core::scenario::recording::facing_angle_rad(&pairs)
}

/// Whether (x, y) of `p` is over the footprint of an object of `class` at `c`, unturned.
fn over(class: &ObjectClass, c: &V3, p: &V3) -> bool {
    let (dx, dy) = ((p.x - c.x).abs(), (p.y - c.y).abs());
    match class.shape {
        Shape::Box => class
            .size_m
            .is_some_and(|s| dx <= 0.5 * s[0] && dy <= 0.5 * s[1]),
        Shape::Cylinder | Shape::Sphere => (dx * dx + dy * dy).sqrt() <= class.radius_m,
        Shape::Capsule => dx <= 0.5 * class.length_m && dy <= class.radius_m,
    }
}

/// The take's table level (m, turned frame): the lowest bottom of a known object or hand tip
/// at the first frame.
fn table_level_m(take: &Take, map: &FrameMap, classes: &[Option<&ObjectClass>]) -> f64 {
    let objects = (0..take.objects.len()).filter_map(|o| {
        let class = classes[o]?;
        let (_, p) = first_seen(take, o)?;
        Some(map.turn(p).z - class.half_height_m())
    });
    let tips = ["L_handtip", "R_handtip"]
        .iter()
        .filter_map(|m| take.marker(0, m).map(|p| map.turn(p).z - HAND_RADIUS_M));
    objects.chain(tips).fold(f64::INFINITY, f64::min)
}

/// The frame map that turns the demonstrator to face +x and puts object `anchor`'s first
/// position at [`ANCHOR_XY_M`] and the take's table on [`TABLE_TOP_Z_M`].
pub fn frame_map(
    take: &Take,
    scale: f64,
    anchor: usize,
    classes: &[Option<&ObjectClass>],
) -> anyhow::Result<FrameMap> {
    let facing = facing_rad(take, scale).ok_or_else(|| {
        anyhow::anyhow!("the take never tracks both shoulders (`L_shoulder`, `R_shoulder`): the demonstrator's facing cannot be measured")
    })?;
    let mut map = FrameMap {
        scale,
        rotate_z_rad: -facing,
        translate_m: [0.0; 3],
    };
    let (_, a) = first_seen(take, anchor)
        .ok_or_else(|| anyhow::anyhow!("`{}` is never tracked", take.objects[anchor]))?;
    let a = map.turn(a);
    let table = table_level_m(take, &map, classes);
    let table = if table.is_finite() { table } else { a.z };
    map.translate_m = [
        ANCHOR_XY_M[0] - a.x,
        ANCHOR_XY_M[1] - a.y,
        TABLE_TOP_Z_M - table,
    ];
    Ok(map)
}

/// Places every object (see the module doc). `classes[o]` is None for the generic class,
/// `generic` is that class. Objects never tracked are placed at the anchor, on the table.
pub fn place(
    take: &Take,
    map: &FrameMap,
    classes: &[Option<&ObjectClass>],
    generic: &ObjectClass,
) -> Vec<Placed> {
    let n = take.objects.len();
    let first: Vec<V3> = (0..n)
        .map(|o| {
            first_seen(take, o).map_or(
                V3::new(ANCHOR_XY_M[0], ANCHOR_XY_M[1], TABLE_TOP_Z_M),
                |(_, p)| map.apply(p),
            )
        })
        .collect();
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| first[a].z.total_cmp(&first[b].z).then(a.cmp(&b)));
    let mut placed: Vec<Option<(Placed, ObjectClass)>> = vec![None; n];
    for &o in &order {
        let q = first[o];
        let below = order
            .iter()
            .filter_map(|&s| placed[s].as_ref().map(|p| (s, p)))
            .filter(|(s, (p, c))| {
                let stands = c.kind == ObjectKind::Fixture || q.z > first[*s].z;
                p.support != "held" && stands && over(c, &p.position_m, &q)
            })
            .map(|(s, (p, c))| (s, p.position_m.z + c.half_height_m()))
            .max_by(|a, b| a.1.total_cmp(&b.1));
        let (support, top) = below.map_or(("table".to_string(), TABLE_TOP_Z_M), |(s, t)| {
            (take.objects[s].clone(), t)
        });
        let (class, size_m) = match classes[o] {
            Some(c) => (c.clone(), None),
            None => {
                let h = (2.0 * (q.z - top)).clamp(GENERIC_HEIGHT_M.0, GENERIC_HEIGHT_M.1);
                let w =
                    2.0 * generic_radius_m(take, map, o).clamp(0.5 * GENERIC_HEIGHT_M.0, 0.5 * h);
                (generic.resized([w, w, h]), Some([w, w, h]))
            }
        };
        let bottom = q.z - class.half_height_m();
        let held = bottom - top > REST_GAP_M && hand_reaches(take, &class, map, &q);
        let (position_m, support) = if held {
            (q, "held".to_string())
        } else {
            (V3::new(q.x, q.y, top + class.half_height_m()), support)
        };
        placed[o] = Some((
            Placed {
                position_m,
                size_m,
                support,
            },
            class,
        ));
    }
    placed
        .into_iter()
        .map(|p| p.expect("every object placed").0)
        .collect()
}

/// A generic object's radius: the closest any hand's wrist–tip segment comes to its centroid
/// during the take, less the hand's radius (a hand touches a body's surface, never its inside;
/// the hand that carries it grips its side).
fn generic_radius_m(take: &Take, map: &FrameMap, o: usize) -> f64 {
    let mut best = f64::INFINITY;
    for f in &take.frames {
        let Some(c) = f.objects[o] else { continue };
        let c = map.apply(c);
        for s in ["L", "R"] {
            let (Some(w), Some(t)) = (
                f.markers.get(&format!("{s}_wrist")),
                f.markers.get(&format!("{s}_handtip")),
            ) else {
                continue;
            };
            let (w, t) = (map.apply(*w), map.apply(*t));
            let q = lfd_sim::infer::geometry::closest_on_segment(&w, &t, &c).0;
            best = best.min((c - q).norm() - HAND_RADIUS_M);
        }
    }
    best
}

/// Whether a hand's wrist–tip segment is within reach of an object at `c` at the first frame.
fn hand_reaches(take: &Take, class: &ObjectClass, map: &FrameMap, c: &V3) -> bool {
    ["L", "R"].iter().any(|s| {
        let w = take.marker(0, &format!("{s}_wrist"));
        let t = take.marker(0, &format!("{s}_handtip"));
        match (w, t) {
            (Some(w), Some(t)) => reach_m(class, c, &map.apply(w), &map.apply(t)) <= NEAR_ON_M,
            _ => false,
        }
    })
}
