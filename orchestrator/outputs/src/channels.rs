//! The channels of a run, as `run.mcap` records them and the Foxglove WebSocket server serves
//! them: one definition, so that a file and a live view hold the same messages.
//!
//! - `/signals` (`cosim.Signals`, protobuf): one message per communication point holding every
//!   signal, a flat `double` per signal (`time` first, then `plant.x` as `plant_x`, …; see
//!   [`crate::proto`]). Each field's comment in the schema gives its unit and description; the
//!   channel metadata maps each signal to its unit (`unit.<signal>`) and its field
//!   (`field.<signal>`). A non-finite value stays what it is (protobuf doubles carry NaN).
//! - `/ros2/signals` (`sensor_msgs/msg/JointState`, ROS 2 CDR): the same values again, `name`
//!   the signals' names and `position` their values, for the tools that plot ROS 2 messages by
//!   themselves: Rerun makes it `Scalars` with one named series per signal, PlotJuggler one
//!   series per name, and ROS 2's rosbag2 reads it (see [`crate::ros2`]);
//! - with a native MuJoCo plant, its 3D scene, in the Foxglove SDK's protobuf schemas:
//!   `/scene/transforms` (`foxglove.FrameTransforms`: every body's world pose, frame id = body
//!   name, parent `world`) per point, `/scene/geometry` (`foxglove.SceneUpdate`: one entity per
//!   geom, locked to its body's frame) once, and `/scene/qpos` (`cosim.Qpos`: the joint
//!   positions the poses come from);
//! - `/metrics` (`cosim.metrics`, JSON with a JSON Schema): the outcome and the metrics, once at
//!   the end.
//!
//! One message per point rather than one per component: on a chain of 100 FMUs of 3 signals
//! that is one SDK call and one MCAP record header (31 bytes) per point instead of a hundred,
//! each of which would have carried 36 bytes of values (time and 3 doubles, with their keys).
//! Foxglove plots `/signals.plant_x` and PlotJuggler `/signals/plant_x`; Rerun's protobuf
//! reader keeps a `cosim.Signals` as one struct per point (fields it plots only through a lens),
//! which is why `/ros2/signals` exists.
//!
//! A row handed to [`RunChannels::encode`] is the bus, then `qpos`, then the body poses
//! ([`RunChannels::columns`] numbers).

use std::collections::{BTreeMap, BTreeSet};

use foxglove::Encode as _;
use foxglove::messages::{
    Color, CubePrimitive, CylinderPrimitive, FrameTransform, FrameTransforms, Pose as FoxPose,
    Quaternion, SceneEntity, SceneUpdate, SpherePrimitive, Timestamp, Vector3,
};
use mujoco_plant::{POSE_LEN, Scene, Shape};

use crate::{proto, ros2};
use cosim_core::engine::Signal;
use cosim_core::observer::Pose;

/// A channel's description: what MCAP's schema and channel records and the Foxglove
/// `advertise` message carry.
#[derive(Debug, Clone, PartialEq)]
pub struct ChannelSpec {
    pub topic: String,
    pub schema_name: String,
    /// `protobuf` (a serialized `FileDescriptorSet`), `ros2msg` or `jsonschema`.
    pub schema_encoding: String,
    pub schema: Vec<u8>,
    /// `protobuf`, `cdr` or `json`.
    pub message_encoding: String,
    pub metadata: BTreeMap<String, String>,
}

impl ChannelSpec {
    fn protobuf(topic: &str, schema: foxglove::Schema) -> Self {
        Self {
            topic: topic.into(),
            schema_name: schema.name,
            schema_encoding: schema.encoding,
            schema: schema.data.into_owned(),
            message_encoding: "protobuf".into(),
            metadata: BTreeMap::new(),
        }
    }

    /// The schema as the SDK's channels take it.
    pub fn sdk_schema(&self) -> foxglove::Schema {
        foxglove::Schema::new(
            self.schema_name.clone(),
            self.schema_encoding.clone(),
            self.schema.clone(),
        )
    }
}

/// What a channel's messages are made from.
#[derive(Debug, Clone)]
enum Content {
    /// `cosim.Signals`: each field's key and bus column, `time` first.
    Signals(Vec<(Vec<u8>, usize)>),
    /// The signals as a ROS 2 `JointState`, and their bus columns (all but `time`).
    JointStates(ros2::JointStates, Vec<usize>),
    Transforms,
    Geometry,
    Qpos,
    Metrics,
}

