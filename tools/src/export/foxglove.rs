//! `export --foxglove OUT`: a new MCAP file for Foxglove. Typed Foxglove messages (the
//! `foxglove` crate's protobuf schemas, encoded here and written through a plain
//! `mcap::Writer`, so no SDK sink stamps wall time) and `json`/`jsonschema` channels for the
//! values people plot. Every message has `log_time` = `publish_time` = the event's
//! `sim_time_ns`, and every typed timestamp in it is the same sim time.
//!
//! The events are folded through `lfd_core::reduce` (from seq 0, as a replay does) so each
//! message is built from the state after its event; the arm's link poses are the forward
//! kinematics of the log's own URDF attachment (the model recompiled from the log's sources,
//! as `replay --verify` does). Channels ([`CHANNELS`] lists them with their rates):
//! `/tf` (arm links, decimated to [`VIEW_RATE_HZ`]), `/joint_states` (1 kHz), `/scene/arm`
//! (link geometry, once, frame-locked to the links), `/scene/objects` (board, tool, other
//! rigid objects; on change), `/scene/vegetable` (the produce with its peeled and damaged cells;
//! on change, at most at the view rate), `/scene/demonstrator` (the Kinect skeleton and the
//! detections, 30 Hz during the demonstration), `/scene/contact` (the contact force arrow, view
//! rate), `/log` (keypoints, segments, policy, skills, attempts, Q-updates), and the JSON plot
//! channels `/plot/contact`, `/plot/wrench`, `/plot/command` (1 kHz, full rate), `/plot/peeled`
//! (30 Hz), `/plot/q` and `/plot/attempt` (per update / attempt).
//!
//! Geometry that the log does not carry is drawn from the model: capsules, boxes and cylinders
//! of the object database; the arm's links as cylinders between joint origins (diameter
//! [`LINK_DIAMETER_M`], an estimate of Baxter's link size); the hand as the world's hand
//! cylinder. This module only reads the log and writes the export; the output's bytes are a
//! function of the log (single-threaded chunk compression, sim-time stamps only).

use std::collections::BTreeMap;
use std::io::{Seek, Write};
use std::path::Path;

use foxglove::messages::{
    line_primitive, log, scene_entity_deletion, ArrowPrimitive, Color, CubePrimitive,
    CylinderPrimitive, FrameTransform, FrameTransforms, JointState, JointStates, LinePrimitive,
    Log, Point3, Pose, Quaternion, SceneEntity, SceneEntityDeletion, SceneUpdate, SpherePrimitive,
    TextPrimitive, Timestamp, TriangleListPrimitive, Vector3 as FxVector3,
};
use foxglove::Encode;
use lfd_core::event::{DemoFramePerceived, ObjectChange};
use lfd_core::scenario::objects::Shape;
use lfd_core::scenario::ObjectKind;
use lfd_core::state::{CELL_DAMAGED, CELL_PEELED};
use lfd_core::types::{ObjectId, DOF, NS_PER_S};
use lfd_core::{Envelope, Event, Model, State};
use lfd_log::LogReader;
use lfd_sim::dynamics::{ArmModel, Isometry3, UnitQuaternion, Vector3};
use lfd_sim::world::{WorldModel, HAND_INERTIA_HEIGHT_M, HAND_INERTIA_RADIUS_M};
use mcap::records::{MessageHeader, Metadata};
use serde_json::{json, Value};

use super::{truncation_of, write_atomically, ExportError, Written};
use crate::summary;

/// Rate of the 3D view's moving parts (`/tf`, `/scene/contact`, and the vegetable's skin at
/// most): the 1 kHz world decimated 10:1 — smooth at Foxglove's playback rates, a tenth of the
/// file. Forces and joint states keep the full 1 kHz.
pub const VIEW_RATE_HZ: u64 = 100;
/// Diameter of the arm's link cylinders (m). Estimate: Baxter's arm links are 9–13 cm across.
pub const LINK_DIAMETER_M: f64 = 0.09;
/// Length of the contact force arrow per newton (m/N). Chosen so the 0.5–3 N of peeling shows
/// as 2.5–15 cm next to a 21 cm cucumber.
pub const ARROW_M_PER_N: f64 = 0.05;
/// Name of the frame of the tool point (child of the hand).
pub const TOOL_FRAME: &str = "tool_point";

/// How a channel's messages are encoded.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Encoding {
    /// A Foxglove protobuf schema (the type's full name).
    Protobuf(&'static str),
    /// JSON messages with a JSON schema of this name.
    Json(&'static str),
}

/// One channel of the export: topic, encoding and how often it has a message.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ChannelSpec {
    pub topic: &'static str,
    pub encoding: Encoding,
    pub rate: &'static str,
}

/// Every channel of the Foxglove export, in registration order.
pub const CHANNELS: [ChannelSpec; 14] = [
    ChannelSpec {
        topic: "/tf",
        encoding: Encoding::Protobuf("foxglove.FrameTransforms"),
        rate: "100 Hz during execution (1 kHz world decimated 10:1), once at the start",
    },
    ChannelSpec {
        topic: "/joint_states",
        encoding: Encoding::Protobuf("foxglove.JointStates"),
        rate: "1 kHz (every WorldStepped)",
    },
    ChannelSpec {
        topic: "/scene/arm",
        encoding: Encoding::Protobuf("foxglove.SceneUpdate"),
        rate: "once at the start (frame-locked to the links)",
    },
    ChannelSpec {
        topic: "/scene/objects",
        encoding: Encoding::Protobuf("foxglove.SceneUpdate"),
        rate: "at the start and on every grasp, release or removal",
    },
    ChannelSpec {
        topic: "/scene/vegetable",
        encoding: Encoding::Protobuf("foxglove.SceneUpdate"),
        rate: "on spawn, grasp, release, removal; peeled/damaged cells at most 100 Hz",
    },
    ChannelSpec {
        topic: "/scene/demonstrator",
        encoding: Encoding::Protobuf("foxglove.SceneUpdate"),
        rate: "30 Hz during the demonstration (every DemoFramePerceived), then one deletion",
    },
    ChannelSpec {
        topic: "/scene/contact",
        encoding: Encoding::Protobuf("foxglove.SceneUpdate"),
        rate: "100 Hz during execution",
    },
    ChannelSpec {
        topic: "/log",
        encoding: Encoding::Protobuf("foxglove.Log"),
        rate: "per marker event (PIK, segment, policy, skill, attempt, Q-update, run)",
    },
    ChannelSpec {
        topic: "/plot/contact",
        encoding: Encoding::Json("lfd.plot.Contact"),
        rate: "1 kHz (every WorldStepped)",
    },
    ChannelSpec {
        topic: "/plot/wrench",
        encoding: Encoding::Json("lfd.plot.Wrench"),
        rate: "1 kHz (every WrenchSampled)",
    },
    ChannelSpec {
        topic: "/plot/command",
        encoding: Encoding::Json("lfd.plot.Command"),
        rate: "1 kHz (every SkillCommanded)",
    },
    ChannelSpec {
        topic: "/plot/peeled",
        encoding: Encoding::Json("lfd.plot.Peeled"),
        rate: "30 Hz (every ScenePerceived)",
    },
    ChannelSpec {
        topic: "/plot/q",
        encoding: Encoding::Json("lfd.plot.QUpdate"),
        rate: "per QUpdated",
    },
    ChannelSpec {
        topic: "/plot/attempt",
        encoding: Encoding::Json("lfd.plot.Attempt"),
        rate: "per AttemptEvaluated",
    },
];

