//! The channels of a run, as `run.mcap` records them and the Foxglove WebSocket server serves
//! them: one definition, so that a file and a live view hold the same messages.
//!
//! - one channel per component (`/plant`, `/pi_x`, `/ref`, …), schema `cosim.<component>`:
//!   `{"time": t, "<variable>": value, …}` per communication point, a non-finite value as
//!   `null`; the schema gives every field's unit (`"unit"`, and `"description": "… [unit]"`),
//!   the channel metadata repeats them as `unit.<variable>`;
//! - with a native MuJoCo plant, its 3D scene: `/scene/transforms` (`foxglove.FrameTransforms`:
//!   every body's world pose, frame id = body name, parent `world`) per point,
//!   `/scene/geometry` (`foxglove.SceneUpdate`: one entity per geom, locked to its body's frame)
//!   once, and `/scene/qpos` (`cosim.qpos`: the joint positions the poses come from);
//! - `/metrics` (`cosim.metrics`): the outcome and the metrics, once at the end.
//!
//! Every message is JSON with a JSON Schema (`jsonschema`), which Foxglove, PlotJuggler and the
//! `mcap` readers decode without generated code; Foxglove draws the two `foxglove.*` schemas in
//! its 3D panel by their name. A row handed to [`RunChannels::encode`] is the bus, then `qpos`,
//! then the body poses ([`RunChannels::columns`] numbers).

use std::collections::BTreeMap;

use mujoco_plant::{POSE_LEN, Scene, Shape};

use cosim_core::engine::Signal;
use cosim_core::observer::Pose;

/// A channel's description: what MCAP's schema and channel records and the Foxglove
/// `advertise` message carry.
#[derive(Debug, Clone, PartialEq)]
pub struct ChannelSpec {
    pub topic: String,
    pub schema_name: String,
    /// JSON Schema text.
    pub schema: String,
    pub metadata: BTreeMap<String, String>,
}

/// What a channel's messages are made from.
#[derive(Debug, Clone)]
enum Content {
    /// A component's fields: JSON key (quoted once, here) and bus column.
    Component(Vec<(String, usize)>),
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
    /// Body frame ids, JSON-quoted (`world` first).
    bodies: Vec<String>,
    nq: usize,
    /// The `SceneUpdate` message (its time is 0: the geometry does not change).
    geometry: Vec<u8>,
}