/// The channels of one run and how a row becomes their messages (see the module
/// documentation).
#[derive(Debug, Clone)]
pub struct RunChannels {
    specs: Vec<ChannelSpec>,
    contents: Vec<Content>,
    /// The bus column of `time`.
    time: usize,
    signals: usize,
    /// Body frame ids (`world` first).
    bodies: Vec<String>,
    nq: usize,
    /// The `SceneUpdate` message (its time is 0: the geometry does not change).
    geometry: Vec<u8>,
}

impl RunChannels {
    /// The channels of a run with these signals and, if the system has a native plant that is
    /// drawn, its scene.
    pub fn new(signals: &[Signal], scene: Option<&Scene>, qpos_len: usize) -> Self {
        let time = signals.iter().position(|s| s.name == "time").unwrap_or(0);
        let (signals_spec, keys) = signals_channel(signals, time);
        let (ros2_spec, ros2_content) = joint_states_channel(signals, time);
        let mut specs = vec![signals_spec, ros2_spec];
        let mut contents = vec![Content::Signals(keys), ros2_content];
        let (bodies, nq, geometry) = match scene {
            Some(scene) => {
                for (topic, schema, content) in [
                    (
                        "/scene/transforms",
                        FrameTransforms::get_schema(),
                        Content::Transforms,
                    ),
                    (
                        "/scene/geometry",
                        SceneUpdate::get_schema(),
                        Content::Geometry,
                    ),
                ] {
                    if let Some(schema) = schema {
                        specs.push(ChannelSpec::protobuf(topic, schema));
                        contents.push(content);
                    }
                }
                specs.push(ChannelSpec::protobuf("/scene/qpos", qpos_schema()));
                contents.push(Content::Qpos);
                (scene.bodies.clone(), qpos_len, scene_update(scene))
            }
            None => (Vec::new(), 0, Vec::new()),
        };
        specs.push(ChannelSpec {
            topic: "/metrics".into(),
            schema_name: "cosim.metrics".into(),
            schema_encoding: "jsonschema".into(),
            schema: metrics_schema().to_string().into_bytes(),
            message_encoding: "json".into(),
            metadata: BTreeMap::new(),
        });
        contents.push(Content::Metrics);
        Self {
            specs,
            contents,
            time,
            signals: signals.len(),
            bodies,
            nq,
            geometry,
        }
    }

    pub fn specs(&self) -> &[ChannelSpec] {
        &self.specs
    }

    /// Numbers per row: the bus, then (with a scene) `qpos` and the body poses.
    pub fn columns(&self) -> usize {
        self.signals
            + if self.bodies.is_empty() {
                0
            } else {
                self.nq + POSE_LEN * self.bodies.len()
            }
    }

    /// Appends a row (bus and pose) to `out`.
    pub fn push_row(&self, out: &mut Vec<f64>, bus: &[f64], pose: Option<&Pose>) {
        out.extend_from_slice(bus);
        if let Some(p) = pose.filter(|_| !self.bodies.is_empty()) {
            out.extend_from_slice(&p.qpos);
            out.extend_from_slice(&p.bodies);
        }
    }

    /// The row's simulation time, in nanoseconds.
    pub fn time_ns(&self, row: &[f64]) -> u64 {
        seconds_to_ns(row[self.time])
    }

    /// The channel of the scene's geometry and its one message, if there is a scene.
    pub fn geometry(&self) -> Option<(usize, &[u8])> {
        let c = self
            .contents
            .iter()
            .position(|c| matches!(c, Content::Geometry))?;
        Some((c, &self.geometry))
    }

    /// The channel of the metrics.
    pub fn metrics_channel(&self) -> usize {
        self.contents.len() - 1
    }

    /// The `/metrics` message.
    pub fn metrics_message(metrics: &[crate::metrics::StepMetrics], outcome: &str) -> Vec<u8> {
        let body = serde_json::json!({ "outcome": outcome, "metrics": metrics });
        serde_json::to_vec(&body).unwrap_or_default()
    }