#[derive(Debug, Clone, Copy)]
enum Ch {
    Tf,
    Joints,
    SceneArm,
    SceneObjects,
    SceneVegetable,
    SceneDemo,
    SceneContact,
    Log,
    PlotContact,
    PlotWrench,
    PlotCommand,
    PlotPeeled,
    PlotQ,
    PlotAttempt,
}

fn vec3_schema(unit: &str) -> Value {
    json!({
        "type": "object",
        "description": format!("x, y, z in {unit}, world frame"),
        "properties": {"x": {"type": "number"}, "y": {"type": "number"}, "z": {"type": "number"}},
        "required": ["x", "y", "z"]
    })
}

/// The JSON schema of a plot channel.
pub fn json_schema(name: &str) -> Value {
    let num = |d: &str| json!({"type": "number", "description": d});
    let int = |d: &str| json!({"type": "integer", "description": d});
    let boolean = |d: &str| json!({"type": "boolean", "description": d});
    let time = int("simulated time of the event (ns); equals the message's log time");
    let (props, required): (Value, Vec<&str>) = match name {
        "lfd.plot.Contact" => (
            json!({
                "sim_time_ns": time,
                "normal_force_n": num("normal contact force on the tool, world truth (N)"),
                "contact_force_n": vec3_schema("N"),
                "in_contact": boolean("the tool touches something"),
                "blade_engaged": boolean("the blade cuts (world truth)"),
                "contact_object": {"type": ["integer", "null"], "description": "produce object touched"},
                "tool_in_world_m": vec3_schema("m"),
            }),
            vec![
                "sim_time_ns",
                "normal_force_n",
                "contact_force_n",
                "in_contact",
                "blade_engaged",
            ],
        ),
        "lfd.plot.Wrench" => (
            json!({
                "sim_time_ns": time,
                "force_n": vec3_schema("N (wrist F/T as read, noisy)"),
                "torque_nm": vec3_schema("N·m (wrist F/T as read, noisy)"),
            }),
            vec!["sim_time_ns", "force_n", "torque_nm"],
        ),
        "lfd.plot.Command" => (
            json!({
                "sim_time_ns": time,
                "attempt": {"type": ["integer", "null"]},
                "skill_index": {"type": ["integer", "null"]},
                "skill": {"type": ["string", "null"]},
                "target_force_n": {"type": ["number", "null"], "description": "the skill's target force (N)"},
                "desired_force_n": num("commanded contact force F_d (N)"),
                "measured_normal_force_n": num("normal force the controller read from the F/T (N)"),
                "measured_tangential_force_n": num("tangential force the controller read (N)"),
                "sensed_contact": boolean("contact as the controller senses it"),
                "sensed_engaged": boolean("blade engagement as the controller senses it"),
                "steady": boolean("the stroke's steady phase"),
                "sliding": boolean("the tool slides along the surface"),
            }),
            vec!["sim_time_ns", "desired_force_n", "measured_normal_force_n"],
        ),
        "lfd.plot.Peeled" => (
            json!({
                "sim_time_ns": time,
                "frame": int("robot camera frame"),
                "task_seen_peeled_fraction": {"type": ["number", "null"], "description": "visible peeled fraction of the task object, as the camera saw it"},
                "task_peeled_cells_fraction": {"type": ["number", "null"], "description": "fraction of all skin cells of the task object peeled (world truth)"},
                "objects": {"type": "array", "items": {"type": "object", "properties": {
                    "object": {"type": "integer"},
                    "name": {"type": "string"},
                    "seen_peeled_fraction": num("visible peeled fraction, camera"),
                    "peeled_cells_fraction": {"type": ["number", "null"], "description": "all skin cells, world truth"},
                    "state": {"type": "string", "description": "state label the camera saw"},
                }}},
            }),
            vec!["sim_time_ns", "frame", "objects"],
        ),
        "lfd.plot.QUpdate" => (
            json!({
                "sim_time_ns": time,
                "cluster": int("stiffness cluster"),
                "s": int("state"),
                "a": int("action"),
                "target_force_n": {"type": ["number", "null"], "description": "action a's target force (N)"},
                "r": num("reward"),
                "alpha": num("learning rate"),
                "gamma": num("discount"),
                "q_old": num("Q(s, a) before"),
                "q_new": num("Q(s, a) after"),
                "q_row": {"type": "array", "items": {"type": "number"}, "description": "Q(s, ·) after the update, by action"},
            }),
            vec![
                "sim_time_ns",
                "cluster",
                "s",
                "a",
                "r",
                "q_old",
                "q_new",
                "q_row",
            ],
        ),
        _ => (
            json!({
                "sim_time_ns": time,
                "attempt": int("1-based attempt"),
                "vegetable": int("object id"),
                "vegetable_name": {"type": "string"},
                "action": int("action"),
                "target_force_n": num("N"),
                "goal_reached": boolean("the robot's verdict"),
                "goal_reached_true": boolean("world truth"),
                "reward": num("reward"),
                "reason": {"type": ["string", "null"], "description": "failure reason"},
                "peeled_fraction_gained": num("visible peeled fraction gained"),
                "mean_normal_force_n": num("N"),
                "min_normal_force_n": num("N"),
                "max_normal_force_n": num("N"),
                "engaged_fraction": num("fraction of the sliding contact with the blade engaged"),
                "contact_losses": int("contact losses in the stroke"),
            }),
            vec!["sim_time_ns", "attempt", "action", "goal_reached", "reward"],
        ),
    };
    json!({
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": name,
        "type": "object",
        "properties": props,
        "required": required,
    })
}

fn ts(t_ns: u64) -> Option<Timestamp> {
    Some(Timestamp::new(
        (t_ns / NS_PER_S) as u32,
        (t_ns % NS_PER_S) as u32,
    ))
}

fn fx_vec(v: &Vector3<f64>) -> Option<FxVector3> {
    Some(FxVector3 {
        x: v.x,
        y: v.y,
        z: v.z,
    })
}

