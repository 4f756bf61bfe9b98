//! What a take demonstrates, from the tracks alone (never the labels): which hand works, with
//! which tool, on which target. It owns these rules; it must not place objects or score.
//!
//! - A hand *works* when a tool it holds (the database's kind `tool`) travels while touching
//!   another object (the tool working on its target moves; the hand holding the target still
//!   for it does not). The demonstrating hand is the one that works; when both work (a
//!   bimanual task), the right, the side of the robot's one arm; when neither does, the one
//!   whose held objects of any kind travel farthest while touching something, then while held
//!   at all (a tie: the right).
//! - The tool is the object that hand carries farthest.
//! - The target is the object the held tool touches (φ) in the most frames, counting only
//!   contacts made after the grasp (what the tool lay on or against before is no work), and
//!   preferring an object that is not itself a tool (two tools touch as they work together, on
//!   something else); when it touches nothing, the object it stays nearest while held; with no
//!   tool, the object the bare hand touches (ψ) in the most frames.

use lfd_core::scenario::recording::Hand;
use lfd_core::types::ObjectId;
use lfd_sim::infer::pik::Tracks;

/// The task a take shows.
#[derive(Debug, Clone, PartialEq)]
pub struct Choice {
    pub hand: Hand,
    pub tool: Option<usize>,
    pub target: Option<usize>,
    /// The other hand holds the tool too at some frame (a two-handed tool).
    pub bimanual: bool,
    /// The other hand holds the target at some frame while the tool works on it.
    pub other_holds_target: bool,
}

/// Distance travelled by object `o` over the frames where `keep(k)`.
fn travel(tr: &Tracks, o: usize, keep: &dyn Fn(usize) -> bool) -> f64 {
    (1..tr.n)
        .filter(|&k| keep(k))
        .map(|k| (tr.centroids[o][k] - tr.centroids[o][k - 1]).norm())
        .sum()
}

/// (travel of tools while touching, of anything while touching, of anything while held) of
/// what the hand of `tr` holds.
fn hand_work(tr: &Tracks, is_tool: &[bool]) -> [f64; 3] {
    let mut work = [0.0; 3];
    for (o, tool) in is_tool.iter().enumerate() {
        let id = Some(o as ObjectId);
        let touching = travel(tr, o, &|k| tr.held[k] == id && tr.phi[o][k]);
        if *tool {
            work[0] += touching;
        }
        work[1] += touching;
        work[2] += travel(tr, o, &|k| tr.held[k] == id);
    }
    work
}

/// The demonstrating hand from the two hands' tracks (each analysed as the demonstrating one);
/// `is_tool[o]`: object o's class is a tool.
pub fn hand(right: &Tracks, left: &Tracks, is_tool: &[bool]) -> Hand {
    let (r, l) = (hand_work(right, is_tool), hand_work(left, is_tool));
    let left_wins = if r[0] > 0.0 || l[0] > 0.0 {
        r[0] == 0.0
    } else {
        let measure = if r[1] > 0.0 || l[1] > 0.0 { 1 } else { 2 };
        l[measure] > r[measure]
    };
    if left_wins {
        Hand::Left
    } else {
        Hand::Right
    }
}

/// Tool and target of the demonstrating hand's tracks.
pub fn task(tr: &Tracks, hand: Hand, is_tool: &[bool]) -> Choice {
    let objects = tr.centroids.len();
    let held_travel = |o: usize| travel(tr, o, &|k| tr.held[k] == Some(o as ObjectId));
    let tool = (0..objects)
        .filter(|&o| held_travel(o) > 0.0)
        .max_by(|&a, &b| held_travel(a).total_cmp(&held_travel(b)).then(b.cmp(&a)));
    let target = match tool {
        Some(t) => touched_by_tool(tr, t, is_tool).or_else(|| nearest_to_tool(tr, t)),
        None => touched_by_hand(tr),
    };
    let holds = |o: usize| (0..tr.n).any(|k| tr.other_held[k] == Some(o as ObjectId));
    Choice {
        hand,
        tool,
        target,
        bimanual: tool.is_some_and(|t| {
            (0..tr.n).any(|k| {
                tr.held[k] == Some(t as ObjectId) && tr.other_held[k] == Some(t as ObjectId)
            })
        }),
        other_holds_target: target.is_some_and(holds),
    }
}

/// The object with the most frames of `count`, ties to the lower id.
fn most(objects: usize, count: &dyn Fn(usize) -> usize) -> Option<usize> {
    (0..objects)
        .filter(|&o| count(o) > 0)
        .max_by(|&a, &b| count(a).cmp(&count(b)).then(b.cmp(&a)))
}

fn touched_by_tool(tr: &Tracks, tool: usize, is_tool: &[bool]) -> Option<usize> {
    let id = Some(tool as ObjectId);
    let grasp = (0..tr.n).find(|&k| tr.held[k] == id)?;
    // Frames of contact runs that began after the grasp, while the tool is held: what it lay
    // on or against before is no work (as `pik::carried_tools` has it).
    let work = |p: usize| -> usize {
        let c = &tr.pair[tool][p];
        let mut frames = 0;
        let mut fresh = false;
        for k in grasp..tr.n {
            if c[k] && (k == grasp || !c[k - 1]) {
                fresh = k > grasp || !c[grasp.saturating_sub(1)];
            }
            if c[k] && fresh && tr.held[k] == id {
                frames += 1;
            }
        }
        frames
    };
    let objects = tr.centroids.len();
    let not_tool = (0..objects).any(|p| p != tool && !is_tool[p] && work(p) > 0);
    most(objects, &|p| {
        if p == tool || (not_tool && is_tool[p]) {
            0
        } else {
            work(p)
        }
    })
}

fn nearest_to_tool(tr: &Tracks, tool: usize) -> Option<usize> {
    let id = Some(tool as ObjectId);
    let frames: Vec<usize> = (0..tr.n).filter(|&k| tr.held[k] == id).collect();
    let median = |o: usize| {
        let mut d: Vec<f64> = frames
            .iter()
            .map(|&k| (tr.centroids[o][k] - tr.centroids[tool][k]).norm())
            .collect();
        d.sort_by(f64::total_cmp);
        d.get(d.len() / 2).copied().unwrap_or(f64::INFINITY)
    };
    (0..tr.centroids.len())
        .filter(|&o| o != tool)
        .min_by(|&a, &b| median(a).total_cmp(&median(b)).then(a.cmp(&b)))
}

fn touched_by_hand(tr: &Tracks) -> Option<usize> {
    most(tr.centroids.len(), &|o| {
        (0..tr.n)
            .filter(|&k| tr.psi[k] && tr.psi_object[k] == Some(o as ObjectId))
            .count()
    })
}