    /// Encodes a row's messages into `buffer`, one channel at a time, for the channels
    /// `wanted` accepts, handing each to `f` (channel index, bytes). The geometry and the
    /// metrics are not per-row messages.
    pub fn encode<E>(
        &self,
        row: &[f64],
        buffer: &mut Vec<u8>,
        wanted: impl Fn(usize) -> bool,
        mut f: impl FnMut(usize, &[u8]) -> Result<(), E>,
    ) -> Result<(), E> {
        let t = row[self.time];
        for (c, content) in self.contents.iter().enumerate() {
            if !wanted(c) {
                continue;
            }
            buffer.clear();
            match content {
                Content::Signals(keys) => {
                    for (key, i) in keys {
                        proto::double(key, row[*i], buffer);
                    }
                }
                Content::JointStates(states, columns) => {
                    states.encode(seconds_to_ns(t), columns.iter().map(|&i| row[i]), buffer);
                }
                Content::Transforms => self.transforms(row, t, buffer),
                Content::Qpos => {
                    proto::double(proto::KEY_1, t, buffer);
                    proto::packed_doubles(2, &row[self.signals..][..self.nq], buffer);
                }
                Content::Geometry | Content::Metrics => continue,
            }
            f(c, buffer)?;
        }
        Ok(())
    }

    /// `foxglove.FrameTransforms`: every body but `world`, parent `world`.
    fn transforms(&self, row: &[f64], t: f64, out: &mut Vec<u8>) {
        let poses = &row[self.signals + self.nq..];
        let stamp = timestamp(t);
        let message = FrameTransforms {
            transforms: self
                .bodies
                .iter()
                .enumerate()
                .skip(1)
                .map(|(b, frame)| {
                    let p = &poses[b * POSE_LEN..][..POSE_LEN];
                    FrameTransform {
                        timestamp: Some(stamp),
                        parent_frame_id: "world".into(),
                        child_frame_id: frame.clone(),
                        translation: Some(vector([p[0], p[1], p[2]])),
                        // MuJoCo's quaternion is (w, x, y, z); Foxglove's fields are named.
                        rotation: Some(quaternion([p[3], p[4], p[5], p[6]])),
                    }
                })
                .collect(),
        };
        encode_into(&message, out);
    }
}

/// Encodes an SDK message at the end of `out` (a `Vec` grows as needed, so prost's only error,
/// a buffer too small, cannot happen).
fn encode_into(message: &impl foxglove::Encode, out: &mut Vec<u8>) {
    let _ = message.encode(out);
}

/// The `/signals` channel and, per field, its key and bus column.
fn signals_channel(signals: &[Signal], time: usize) -> (ChannelSpec, Vec<(Vec<u8>, usize)>) {
    let mut fields = vec![proto::Field {
        name: "time".into(),
        repeated: false,
        comment: "[s] simulation time".into(),
    }];
    let mut keys = vec![(proto::double_key(1), time)];
    let mut metadata = BTreeMap::new();
    let mut taken = BTreeSet::from(["time".to_string()]);
    for (i, s) in signals.iter().enumerate().filter(|(i, _)| *i != time) {
        // Signal names are MJCF and FMU variable names: made identifiers, kept apart.
        let mut name = proto::identifier(&s.name);
        while taken.contains(&name) {
            name.push('_');
        }
        taken.insert(name.clone());
        let comment = if s.description.is_empty() {
            format!("[{}] {}", s.unit, s.name)
        } else {
            format!("[{}] {}: {}", s.unit, s.name, s.description)
        };
        fields.push(proto::Field {
            name: name.clone(),
            repeated: false,
            comment,
        });
        keys.push((proto::double_key(fields.len()), i));
        metadata.insert(format!("unit.{}", s.name), s.unit.clone());
        metadata.insert(format!("field.{}", s.name), name);
    }
    let spec = ChannelSpec {
        topic: "/signals".into(),
        schema_name: format!("{}.Signals", proto::PACKAGE),
        schema_encoding: "protobuf".into(),
        schema: proto::schema("Signals", &fields),
        message_encoding: "protobuf".into(),
        metadata,
    };
    (spec, keys)
}