fn fx_quat(q: &UnitQuaternion<f64>) -> Option<Quaternion> {
    Some(Quaternion {
        x: q.i,
        y: q.j,
        z: q.k,
        w: q.w,
    })
}

fn fx_pose(p: &Isometry3<f64>) -> Option<Pose> {
    Some(Pose {
        position: fx_vec(&p.translation.vector),
        orientation: fx_quat(&p.rotation),
    })
}

fn color(rgb: [u8; 3], a: f64) -> Option<Color> {
    Some(Color {
        r: rgb[0] as f64 / 255.0,
        g: rgb[1] as f64 / 255.0,
        b: rgb[2] as f64 / 255.0,
        a,
    })
}

fn xyz(v: [f64; 3]) -> Value {
    json!({"x": v[0], "y": v[1], "z": v[2]})
}

/// The pose of an object lying with yaw `yaw_rad` at `position_m` (local x along its axis).
fn yaw_pose(position_m: [f64; 3], yaw_rad: f64) -> Isometry3<f64> {
    Isometry3::from_parts(
        Vector3::from(position_m).into(),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw_rad),
    )
}

/// A cylinder from `a` to `b` (in one frame).
fn segment_cylinder(
    a: Vector3<f64>,
    b: Vector3<f64>,
    diameter_m: f64,
    c: Option<Color>,
) -> Option<CylinderPrimitive> {
    let d = b - a;
    let len = d.norm();
    if len < 1e-4 {
        return None;
    }
    let rot = UnitQuaternion::rotation_between(&Vector3::z(), &d).unwrap_or_else(|| {
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), core::f64::consts::PI)
    });
    Some(CylinderPrimitive {
        pose: fx_pose(&Isometry3::from_parts(((a + b) * 0.5).into(), rot)),
        size: fx_vec(&Vector3::new(diameter_m, diameter_m, len)),
        bottom_scale: 1.0,
        top_scale: 1.0,
        color: c,
    })
}

fn sphere(center: Vector3<f64>, diameter_m: f64, c: Option<Color>) -> SpherePrimitive {
    SpherePrimitive {
        pose: fx_pose(&Isometry3::from_parts(
            center.into(),
            UnitQuaternion::identity(),
        )),
        size: fx_vec(&Vector3::new(diameter_m, diameter_m, diameter_m)),
        color: c,
    }
}

/// Kinect v2 bones (joint index pairs) as the SDK's body viewer draws them.
const KINECT_BONES: [(u8, u8); 24] = [
    (0, 1),
    (1, 20),
    (20, 2),
    (2, 3),
    (20, 4),
    (4, 5),
    (5, 6),
    (6, 7),
    (7, 21),
    (6, 22),
    (20, 8),
    (8, 9),
    (9, 10),
    (10, 11),
    (11, 23),
    (10, 24),
    (0, 12),
    (12, 13),
    (13, 14),
    (14, 15),
    (0, 16),
    (16, 17),
    (17, 18),
    (18, 19),
];

/// Colours of things the database has no colour for (sRGB).
const ARM_RGB: [u8; 3] = [178, 34, 34];
const JOINT_RGB: [u8; 3] = [70, 70, 70];
const SKELETON_RGB: [u8; 3] = [40, 120, 220];
const DAMAGED_RGB: [u8; 3] = [90, 40, 20];
const PEELED_DEFAULT_RGB: [u8; 3] = [200, 230, 160];
const FORCE_RGB: [u8; 3] = [255, 140, 0];

/// The writer of one Foxglove export.
struct Fox<'m, W: Write + Seek> {
    mcap: mcap::Writer<W>,
    file: String,
    model: &'m Model,
    world: &'m WorldModel,
    arm: &'m ArmModel,
    root: String,
    ids: [u16; CHANNELS.len()],
    sequence: [u32; CHANNELS.len()],
    buf: Vec<u8>,
    messages: u64,
    next_view_ns: u64,
    vegetable_dirty: bool,
    skeleton_shown: bool,
    arrow_shown: bool,
    last_ns: u64,
}

impl<'m, W: Write + Seek> Fox<'m, W> {
    fn new(
        out: W,
        file: &str,
        model: &'m Model,
        world: &'m WorldModel,
        meta: BTreeMap<String, String>,
    ) -> Result<Self, ExportError> {
        let merr = |what: &str| {
            let file = file.to_string();
            let what = what.to_string();
            move |source: mcap::McapError| ExportError::Mcap { file, what, source }
        };
        let mut mcap = lfd_log::write_options()
            .library("lfd export")
            .create(out)
            .map_err(merr("the MCAP header"))?;
        // Metadata before the channels (registering a channel opens a chunk).
        mcap.write_metadata(&Metadata {
            name: "lfd.export".into(),
            metadata: meta,
        })
        .map_err(merr("metadata lfd.export"))?;
        let mut schema_ids: BTreeMap<&str, u16> = BTreeMap::new();
        let mut ids = [0u16; CHANNELS.len()];
        for (i, c) in CHANNELS.iter().enumerate() {
            let (schema_name, schema_enc, msg_enc, data): (&str, &str, &str, Vec<u8>) =
                match c.encoding {
                    Encoding::Protobuf(name) => {
                        let s = proto_schema(name).ok_or_else(|| ExportError::Encode {
                            file: file.to_string(),
                            what: format!("the schema of {}", c.topic),
                            seq: 0,
                            message: format!("no Foxglove schema named {name}"),
                        })?;
                        (name, "protobuf", "protobuf", s.data.into_owned())
                    }
                    Encoding::Json(name) => (
                        name,
                        "jsonschema",
                        "json",
                        serde_json::to_vec(&json_schema(name)).unwrap_or_default(),
                    ),
                };
            let sid = match schema_ids.get(schema_name) {
                Some(&id) => id,
                None => {
                    let id = mcap
                        .add_schema(schema_name, schema_enc, &data)
                        .map_err(merr(&format!("the schema {schema_name}")))?;
                    schema_ids.insert(schema_name, id);
                    id
                }
            };
            ids[i] = mcap
                .add_channel(sid, c.topic, msg_enc, &BTreeMap::new())
                .map_err(merr(&format!("channel {}", c.topic)))?;
        }
        let arm = world.arm(None);
        Ok(Fox {
            mcap,
            file: file.to_string(),
            model,
            world,
            arm,
            root: arm.root_link().to_string(),
            ids,
            sequence: [0; CHANNELS.len()],
            buf: Vec::with_capacity(1 << 16),
            messages: 0,
            next_view_ns: 0,
            vegetable_dirty: false,
            skeleton_shown: false,
            arrow_shown: false,
            last_ns: 0,
        })
    }