impl RunChannels {
    /// The channels of a run with these signals and, if the system has a native plant that is
    /// drawn, its scene.
    pub fn new(signals: &[Signal], scene: Option<&Scene>, qpos_len: usize) -> Self {
        let mut specs = Vec::new();
        let mut contents = Vec::new();
        // Components in the order their first signal appears.
        let mut components: Vec<(String, Vec<(String, usize)>)> = Vec::new();
        for (i, s) in signals.iter().enumerate() {
            let Some((component, field)) = s.name.split_once('.') else {
                continue;
            };
            match components.iter_mut().find(|(c, _)| c == component) {
                Some((_, fields)) => fields.push((field.to_string(), i)),
                None => components.push((component.to_string(), vec![(field.to_string(), i)])),
            }
        }
        for (component, fields) in components {
            specs.push(ChannelSpec {
                topic: format!("/{component}"),
                schema_name: format!("cosim.{component}"),
                schema: component_schema(&component, &fields, signals),
                metadata: fields
                    .iter()
                    .map(|(f, i)| (format!("unit.{f}"), signals[*i].unit.clone()))
                    .collect(),
            });
            // Field names are MJCF and FMU variable names: quote them as JSON does, once.
            contents.push(Content::Component(
                fields.into_iter().map(|(f, i)| (quoted(&f), i)).collect(),
            ));
        }
        let (bodies, nq, geometry) = match scene {
            Some(scene) => {
                for (topic, name, schema, content) in [
                    (
                        "/scene/transforms",
                        "foxglove.FrameTransforms",
                        frame_transforms_schema(),
                        Content::Transforms,
                    ),
                    (
                        "/scene/geometry",
                        "foxglove.SceneUpdate",
                        scene_update_schema(),
                        Content::Geometry,
                    ),
                    ("/scene/qpos", "cosim.qpos", qpos_schema(), Content::Qpos),
                ] {
                    specs.push(ChannelSpec {
                        topic: topic.into(),
                        schema_name: name.into(),
                        schema: schema.to_string(),
                        metadata: BTreeMap::new(),
                    });
                    contents.push(content);
                }
                (
                    scene.bodies.iter().map(|b| quoted(b)).collect(),
                    qpos_len,
                    scene_update(scene),
                )
            }
            None => (Vec::new(), 0, Vec::new()),
        };
        specs.push(ChannelSpec {
            topic: "/metrics".into(),
            schema_name: "cosim.metrics".into(),
            schema: metrics_schema().to_string(),
            metadata: BTreeMap::new(),
        });
        contents.push(Content::Metrics);
        Self {
            specs,
            contents,
            time: signals.iter().position(|s| s.name == "time").unwrap_or(0),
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
                Content::Component(fields) => {
                    buffer.extend_from_slice(b"{\"time\":");
                    push_number(buffer, t);
                    for (key, i) in fields {
                        buffer.push(b',');
                        buffer.extend_from_slice(key.as_bytes());
                        buffer.push(b':');
                        push_number(buffer, row[*i]);
                    }
                    buffer.push(b'}');
                }
                Content::Transforms => self.transforms(row, t, buffer),
                Content::Qpos => {
                    buffer.extend_from_slice(b"{\"time\":");
                    push_number(buffer, t);
                    buffer.extend_from_slice(b",\"qpos\":[");
                    for (j, q) in row[self.signals..][..self.nq].iter().enumerate() {
                        if j > 0 {
                            buffer.push(b',');
                        }
                        push_number(buffer, *q);
                    }
                    buffer.extend_from_slice(b"]}");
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
        out.extend_from_slice(b"{\"transforms\":[");
        for (b, frame) in self.bodies.iter().enumerate().skip(1) {
            let p = &poses[b * POSE_LEN..][..POSE_LEN];
            if b > 1 {
                out.push(b',');
            }
            out.extend_from_slice(b"{\"timestamp\":");
            out.extend_from_slice(stamp.as_bytes());
            out.extend_from_slice(b",\"parent_frame_id\":\"world\",\"child_frame_id\":");
            out.extend_from_slice(frame.as_bytes());
            out.extend_from_slice(b",\"translation\":");
            push_vector(out, &["x", "y", "z"], &p[..3]);
            // MuJoCo's quaternion is (w, x, y, z); Foxglove's fields are named.
            out.extend_from_slice(b",\"rotation\":");
            push_vector(out, &["x", "y", "z", "w"], &[p[4], p[5], p[6], p[3]]);
            out.push(b'}');
        }
        out.extend_from_slice(b"]}");
    }
}

fn seconds_to_ns(t: f64) -> u64 {
    (t * 1e9).round().max(0.0) as u64
}

/// `{"sec":…,"nsec":…}`.
fn timestamp(t: f64) -> String {
    let ns = seconds_to_ns(t);
    format!(
        "{{\"sec\":{},\"nsec\":{}}}",
        ns / 1_000_000_000,
        ns % 1_000_000_000
    )
}

fn quoted(s: &str) -> String {
    serde_json::to_string(s).unwrap_or_default()
}

fn push_vector(out: &mut Vec<u8>, names: &[&str], values: &[f64]) {
    out.push(b'{');
    for (j, (n, v)) in names.iter().zip(values).enumerate() {
        if j > 0 {
            out.push(b',');
        }
        out.push(b'"');
        out.extend_from_slice(n.as_bytes());
        out.extend_from_slice(b"\":");
        push_number(out, *v);
    }
    out.push(b'}');
}

/// A number as JSON, as serde_json writes it (the shortest text that reads back to the same
/// f64); `null` if not finite.
pub fn push_number(out: &mut Vec<u8>, x: f64) {
    if x.is_finite() {
        // Writing into a Vec cannot fail.
        let _ = serde_json::to_writer(&mut *out, &x);
    } else {
        out.extend_from_slice(b"null");
    }
}

/// The `SceneUpdate` of the plant's geoms: one entity per geom, in its body's frame, locked to
/// it, forever. A capsule is a cylinder and two spheres; a plane a thin box (20 m where it is
/// infinite).
fn scene_update(scene: &Scene) -> Vec<u8> {
    use serde_json::{Value, json};
    let vec3 = |v: [f64; 3]| json!({ "x": v[0], "y": v[1], "z": v[2] });
    let colour = |c: [f32; 4]| json!({ "r": f64::from(c[0]), "g": f64::from(c[1]), "b": f64::from(c[2]), "a": f64::from(c[3]) });
    // The geom's offset, and a point along its z axis (for capsule ends).
    let pose = |pos: [f64; 3], q: [f64; 4]| json!({ "position": vec3(pos), "orientation": { "x": q[1], "y": q[2], "z": q[3], "w": q[0] } });
    let along_z = |pos: [f64; 3], q: [f64; 4], d: f64| {
        // z axis of the rotation q = (w, x, y, z).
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
    let entities: Vec<Value> = scene
        .geoms
        .iter()
        .map(|g| {
            let (mut cubes, mut spheres, mut cylinders) = (Vec::new(), Vec::new(), Vec::new());
            let c = colour(g.rgba);
            match &g.shape {
                Shape::Box { half } => cubes.push(json!({
                    "pose": pose(g.pos, g.quat),
                    "size": vec3(half.map(|h| 2.0 * h)),
                    "color": c,
                })),
                Shape::Plane { half } => {
                    let side = |h: f64| if h > 0.0 { 2.0 * h } else { 20.0 };
                    cubes.push(json!({
                        "pose": pose(g.pos, g.quat),
                        "size": vec3([side(half[0]), side(half[1]), 0.001]),
                        "color": c,
                    }));
                }
                Shape::Bounds { center, half } => cubes.push(json!({
                    "pose": pose(
                        [g.pos[0] + center[0], g.pos[1] + center[1], g.pos[2] + center[2]],
                        g.quat,
                    ),
                    "size": vec3(half.map(|h| 2.0 * h)),
                    "color": c,
                })),
                Shape::Sphere { radius } => spheres.push(json!({
                    "pose": pose(g.pos, g.quat),
                    "size": vec3([2.0 * radius; 3]),
                    "color": c,
                })),
                Shape::Ellipsoid { radii } => spheres.push(json!({
                    "pose": pose(g.pos, g.quat),
                    "size": vec3(radii.map(|r| 2.0 * r)),
                    "color": c,
                })),
                Shape::Cylinder {
                    radius,
                    half_length,
                } => cylinders.push(json!({
                    "pose": pose(g.pos, g.quat),
                    "size": vec3([2.0 * radius, 2.0 * radius, 2.0 * half_length]),
                    "bottom_scale": 1.0,
                    "top_scale": 1.0,
                    "color": c,
                })),
                Shape::Capsule {
                    radius,
                    half_length,
                } => {
                    cylinders.push(json!({
                        "pose": pose(g.pos, g.quat),
                        "size": vec3([2.0 * radius, 2.0 * radius, 2.0 * half_length]),
                        "bottom_scale": 1.0,
                        "top_scale": 1.0,
                        "color": c,
                    }));
                    for d in [-half_length, *half_length] {
                        spheres.push(json!({
                            "pose": pose(along_z(g.pos, g.quat, d), g.quat),
                            "size": vec3([2.0 * radius; 3]),
                            "color": c,
                        }));
                    }
                }
            }
            json!({
                "timestamp": { "sec": 0, "nsec": 0 },
                "frame_id": scene.bodies.get(g.body).cloned().unwrap_or_else(|| "world".into()),
                "id": format!("geom/{}", g.name),
                "lifetime": { "sec": 0, "nsec": 0 },
                "frame_locked": true,
                "metadata": [],
                "arrows": [],
                "cubes": cubes,
                "spheres": spheres,
                "cylinders": cylinders,
                "lines": [],
                "triangles": [],
                "texts": [],
                "models": [],
            })
        })
        .collect();
    serde_json::to_vec(&json!({ "deletions": [], "entities": entities })).unwrap_or_default()
}

/// The JSON Schema of one component's messages.
fn component_schema(component: &str, fields: &[(String, usize)], signals: &[Signal]) -> String {
    let mut properties = serde_json::Map::new();
    properties.insert(
        "time".into(),
        serde_json::json!({ "type": "number", "unit": "s", "description": "simulation time [s]" }),
    );
    for (field, i) in fields {
        let s = &signals[*i];
        let description = if s.description.is_empty() {
            format!("{} [{}]", s.name, s.unit)
        } else {
            format!("{} [{}]", s.description, s.unit)
        };
        properties.insert(
            field.clone(),
            serde_json::json!({
                "type": ["number", "null"],
                "unit": s.unit,
                "description": description,
            }),
        );
    }
    let mut required: Vec<String> = vec!["time".into()];
    required.extend(fields.iter().map(|(f, _)| f.clone()));
    serde_json::json!({
        "title": format!("cosim.{component}"),
        "description": format!("The signals of component '{component}' at one communication point"),
        "type": "object",
        "properties": properties,
        "required": required,
        "additionalProperties": false,
    })
    .to_string()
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

fn qpos_schema() -> serde_json::Value {
    serde_json::json!({
        "title": "cosim.qpos",
        "description": "The native plant's joint positions (MuJoCo's qpos), from which the body poses of /scene/transforms follow",
        "type": "object",
        "properties": {
            "time": { "type": "number", "unit": "s", "description": "simulation time [s]" },
            "qpos": { "type": "array", "items": { "type": ["number", "null"] } }
        },
        "required": ["time", "qpos"],
        "additionalProperties": false
    })
}

fn time_schema() -> serde_json::Value {
    serde_json::json!({
        "type": "object",
        "properties": {
            "sec": { "type": "integer", "minimum": 0 },
            "nsec": { "type": "integer", "minimum": 0, "maximum": 999_999_999 }
        },
        "required": ["sec", "nsec"]
    })
}

fn xyz_schema(fields: &[&str]) -> serde_json::Value {
    let properties: serde_json::Map<String, serde_json::Value> = fields
        .iter()
        .map(|f| ((*f).to_string(), serde_json::json!({ "type": "number" })))
        .collect();
    serde_json::json!({ "type": "object", "properties": properties, "required": fields })
}

/// Foxglove's `FrameTransforms` schema, as JSON Schema.
fn frame_transforms_schema() -> serde_json::Value {
    serde_json::json!({
        "title": "foxglove.FrameTransforms",
        "description": "An array of FrameTransform messages",
        "type": "object",
        "properties": {
            "transforms": {
                "type": "array",
                "items": {
                    "title": "foxglove.FrameTransform",
                    "description": "A transform between two reference frames in 3D space",
                    "type": "object",
                    "properties": {
                        "timestamp": time_schema(),
                        "parent_frame_id": { "type": "string" },
                        "child_frame_id": { "type": "string" },
                        "translation": xyz_schema(&["x", "y", "z"]),
                        "rotation": xyz_schema(&["x", "y", "z", "w"])
                    },
                    "required": ["timestamp", "parent_frame_id", "child_frame_id", "translation", "rotation"]
                }
            }
        },
        "required": ["transforms"]
    })
}

/// Foxglove's `SceneUpdate` schema, as JSON Schema (the primitives cosim writes; the other
/// arrays are present and empty).
fn scene_update_schema() -> serde_json::Value {
    let pose = serde_json::json!({
        "type": "object",
        "properties": {
            "position": xyz_schema(&["x", "y", "z"]),
            "orientation": xyz_schema(&["x", "y", "z", "w"])
        },
        "required": ["position", "orientation"]
    });
    let colour = xyz_schema(&["r", "g", "b", "a"]);
    let primitive = |extra: serde_json::Value| {
        let mut properties = serde_json::json!({
            "pose": pose,
            "size": xyz_schema(&["x", "y", "z"]),
            "color": colour,
        });
        if let (Some(p), Some(e)) = (properties.as_object_mut(), extra.as_object()) {
            p.extend(e.clone());
        }
        serde_json::json!({ "type": "object", "properties": properties, "required": ["pose", "size", "color"] })
    };
    let any_list = serde_json::json!({ "type": "array", "items": { "type": "object" } });
    serde_json::json!({
        "title": "foxglove.SceneUpdate",
        "description": "An update to the entities displayed in a 3D scene",
        "type": "object",
        "properties": {
            "deletions": any_list,
            "entities": {
                "type": "array",
                "items": {
                    "title": "foxglove.SceneEntity",
                    "type": "object",
                    "properties": {
                        "timestamp": time_schema(),
                        "frame_id": { "type": "string" },
                        "id": { "type": "string" },
                        "lifetime": time_schema(),
                        "frame_locked": { "type": "boolean" },
                        "metadata": any_list,
                        "arrows": any_list,
                        "cubes": { "type": "array", "items": primitive(serde_json::json!({})) },
                        "spheres": { "type": "array", "items": primitive(serde_json::json!({})) },
                        "cylinders": { "type": "array", "items": primitive(serde_json::json!({
                            "bottom_scale": { "type": "number" },
                            "top_scale": { "type": "number" }
                        })) },
                        "lines": any_list,
                        "triangles": any_list,
                        "texts": any_list,
                        "models": any_list
                    },
                    "required": ["timestamp", "frame_id", "id", "lifetime", "frame_locked"]
                }
            }
        },
        "required": ["deletions", "entities"]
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