/// The `/ros2/signals` channel (see [`crate::ros2`]): the signals but `time`, which is the
/// stamp; the units in the channel metadata, as on `/signals`.
fn joint_states_channel(signals: &[Signal], time: usize) -> (ChannelSpec, Content) {
    let columns: Vec<usize> = (0..signals.len()).filter(|&i| i != time).collect();
    let states = ros2::JointStates::new(columns.iter().map(|&i| signals[i].name.as_str()));
    let metadata = columns
        .iter()
        .map(|&i| (format!("unit.{}", signals[i].name), signals[i].unit.clone()))
        .collect();
    let spec = ChannelSpec {
        topic: "/ros2/signals".into(),
        schema_name: ros2::SCHEMA_NAME.into(),
        schema_encoding: "ros2msg".into(),
        schema: ros2::SCHEMA.as_bytes().to_vec(),
        message_encoding: "cdr".into(),
        metadata,
    };
    (spec, Content::JointStates(states, columns))
}

fn qpos_schema() -> foxglove::Schema {
    let fields = [
        proto::Field {
            name: "time".into(),
            repeated: false,
            comment: "[s] simulation time".into(),
        },
        proto::Field {
            name: "qpos".into(),
            repeated: true,
            comment: "The native plant's joint positions (MuJoCo's qpos), from which the body \
                      poses of /scene/transforms follow"
                .into(),
        },
    ];
    foxglove::Schema::new(
        format!("{}.Qpos", proto::PACKAGE),
        "protobuf",
        proto::schema("Qpos", &fields),
    )
}

fn seconds_to_ns(t: f64) -> u64 {
    (t * 1e9).round().max(0.0) as u64
}

fn timestamp(t: f64) -> Timestamp {
    let ns = seconds_to_ns(t);
    let sec = u32::try_from(ns / 1_000_000_000).unwrap_or(u32::MAX);
    // Below 10^9 nanoseconds: nothing to carry, the timestamp is valid.
    Timestamp::new_checked(sec, (ns % 1_000_000_000) as u32).unwrap_or(Timestamp::MAX)
}

fn vector(v: [f64; 3]) -> Vector3 {
    Vector3 {
        x: v[0],
        y: v[1],
        z: v[2],
    }
}

/// From MuJoCo's (w, x, y, z).
fn quaternion(q: [f64; 4]) -> Quaternion {
    Quaternion {
        x: q[1],
        y: q[2],
        z: q[3],
        w: q[0],
    }
}

/// The `SceneUpdate` of the plant's geoms: one entity per geom, in its body's frame, locked to
/// it, forever. A capsule is a cylinder and two spheres; a plane a thin box (20 m where it is
/// infinite).
fn scene_update(scene: &Scene) -> Vec<u8> {
    let pose = |pos: [f64; 3], q: [f64; 4]| {
        Some(FoxPose {
            position: Some(vector(pos)),
            orientation: Some(quaternion(q)),
        })
    };
    // A point at distance d along the z axis of a geom at `pos` turned by q = (w, x, y, z)
    // (a capsule's ends).
    let along_z = |pos: [f64; 3], q: [f64; 4], d: f64| {
        let (w, x, y, z) = (q[0], q[1], q[2], q[3]);
        let axis = [
            2.0 * (x * z + w * y),
            2.0 * (y * z - w * x),
            1.0 - 2.0 * (x * x + y * y),
        ];
        [
            pos[0] + d * axis[0],
            pos[1] + d * axis[1],
            pos[2] + d * axis[2],
        ]
    };
    let entities = scene
        .geoms
        .iter()
        .map(|g| {
            let color = Some(Color {
                r: f64::from(g.rgba[0]),
                g: f64::from(g.rgba[1]),
                b: f64::from(g.rgba[2]),
                a: f64::from(g.rgba[3]),
            });
            let cube = |pos, size: [f64; 3]| CubePrimitive {
                pose: pose(pos, g.quat),
                size: Some(vector(size)),
                color,
            };
            let sphere = |pos, size: [f64; 3]| SpherePrimitive {
                pose: pose(pos, g.quat),
                size: Some(vector(size)),
                color,
            };
            let cylinder = |radius: f64, half_length: f64| CylinderPrimitive {
                pose: pose(g.pos, g.quat),
                size: Some(vector([2.0 * radius, 2.0 * radius, 2.0 * half_length])),
                bottom_scale: 1.0,
                top_scale: 1.0,
                color,
            };
            let mut entity = SceneEntity {
                frame_id: scene
                    .bodies
                    .get(g.body)
                    .cloned()
                    .unwrap_or_else(|| "world".into()),
                id: format!("geom/{}", g.name),
                // No lifetime: it stays.
                frame_locked: true,
                ..Default::default()
            };
            match &g.shape {
                Shape::Box { half } => entity.cubes.push(cube(g.pos, half.map(|h| 2.0 * h))),
                Shape::Plane { half } => {
                    let side = |h: f64| if h > 0.0 { 2.0 * h } else { 20.0 };
                    entity
                        .cubes
                        .push(cube(g.pos, [side(half[0]), side(half[1]), 0.001]));
                }
                Shape::Bounds { center, half } => entity.cubes.push(cube(
                    [
                        g.pos[0] + center[0],
                        g.pos[1] + center[1],
                        g.pos[2] + center[2],
                    ],
                    half.map(|h| 2.0 * h),
                )),
                Shape::Sphere { radius } => entity.spheres.push(sphere(g.pos, [2.0 * radius; 3])),
                Shape::Ellipsoid { radii } => {
                    entity.spheres.push(sphere(g.pos, radii.map(|r| 2.0 * r)));
                }
                Shape::Cylinder {
                    radius,
                    half_length,
                } => entity.cylinders.push(cylinder(*radius, *half_length)),
                Shape::Capsule {
                    radius,
                    half_length,
                } => {
                    entity.cylinders.push(cylinder(*radius, *half_length));
                    for d in [-half_length, *half_length] {
                        entity
                            .spheres
                            .push(sphere(along_z(g.pos, g.quat, d), [2.0 * radius; 3]));
                    }
                }
            }
            entity
        })
        .collect();
    let mut out = Vec::new();
    encode_into(
        &SceneUpdate {
            deletions: Vec::new(),
            entities,
        },
        &mut out,
    );
    out
}