    fn write_raw(&mut self, ch: Ch, t_ns: u64) -> Result<(), ExportError> {
        let i = ch as usize;
        self.sequence[i] = self.sequence[i].wrapping_add(1);
        let header = MessageHeader {
            channel_id: self.ids[i],
            sequence: self.sequence[i],
            log_time: t_ns,
            publish_time: t_ns,
        };
        self.mcap
            .write_to_known_channel(&header, &self.buf)
            .map_err(|source| ExportError::Mcap {
                file: self.file.clone(),
                what: format!("a message on {} at sim time {t_ns} ns", CHANNELS[i].topic),
                source,
            })?;
        self.messages += 1;
        Ok(())
    }

    fn proto<T: Encode>(&mut self, ch: Ch, env: &Envelope, msg: &T) -> Result<(), ExportError> {
        self.buf.clear();
        msg.encode(&mut self.buf).map_err(|e| ExportError::Encode {
            file: self.file.clone(),
            what: format!("a message on {}", CHANNELS[ch as usize].topic),
            seq: env.seq,
            message: e.to_string(),
        })?;
        self.write_raw(ch, env.sim_time_ns)
    }

    fn json(&mut self, ch: Ch, env: &Envelope, v: &Value) -> Result<(), ExportError> {
        self.buf.clear();
        serde_json::to_writer(&mut self.buf, v).map_err(|e| ExportError::Encode {
            file: self.file.clone(),
            what: format!("a message on {}", CHANNELS[ch as usize].topic),
            seq: env.seq,
            message: e.to_string(),
        })?;
        self.write_raw(ch, env.sim_time_ns)
    }

    fn log(
        &mut self,
        env: &Envelope,
        level: log::Level,
        message: String,
    ) -> Result<(), ExportError> {
        let msg = Log {
            timestamp: ts(env.sim_time_ns),
            level: level as i32,
            message,
            name: format!("seq {} {}", env.seq, env.event.name()),
            file: String::new(),
            line: 0,
        };
        self.proto(Ch::Log, env, &msg)
    }

    /// Handles one event; `state` is the state after it.
    fn on_event(&mut self, env: &Envelope, state: &State) -> Result<(), ExportError> {
        let t = env.sim_time_ns;
        self.last_ns = t;
        if env.seq == 0 {
            self.arm_scene(env)?;
            self.objects_scene(env, state)?;
            self.transforms(env, state)?;
        }
        if self.skeleton_shown && state.phase == lfd_core::state::Phase::Execution {
            self.skeleton_shown = false;
            let del = SceneUpdate {
                deletions: vec![SceneEntityDeletion {
                    timestamp: ts(t),
                    r#type: scene_entity_deletion::Type::All as i32,
                    id: String::new(),
                }],
                entities: Vec::new(),
            };
            self.proto(Ch::SceneDemo, env, &del)?;
        }
        let model = self.model;
        match &env.event {
            Event::RunStarted(r) => self.log(
                env,
                log::Level::Info,
                format!(
                    "run started: scenario {}, seed {}, engine {}",
                    r.scenario_name, r.seed, r.engine_version
                ),
            )?,
            Event::DemoStarted(d) => self.log(
                env,
                log::Level::Info,
                format!(
                    "demonstration: {} frames at {} Hz ({:?})",
                    d.frame_count, d.rate_hz, d.source
                ),
            )?,
            Event::DemoFramePerceived(f) => {
                self.skeleton_shown = true;
                let msg = self.demonstrator(env, f);
                self.proto(Ch::SceneDemo, env, &msg)?;
            }
            Event::PikDetected(p) => {
                self.log(env, log::Level::Info, summary::pik_line(model, p))?
            }
            Event::SegmentClassified(s) => {
                self.log(env, log::Level::Info, summary::segment_line(model, s))?
            }
            Event::PolicyInferred(p) => {
                self.log(env, log::Level::Info, summary::policy_line(model, p))?
            }
            Event::ClustersAssigned(c) => self.log(
                env,
                log::Level::Info,
                format!("stiffness clusters: {:?}", c.assignments),
            )?,
            Event::ActionAdded(a) => self.log(
                env,
                log::Level::Info,
                format!(
                    "cluster {}: action {} added ({}, target force {:.2} N)",
                    a.cluster, a.action, a.skill, a.target_force_n
                ),
            )?,
            Event::AttemptStarted(a) => self.log(
                env,
                log::Level::Info,
                format!(
                    "attempt {}: {} (attempt {} on it), cluster {}, action {} at {:.2} N ({:?})",
                    a.attempt,
                    self.object_name(a.vegetable),
                    a.vegetable_attempt,
                    a.cluster,
                    a.action,
                    a.target_force_n,
                    a.choice
                ),
            )?,
            Event::SkillStarted(s) => self.log(
                env,
                log::Level::Info,
                format!(
                    "skill {}: {} (attempt {}, policy step {}), target force {:.2} N",
                    s.skill_index,
                    s.skill,
                    s.attempt,
                    s.policy_step + 1,
                    s.target_force_n
                ),
            )?,
            Event::SkillEnded(s) => {
                let (level, outcome) = match s.outcome {
                    lfd_core::event::SkillOutcome::GoalReached => {
                        (log::Level::Info, "goal reached".to_string())
                    }
                    lfd_core::event::SkillOutcome::Failed(r) => {
                        (log::Level::Warning, format!("failed: {r}"))
                    }
                };
                self.log(
                    env,
                    level,
                    format!(
                        "skill {} ended after {} ticks: {outcome}",
                        s.skill_index, s.ticks
                    ),
                )?
            }
            Event::AttemptEvaluated(a) => {
                let level = if a.goal_reached {
                    log::Level::Info
                } else {
                    log::Level::Warning
                };
                self.log(
                    env,
                    level,
                    format!(
                        "attempt {}: {} — reason {}, reward {:+}, peeled gain {:.1}%, normal force mean {:.2} N (min {:.2}, max {:.2}), engaged {:.0}%",
                        a.attempt,
                        if a.goal_reached { "goal reached" } else { "goal not reached" },
                        a.reason.map_or("-", |r| r.name()),
                        a.reward,
                        100.0 * a.peeled_fraction_gained,
                        a.mean_normal_force_n,
                        a.min_normal_force_n,
                        a.max_normal_force_n,
                        100.0 * a.engaged_fraction
                    ),
                )?;
                let v = json!({
                    "sim_time_ns": t,
                    "attempt": a.attempt,
                    "vegetable": a.vegetable,
                    "vegetable_name": self.object_name(a.vegetable),
                    "action": a.action,
                    "target_force_n": a.target_force_n,
                    "goal_reached": a.goal_reached,
                    "goal_reached_true": a.goal_reached_true,
                    "reward": a.reward,
                    "reason": a.reason.map(|r| r.name()),
                    "peeled_fraction_gained": a.peeled_fraction_gained,
                    "mean_normal_force_n": a.mean_normal_force_n,
                    "min_normal_force_n": a.min_normal_force_n,
                    "max_normal_force_n": a.max_normal_force_n,
                    "engaged_fraction": a.engaged_fraction,
                    "contact_losses": a.contact_losses,
                });
                self.json(Ch::PlotAttempt, env, &v)?;
            }
            Event::QUpdated(q) => {
                self.log(
                    env,
                    log::Level::Info,
                    format!(
                        "Q[cluster {}][s {}][a {}]: {:.4} → {:.4} (r {:+})",
                        q.cluster, q.s, q.a, q.q_old, q.q_new, q.r
                    ),
                )?;
                let table = state.learner.tables.get(q.cluster as usize);
                let row = table
                    .and_then(|t| t.q.get(q.s as usize))
                    .cloned()
                    .unwrap_or_default();
                let force = table
                    .and_then(|t| t.actions.get(q.a as usize))
                    .map(|a| a.target_force_n);
                let v = json!({
                    "sim_time_ns": t,
                    "cluster": q.cluster,
                    "s": q.s,
                    "a": q.a,
                    "target_force_n": force,
                    "r": q.r,
                    "alpha": q.alpha,
                    "gamma": q.gamma,
                    "q_old": q.q_old,
                    "q_new": q.q_new,
                    "q_row": row,
                });
                self.json(Ch::PlotQ, env, &v)?;
            }
            Event::RunFinished(r) => self.log(
                env,
                if r.success {
                    log::Level::Info
                } else {
                    log::Level::Warning
                },
                format!("run finished: {}", r.summary),
            )?,
            Event::WorldStepped(w) => {
                let names = self.arm.joint_names();
                let msg = JointStates {
                    timestamp: ts(t),
                    joints: (0..DOF)
                        .map(|i| JointState {
                            name: names[i].clone(),
                            position: Some(w.q[i]),
                            velocity: Some(w.qd[i]),
                            acceleration: None,
                            effort: Some(w.tau_applied_nm[i]),
                        })
                        .collect(),
                };
                self.proto(Ch::Joints, env, &msg)?;
                let v = json!({
                    "sim_time_ns": t,
                    "normal_force_n": w.normal_force_n,
                    "contact_force_n": xyz(w.contact_force_n),
                    "in_contact": w.in_contact,
                    "blade_engaged": w.blade_engaged,
                    "contact_object": w.contact_object,
                    "tool_in_world_m": xyz(w.tool_in_world_m),
                });
                self.json(Ch::PlotContact, env, &v)?;
                if t >= self.next_view_ns {
                    self.next_view_ns = t - t % (NS_PER_S / VIEW_RATE_HZ) + NS_PER_S / VIEW_RATE_HZ;
                    self.transforms(env, state)?;
                    self.contact_arrow(env, w)?;
                    if self.vegetable_dirty {
                        self.vegetable_scene(env, state)?;
                    }
                }
            }
            Event::WrenchSampled(w) => {
                let v = json!({
                    "sim_time_ns": t,
                    "force_n": xyz(w.force_n),
                    "torque_nm": xyz(w.torque_nm),
                });
                self.json(Ch::PlotWrench, env, &v)?;
            }
            Event::SkillCommanded(c) => {
                let skill = state.exec.skill.as_ref();
                let v = json!({
                    "sim_time_ns": t,
                    "attempt": skill.map(|s| s.attempt),
                    "skill_index": skill.map(|s| s.skill_index),
                    "skill": skill.map(|s| s.skill.name()),
                    "target_force_n": skill.map(|s| s.target_force_n),
                    "desired_force_n": c.desired_force_n,
                    "measured_normal_force_n": c.measured_normal_force_n,
                    "measured_tangential_force_n": c.measured_tangential_force_n,
                    "sensed_contact": c.sensed_contact,
                    "sensed_engaged": c.sensed_engaged,
                    "steady": c.steady,
                    "sliding": c.sliding,
                });
                self.json(Ch::PlotCommand, env, &v)?;
            }
            Event::ScenePerceived(s) => {
                let objects: Vec<Value> = s
                    .objects
                    .iter()
                    .map(|o| {
                        json!({
                            "object": o.object,
                            "name": self.object_name(o.object),
                            "seen_peeled_fraction": o.visible_peeled_fraction,
                            "peeled_cells_fraction": peeled_cells_fraction(state, o.object),
                            "state": o.state,
                        })
                    })
                    .collect();
                let task = model.task_object;
                let v = json!({
                    "sim_time_ns": t,
                    "frame": s.frame,
                    "task_seen_peeled_fraction": s.objects.iter().find(|o| o.object == task).map(|o| o.visible_peeled_fraction),
                    "task_peeled_cells_fraction": peeled_cells_fraction(state, task),
                    "objects": objects,
                });
                self.json(Ch::PlotPeeled, env, &v)?;
            }
            Event::ObjectChanged(c) => {
                let produce = self
                    .model
                    .objects
                    .get(c.object as usize)
                    .is_some_and(|o| o.class.kind == ObjectKind::Produce);
                match (&c.change, produce) {
                    (ObjectChange::CellsPeeled { .. } | ObjectChange::CellsDamaged { .. }, _) => {
                        self.vegetable_dirty = true
                    }
                    (_, true) => self.vegetable_scene(env, state)?,
                    (_, false) => self.objects_scene(env, state)?,
                }
            }
        }
        Ok(())
    }

    fn object_name(&self, id: ObjectId) -> String {
        self.model
            .objects
            .get(id as usize)
            .map_or_else(|| format!("object {id}"), |o| o.name.clone())
    }

    fn transforms(&mut self, env: &Envelope, state: &State) -> Result<(), ExportError> {
        let t = ts(env.sim_time_ns);
        let arm = self.arm;
        let poses = arm.fk_all(&state.robot.q);
        let links = arm.body_links();
        let tf = |parent: &str, child: &str, p: &Isometry3<f64>| FrameTransform {
            timestamp: t,
            parent_frame_id: parent.to_string(),
            child_frame_id: child.to_string(),
            translation: fx_vec(&p.translation.vector),
            rotation: fx_quat(&p.rotation),
        };
        let mut transforms = Vec::with_capacity(DOF + 2);
        let mut parent_pose = Isometry3::identity();
        let mut parent = self.root.as_str();
        for i in 0..DOF {
            let rel = parent_pose.inverse() * poses[i];
            transforms.push(tf(parent, &links[i], &rel));
            parent = &links[i];
            parent_pose = poses[i];
        }
        let tip = arm.tip_link();
        if tip != links[DOF - 1] {
            transforms.push(tf(&links[DOF - 1], tip, &arm.tip_offset()));
        }
        let tool = self.world.held_geometry(state.robot.grasped).tip_in_hand_m;
        transforms.push(tf(
            tip,
            TOOL_FRAME,
            &Isometry3::from_parts(tool.into(), UnitQuaternion::identity()),
        ));
        self.proto(Ch::Tf, env, &FrameTransforms { transforms })
    }