fn metrics_schema() -> serde_json::Value {
    serde_json::json!({
        "title": "cosim.metrics",
        "description": "The run's outcome and its step-response metrics (as run.json's)",
        "type": "object",
        "properties": {
            "outcome": { "type": "string" },
            "metrics": { "type": "array", "items": { "type": "object" } }
        },
        "required": ["outcome", "metrics"]
    })
}

/// An observer's rows as [`RunChannels::encode`] takes them: the bus (at `step`) and, with a
/// drawn plant, its pose (at `pose`, which follows). The channels are made at the first
/// complete row, when `qpos`'s length is known.
#[derive(Debug, Default)]
pub struct RowAssembler {
    signals: Vec<Signal>,
    scene: Option<Scene>,
    made: bool,
    row: Vec<f64>,
}

/// A row, complete; `channels` is `Some` at the first one.
#[derive(Debug)]
pub struct Assembled<'a> {
    pub row: &'a [f64],
    pub channels: Option<RunChannels>,
}

impl RowAssembler {
    pub fn start(&mut self, signals: &[Signal]) {
        self.signals = signals.to_vec();
        self.made = false;
    }

    pub fn scene(&mut self, scene: &Scene) {
        self.scene = Some(scene.clone());
    }

    /// The bus of a point: the row, unless a pose is to follow.
    pub fn step(&mut self, values: &[f64]) -> Option<Assembled<'_>> {
        self.row.clear();
        self.row.extend_from_slice(values);
        if self.scene.is_some() {
            return None;
        }
        let channels = self.first(0);
        Some(Assembled {
            row: &self.row,
            channels,
        })
    }

    /// The pose of the point whose bus came last: the row.
    pub fn pose(&mut self, pose: &Pose) -> Option<Assembled<'_>> {
        self.scene.as_ref()?;
        self.row.extend_from_slice(&pose.qpos);
        self.row.extend_from_slice(&pose.bodies);
        let channels = self.first(pose.qpos.len());
        Some(Assembled {
            row: &self.row,
            channels,
        })
    }

    /// The channels, if no row came (a run that failed at its start): made now.
    pub fn unmade(&mut self) -> Option<RunChannels> {
        self.first(0)
    }

    fn first(&mut self, qpos_len: usize) -> Option<RunChannels> {
        if self.made {
            return None;
        }
        self.made = true;
        Some(RunChannels::new(
            &self.signals,
            self.scene.as_ref(),
            qpos_len,
        ))
    }
}