    fn arm_scene(&mut self, env: &Envelope) -> Result<(), ExportError> {
        let t = ts(env.sim_time_ns);
        let arm = self.arm;
        let links = arm.body_links();
        let red = color(ARM_RGB, 1.0);
        let grey = color(JOINT_RGB, 1.0);
        let entity = |frame: &str, id: String| SceneEntity {
            timestamp: t,
            frame_id: frame.to_string(),
            id,
            frame_locked: true,
            ..Default::default()
        };
        let mut entities = Vec::with_capacity(DOF + 2);
        // The mount: from the root to the first joint.
        let mut mount = entity(&self.root, format!("link:{}", self.root));
        mount.cylinders.extend(segment_cylinder(
            Vector3::zeros(),
            arm.joint_origin(0).translation.vector,
            LINK_DIAMETER_M,
            grey,
        ));
        entities.push(mount);
        for (i, link) in links.iter().enumerate() {
            // The link runs from its joint to the next joint (the last one to the hand).
            let next = if i + 1 < DOF {
                arm.joint_origin(i + 1).translation.vector
            } else {
                arm.tip_offset().translation.vector
            };
            let mut e = entity(link, format!("link:{link}"));
            e.cylinders.extend(segment_cylinder(
                Vector3::zeros(),
                next,
                LINK_DIAMETER_M,
                red,
            ));
            e.spheres
                .push(sphere(Vector3::zeros(), LINK_DIAMETER_M * 1.15, grey));
            entities.push(e);
        }
        let mut hand = entity(arm.tip_link(), "hand".into());
        hand.cylinders.extend(segment_cylinder(
            Vector3::zeros(),
            Vector3::new(0.0, 0.0, HAND_INERTIA_HEIGHT_M),
            2.0 * HAND_INERTIA_RADIUS_M,
            grey,
        ));
        entities.push(hand);
        self.proto(
            Ch::SceneArm,
            env,
            &SceneUpdate {
                deletions: Vec::new(),
                entities,
            },
        )
    }

    /// Every rigid (non-produce) object: boxes, cylinders, spheres of the database.
    fn objects_scene(&mut self, env: &Envelope, state: &State) -> Result<(), ExportError> {
        let t = ts(env.sim_time_ns);
        let mut update = SceneUpdate::default();
        for (o, os) in self.model.objects.iter().zip(&state.objects) {
            if o.class.kind == ObjectKind::Produce {
                continue;
            }
            if !os.present {
                update.deletions.push(SceneEntityDeletion {
                    timestamp: t,
                    r#type: scene_entity_deletion::Type::MatchingId as i32,
                    id: o.name.clone(),
                });
                continue;
            }
            let held = os.attached_to_hand;
            let (frame, pose) = if held {
                (
                    self.arm.tip_link().to_string(),
                    Isometry3::from_parts(
                        Vector3::from(state.robot.grasp_in_hand_m).into(),
                        UnitQuaternion::identity(),
                    ),
                )
            } else {
                (self.root.clone(), yaw_pose(os.position_m, os.yaw_rad))
            };
            let c = color(o.class.detection.color_rgb, 1.0);
            let mut e = SceneEntity {
                timestamp: t,
                frame_id: frame,
                id: o.name.clone(),
                frame_locked: held,
                ..Default::default()
            };
            let cl = &o.class;
            match cl.shape {
                Shape::Box => {
                    let s = cl.size_m.unwrap_or([cl.detection.size_m; 3]);
                    // In the hand a tool's length runs along the hand's z axis (the world's
                    // held-tool convention), its blade width along y.
                    let size = if held {
                        Vector3::new(s[2], s[1], s[0])
                    } else {
                        Vector3::new(s[0], s[1], s[2])
                    };
                    e.cubes.push(CubePrimitive {
                        pose: fx_pose(&pose),
                        size: fx_vec(&size),
                        color: c,
                    });
                }
                Shape::Cylinder => e.cylinders.push(CylinderPrimitive {
                    pose: fx_pose(&pose),
                    size: fx_vec(&Vector3::new(
                        2.0 * cl.radius_m,
                        2.0 * cl.radius_m,
                        cl.length_m,
                    )),
                    bottom_scale: 1.0,
                    top_scale: 1.0,
                    color: c,
                }),
                Shape::Sphere => e.spheres.push(SpherePrimitive {
                    pose: fx_pose(&pose),
                    size: fx_vec(&Vector3::repeat(2.0 * cl.radius_m)),
                    color: c,
                }),
                Shape::Capsule => capsule(
                    &mut e,
                    &pose,
                    cl.radius_m,
                    cl.length_m - 2.0 * cl.radius_m,
                    c,
                ),
            }
            update.entities.push(e);
        }
        self.proto(Ch::SceneObjects, env, &update)
    }

    /// Every produce object: its capsule and its peeled and damaged skin cells.
    fn vegetable_scene(&mut self, env: &Envelope, state: &State) -> Result<(), ExportError> {
        self.vegetable_dirty = false;
        let t = ts(env.sim_time_ns);
        let mut update = SceneUpdate::default();
        for (o, os) in self.model.objects.iter().zip(&state.objects) {
            let (Some(pm), Some(ind)) = (self.world.produce(o.id), os.individual.as_ref()) else {
                continue;
            };
            if !os.present {
                update.deletions.push(SceneEntityDeletion {
                    timestamp: t,
                    r#type: scene_entity_deletion::Type::MatchingId as i32,
                    id: o.name.clone(),
                });
                continue;
            }
            let held = os.attached_to_hand;
            let (frame, pose) = if held {
                (
                    self.arm.tip_link().to_string(),
                    Isometry3::from_parts(
                        Vector3::from(state.robot.grasp_in_hand_m).into(),
                        UnitQuaternion::identity(),
                    ),
                )
            } else {
                (self.root.clone(), yaw_pose(os.position_m, os.yaw_rad))
            };
            let det = &o.class.detection;
            let mut e = SceneEntity {
                timestamp: t,
                frame_id: frame,
                id: o.name.clone(),
                frame_locked: held,
                ..Default::default()
            };
            capsule(
                &mut e,
                &pose,
                pm.radius_m,
                pm.cylinder_length_m,
                color(det.color_rgb, 1.0),
            );
            let peeled_rgb = det.changed_color_rgb.unwrap_or(PEELED_DEFAULT_RGB);
            for (value, rgb) in [(CELL_PEELED, peeled_rgb), (CELL_DAMAGED, DAMAGED_RGB)] {
                let points = skin_triangles(
                    pm.radius_m,
                    pm.grid_length_m,
                    ind.axial_cells,
                    ind.angular_cells,
                    &ind.skin,
                    value,
                );
                if !points.is_empty() {
                    e.triangles.push(TriangleListPrimitive {
                        pose: fx_pose(&pose),
                        points,
                        color: color(rgb, 1.0),
                        colors: Vec::new(),
                        indices: Vec::new(),
                    });
                }
            }
            update.entities.push(e);
        }
        self.proto(Ch::SceneVegetable, env, &update)
    }

    fn demonstrator(&self, env: &Envelope, f: &DemoFramePerceived) -> SceneUpdate {
        let t = ts(env.sim_time_ns);
        let mut by_joint: BTreeMap<u8, Vector3<f64>> = BTreeMap::new();
        for j in &f.joints {
            by_joint.insert(j.joint, Vector3::from(j.position_m));
        }
        let mut points = Vec::new();
        for (a, b) in KINECT_BONES {
            if let (Some(pa), Some(pb)) = (by_joint.get(&a), by_joint.get(&b)) {
                for p in [pa, pb] {
                    points.push(Point3 {
                        x: p.x,
                        y: p.y,
                        z: p.z,
                    });
                }
            }
        }
        let blue = color(SKELETON_RGB, 1.0);
        let mut e = SceneEntity {
            timestamp: t,
            frame_id: self.root.clone(),
            id: "skeleton".into(),
            ..Default::default()
        };
        if !points.is_empty() {
            e.lines.push(LinePrimitive {
                r#type: line_primitive::Type::LineList as i32,
                pose: fx_pose(&Isometry3::identity()),
                thickness: 0.015,
                scale_invariant: false,
                points,
                color: blue,
                colors: Vec::new(),
                indices: Vec::new(),
            });
        }
        for p in by_joint.values() {
            e.spheres.push(sphere(*p, 0.03, blue));
        }
        let mut det = SceneEntity {
            timestamp: t,
            frame_id: self.root.clone(),
            id: "detections".into(),
            ..Default::default()
        };
        for d in &f.objects {
            let c = self
                .model
                .objects
                .get(d.object as usize)
                .map_or([255, 255, 255], |o| o.class.detection.color_rgb);
            let p = Vector3::from(d.centroid_m);
            det.spheres.push(sphere(p, 0.02, color(c, 0.8)));
            det.texts.push(TextPrimitive {
                pose: fx_pose(&Isometry3::from_parts(
                    (p + Vector3::new(0.0, 0.0, 0.04)).into(),
                    UnitQuaternion::identity(),
                )),
                billboard: true,
                font_size: 14.0,
                scale_invariant: true,
                color: color([255, 255, 255], 1.0),
                text: if d.state.is_empty() {
                    self.object_name(d.object)
                } else {
                    format!("{}: {}", self.object_name(d.object), d.state)
                },
            });
        }
        SceneUpdate {
            deletions: Vec::new(),
            entities: vec![e, det],
        }
    }

    fn contact_arrow(
        &mut self,
        env: &Envelope,
        w: &lfd_core::event::WorldStepped,
    ) -> Result<(), ExportError> {
        let f = Vector3::from(w.contact_force_n);
        let n = f.norm();
        let t = ts(env.sim_time_ns);
        if w.in_contact && n > 1e-6 {
            let rot = UnitQuaternion::rotation_between(&Vector3::x(), &f).unwrap_or_else(|| {
                UnitQuaternion::from_axis_angle(&Vector3::z_axis(), core::f64::consts::PI)
            });
            let len = (n * ARROW_M_PER_N).max(0.01);
            let e = SceneEntity {
                timestamp: t,
                frame_id: self.root.clone(),
                id: "contact_force".into(),
                arrows: vec![ArrowPrimitive {
                    pose: fx_pose(&Isometry3::from_parts(
                        Vector3::from(w.tool_in_world_m).into(),
                        rot,
                    )),
                    shaft_length: 0.8 * len,
                    shaft_diameter: 0.004,
                    head_length: 0.2 * len,
                    head_diameter: 0.01,
                    color: color(FORCE_RGB, 1.0),
                }],
                ..Default::default()
            };
            self.arrow_shown = true;
            self.proto(
                Ch::SceneContact,
                env,
                &SceneUpdate {
                    deletions: Vec::new(),
                    entities: vec![e],
                },
            )
        } else if self.arrow_shown {
            self.arrow_shown = false;
            self.proto(
                Ch::SceneContact,
                env,
                &SceneUpdate {
                    deletions: vec![SceneEntityDeletion {
                        timestamp: t,
                        r#type: scene_entity_deletion::Type::MatchingId as i32,
                        id: "contact_force".into(),
                    }],
                    entities: Vec::new(),
                },
            )
        } else {
            Ok(())
        }
    }

    /// Writes the truncation notice (if any) and closes the file; returns the message count.
    fn finish(
        mut self,
        last: Option<&Envelope>,
        truncated: Option<&str>,
    ) -> Result<u64, ExportError> {
        if let (Some(env), Some(t)) = (last, truncated) {
            self.log(
                env,
                log::Level::Warning,
                format!("{t}: the export ends here"),
            )?;
        }
        self.mcap.finish().map_err(|source| ExportError::Mcap {
            file: self.file.clone(),
            what: "the summary".into(),
            source,
        })?;
        Ok(self.messages)
    }
}

/// The Foxglove protobuf schema of a message type by its full name.
fn proto_schema(name: &str) -> Option<foxglove::Schema> {
    match name {
        "foxglove.FrameTransforms" => FrameTransforms::get_schema(),
        "foxglove.JointStates" => JointStates::get_schema(),
        "foxglove.SceneUpdate" => SceneUpdate::get_schema(),
        "foxglove.Log" => Log::get_schema(),
        _ => None,
    }
    .filter(|s| s.name == name)
}

/// A capsule along the local x axis of `pose`: a cylinder and two end spheres.
fn capsule(
    e: &mut SceneEntity,
    pose: &Isometry3<f64>,
    radius_m: f64,
    cylinder_length_m: f64,
    c: Option<Color>,
) {
    let along_x = UnitQuaternion::from_axis_angle(&Vector3::y_axis(), core::f64::consts::FRAC_PI_2);
    let half = 0.5 * cylinder_length_m.max(0.0);
    if half > 0.0 {
        e.cylinders.push(CylinderPrimitive {
            pose: fx_pose(&(pose * Isometry3::from_parts(Vector3::zeros().into(), along_x))),
            size: fx_vec(&Vector3::new(2.0 * radius_m, 2.0 * radius_m, 2.0 * half)),
            bottom_scale: 1.0,
            top_scale: 1.0,
            color: c,
        });
    }
    for s in [-half, half] {
        let centre = pose
            .transform_point(&Vector3::new(s, 0.0, 0.0).into())
            .coords;
        e.spheres.push(sphere(centre, 2.0 * radius_m, c));
    }
}

/// Fraction of all skin cells of `object` that are peeled (world truth; None without skin).
fn peeled_cells_fraction(state: &State, object: ObjectId) -> Option<f64> {
    let ind = state.objects.get(object as usize)?.individual.as_ref()?;
    let n = ind.skin.len();
    (n > 0).then(|| ind.peeled_cells as f64 / n as f64)
}

/// Triangles (object frame, x along the axis) covering every skin cell whose value is
/// `value`; cell (i, j) spans the axial interval i of the grid (centred on the capsule) and
/// the angle interval j from the object's side axis towards up, drawn 0.4% outside the skin
/// so it shows over the capsule.
fn skin_triangles(
    radius_m: f64,
    grid_length_m: f64,
    axial: u16,
    angular: u16,
    skin: &[u8],
    value: u8,
) -> Vec<Point3> {
    let (n_ax, n_ang) = (axial as usize, angular as usize);
    if n_ax == 0 || n_ang == 0 || skin.len() != n_ax * n_ang {
        return Vec::new();
    }
    let r = radius_m * 1.004;
    let cell_l = grid_length_m / n_ax as f64;
    let d_th = 2.0 * core::f64::consts::PI / n_ang as f64;
    let rim: Vec<(f64, f64)> = (0..=n_ang)
        .map(|j| {
            let th = j as f64 * d_th;
            (r * libm::cos(th), r * libm::sin(th))
        })
        .collect();
    let mut out = Vec::new();
    for (idx, _) in skin.iter().enumerate().filter(|(_, v)| **v == value) {
        let (i, j) = (idx / n_ang, idx % n_ang);
        let s0 = -0.5 * grid_length_m + i as f64 * cell_l;
        let s1 = s0 + cell_l;
        let p = |s: f64, k: usize| Point3 {
            x: s,
            y: rim[k].0,
            z: rim[k].1,
        };
        out.extend([
            p(s0, j),
            p(s1, j),
            p(s1, j + 1),
            p(s0, j),
            p(s1, j + 1),
            p(s0, j + 1),
        ]);
    }
    out
}

/// Writes the Foxglove view of `reader` to `out`.
pub fn export_foxglove(reader: &LogReader, out: &Path) -> Result<Written, ExportError> {
    let name = reader.name().to_string();
    let model_err = |message: String| ExportError::Model {
        file: name.clone(),
        message,
    };
    let model = Model::compile(&reader.sources(), Some(reader.run_meta().seed))
        .map_err(|e| model_err(e.to_string()))?;
    let robot = &model.sources.robot;
    let arm = ArmModel::from_urdf(&robot.text, lfd_sim::TIP_LINK)
        .map_err(|e| model_err(format!("{}: {e}", robot.path)))?;
    let world = WorldModel::compile(&model, arm).map_err(|e| model_err(e.to_string()))?;
    let truncated = truncation_of(reader);
    let mut meta = BTreeMap::new();
    meta.insert("source_log".to_string(), name.clone());
    meta.insert("scenario".to_string(), model.spec.name.clone());
    meta.insert("seed".to_string(), reader.run_meta().seed.to_string());
    meta.insert("view_rate_hz".to_string(), VIEW_RATE_HZ.to_string());
    meta.insert(
        "last_seq".to_string(),
        reader
            .toc()
            .last_seq
            .map_or(String::new(), |s| s.to_string()),
    );
    meta.insert(
        "truncated".to_string(),
        truncated.clone().unwrap_or_default(),
    );
    let mut written = Written {
        events: 0,
        last_seq: None,
        last_sim_time_ns: 0,
        records: 0,
        files: vec![out.to_path_buf()],
        truncated: truncated.clone(),
    };
    write_atomically(out, |w, partial| {
        let mut fox = Fox::new(w, &partial.display().to_string(), &model, &world, meta)?;
        let mut state = State::initial(&model);
        let mut last: Option<Envelope> = None;
        if reader.toc().last_seq.is_some() {
            for env in reader.events_from(0)? {
                let env = env?;
                lfd_core::reduce(&model, &mut state, &env).map_err(|source| {
                    lfd_log::LogError::Reduce {
                        file: name.clone(),
                        source,
                    }
                })?;
                fox.on_event(&env, &state)?;
                written.events += 1;
                written.last_seq = Some(env.seq);
                written.last_sim_time_ns = env.sim_time_ns;
                last = Some(env);
            }
        }
        if let Some(env) = &last {
            if fox.vegetable_dirty {
                fox.vegetable_scene(env, &state)?;
            }
        }
        written.records = fox.finish(last.as_ref(), truncated.as_deref())?;
        Ok(())
    })?;
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_channel_has_a_schema() {
        for c in CHANNELS {
            match c.encoding {
                Encoding::Protobuf(name) => {
                    let s = proto_schema(name).unwrap_or_else(|| panic!("{name}"));
                    assert_eq!(s.encoding, "protobuf");
                    assert!(!s.data.is_empty());
                }
                Encoding::Json(name) => {
                    let s = json_schema(name);
                    assert_eq!(s["title"], name);
                    let props = s["properties"].as_object().unwrap();
                    assert!(props.contains_key("sim_time_ns"), "{name}");
                    for r in s["required"].as_array().unwrap() {
                        assert!(props.contains_key(r.as_str().unwrap()), "{name}: {r}");
                    }
                }
            }
        }
    }

    #[test]
    fn skin_triangles_cover_the_marked_cells_on_the_surface() {
        let (r, len, ax, ang) = (0.02, 0.1, 4u16, 8u16);
        let mut skin = vec![0u8; 32];
        skin[9] = CELL_PEELED; // i = 1, j = 1
        let pts = skin_triangles(r, len, ax, ang, &skin, CELL_PEELED);
        assert_eq!(pts.len(), 6);
        for p in &pts {
            let rad = (p.y * p.y + p.z * p.z).sqrt();
            assert!((rad - r * 1.004).abs() < 1e-12, "{rad}");
            assert!(p.x >= -0.025 - 1e-12 && p.x <= 0.0 + 1e-12, "{}", p.x);
            // angles between 45° and 90° (cell j = 1 of 8)
            assert!(p.y >= -1e-12 && p.z > 0.0);
        }
        assert!(skin_triangles(r, len, ax, ang, &skin, CELL_DAMAGED).is_empty());
    }

    #[test]
    fn timestamps_are_sim_time() {
        let t = ts(12_345_678_901).unwrap();
        assert_eq!(t.sec(), 12);
        assert_eq!(t.nsec(), 345_678_901);
    }
}
