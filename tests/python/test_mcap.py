"""run.mcap, read with the `mcap` package (the reference Python reader), its protobuf decoder
(`mcap-protobuf-support`, which builds the message classes from the schemas the file carries)
and its ROS 2 decoder (`mcap-ros2-support`, which parses the `ros2msg` schema and reads CDR):
every channel decodes, the signals carry their units and equal signals.csv row by row; the run's
metadata and metrics are there; the 3D scene's body poses are MuJoCo's, recomputed by the Python
`mujoco` package from the recorded joint positions; a 20 s NeuroArm run at 1 kHz stays under
10 MB."""
import csv
import json
import subprocess

import jsonschema
import mujoco
import numpy as np
import pytest
from google.protobuf import descriptor_pb2
from mcap.decoder import DecoderFactory as McapDecoderFactory
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory
from mcap_ros2.decoder import DecoderFactory as Ros2DecoderFactory

from conftest import FMU_DIR, RECORDED_RUNS, ROOT, built, same_value


def run(cosim_bin, scenario, out, *extra):
    p = subprocess.run([str(cosim_bin), "run", str(ROOT / "scenarios" / scenario), "--no-telemetry",
                        "--quiet", "--out", str(out), *extra], capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    with open(out / "signals.csv", newline="") as f:
        rows = list(csv.reader(f))
    header = [h.rsplit(" [", 1) for h in rows[0]]
    names = [h[0] for h in header]
    units = {h[0]: h[1].rstrip("]") for h in header}
    return names, units, [[float(v) for v in r] for r in rows[1:]]


class JsonDecoder(McapDecoderFactory):
    """The JSON channel (/metrics), for `iter_decoded_messages`."""

    def decoder_for(self, message_encoding, schema):
        return json.loads if message_encoding == "json" else None


def read_mcap(path):
    """The summary, the metadata records and every message with its decoded body."""
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory(), Ros2DecoderFactory(), JsonDecoder()])
        summary = reader.get_summary()
        metadata = {m.name: m.metadata for m in reader.iter_metadata()}
        messages = [(channel, schema, msg, decoded)
                    for schema, channel, msg, decoded in reader.iter_decoded_messages()]
    return summary, metadata, messages


def signal_fields(channel):
    """signal name -> its field in /signals, from the channel metadata (`field.<signal>`)."""
    return {k[len("field."):]: v for k, v in channel.metadata.items() if k.startswith("field.")}


@pytest.mark.parametrize("scenario,stop", RECORDED_RUNS)
def test_mcap_channels_decode_and_equal_the_csv(cosim_bin, tmp_path, scenario, stop):
    built(FMU_DIR / "pi.fmu", "cargo fmu")
    out = tmp_path / "run"
    names, units, rows = run(cosim_bin, scenario, out, *(["--stop-time", stop] if stop else []))
    summary, metadata, messages = read_mcap(out / "run.mcap")

    # The run's metadata: the scenario and its signals with units, as run.json has them.
    run_json = json.loads((out / "run.json").read_text())
    assert metadata["run"]["name"] == run_json["name"]
    assert json.loads(metadata["run"]["signals"]) == run_json["signals"]
    assert json.loads(metadata["metrics"]["metrics"]) == run_json["metrics"]

    # One protobuf channel of every signal, the same as a ROS 2 JointState, the scene's three,
    # the metrics' JSON.
    topics = sorted(c.topic for c in summary.channels.values())
    scene = ["/scene/transforms", "/scene/geometry", "/scene/qpos"]
    assert topics == sorted(["/signals", "/ros2/signals", "/metrics"] + scene)
    signals, joint_states = [], []
    for channel, schema, msg, decoded in messages:
        if channel.topic == "/ros2/signals":
            assert (schema.name, schema.encoding, channel.message_encoding) == (
                "sensor_msgs/msg/JointState", "ros2msg", "cdr")
            stamp = decoded.header.stamp
            assert msg.log_time == msg.publish_time == stamp.sec * 10**9 + stamp.nanosec
            joint_states.append((channel, msg, decoded))
            continue
        if channel.topic == "/metrics":
            assert schema.encoding == "jsonschema" and channel.message_encoding == "json"
            body = decoded
            jsonschema.Draft202012Validator(json.loads(schema.data)).validate(body)
            assert body["metrics"] == run_json["metrics"] and body["outcome"] == "finished"
            continue
        assert schema.encoding == "protobuf" and channel.message_encoding == "protobuf"
        if channel.topic == "/signals":
            # Simulation time: log and publish time are the communication point's, in ns.
            assert msg.log_time == msg.publish_time == round(decoded.time * 1e9)
            signals.append((channel, schema, decoded))
    channel, schema, _ = signals[0]
    fields = signal_fields(channel)
    assert sorted(fields) == sorted(names[1:])

    # Units: in the channel metadata and in the schema (each field's comment, `[unit] name…`).
    for name in fields:
        assert channel.metadata[f"unit.{name}"] == units[name]
    fds = descriptor_pb2.FileDescriptorSet.FromString(schema.data)
    [file] = fds.file
    [message] = file.message_type
    assert f"{file.package}.{message.name}" == schema.name == "cosim.Signals"
    comments = {tuple(loc.path): loc.leading_comments for loc in file.source_code_info.location}
    by_field = {v: k for k, v in fields.items()}
    assert [f.name for f in message.field] == ["time"] + [fields[n] for n in names[1:]]
    for j, f in enumerate(message.field[1:], start=1):
        name = by_field[f.name]
        assert comments[(4, 0, 2, j)].startswith(f" [{units[name]}] {name}"), name

    # Every row, every value, as the CSV has it.
    assert len(signals) == len(rows)
    for row, (_, _, decoded) in zip(rows, signals):
        assert decoded.time == row[0]
        by_name = {n: getattr(decoded, f) for n, f in fields.items()}
        for name, value in zip(names[1:], row[1:]):
            assert same_value(by_name[name], value), (row[0], name)
    # The JointState: every signal but time by name, its unit in the channel metadata, every
    # row as the CSV has it.
    assert len(joint_states) == len(rows)
    for row, (channel, msg, decoded) in zip(rows, joint_states):
        assert list(decoded.name) == names[1:]
        assert msg.log_time == round(row[0] * 1e9)
        assert all(same_value(a, b) for a, b in zip(decoded.position, row[1:])), row[0]
        assert len(decoded.position) == len(row) - 1 and not decoded.velocity and not decoded.effort
    assert {n: joint_states[0][0].metadata[f"unit.{n}"] for n in names[1:]} == {n: units[n] for n in names[1:]}
    # Log times never go back.
    times = [m.log_time for _, _, m, _ in messages]
    assert times == sorted(times)


SCENES = [("crane_pi.toml", "crane3d.xml", None), ("neuroarm_pid.toml", "neuroarm.xml", "1.0")]


@pytest.mark.parametrize("scenario,model,stop", SCENES)
def test_the_scene_is_mujocos_kinematics_of_the_recorded_joint_positions(cosim_bin, tmp_path, scenario,
                                                                         model, stop):
    built(FMU_DIR / "pi.fmu", "cargo fmu")
    out = tmp_path / "run"
    run(cosim_bin, scenario, out, *(["--stop-time", stop] if stop else []))
    _, _, messages = read_mcap(out / "run.mcap")
    by_topic = {}
    for channel, schema, msg, decoded in messages:
        by_topic.setdefault(channel.topic, []).append((schema, msg, decoded))

    m = mujoco.MjModel.from_xml_path(str(ROOT / "models" / model))
    d = mujoco.MjData(m)
    bodies = [m.body(i).name for i in range(m.nbody)]

    # The geometry: once, at time 0, Foxglove's SceneUpdate, every entity on a body's frame.
    [(schema, geometry, update)] = by_topic["/scene/geometry"]
    assert schema.name == "foxglove.SceneUpdate" and geometry.log_time == 0
    visible = [g for g in range(m.ngeom) if m.geom_group[g] <= 2]
    assert len(update.entities) == len(visible)
    assert {e.frame_id for e in update.entities} <= set(bodies)
    assert all(e.frame_locked for e in update.entities)
    assert all(len(e.cubes) + len(e.spheres) + len(e.cylinders) > 0 for e in update.entities)

    # Per point: the joint positions and the poses; the poses are mj_kinematics of the qpos.
    qpos = {msg.log_time: list(q.qpos) for _, msg, q in by_topic["/scene/qpos"]}
    transforms = by_topic["/scene/transforms"]
    assert transforms[0][0].name == "foxglove.FrameTransforms"
    assert len(transforms) == len(qpos) > 10
    moved = 0.0
    for _, msg, body in transforms:
        d.qpos[:] = qpos[msg.log_time]
        mujoco.mj_kinematics(m, d)
        frames = {tf.child_frame_id: tf for tf in body.transforms}
        assert sorted(frames) == sorted(bodies[1:])
        for b, name in enumerate(bodies[1:], start=1):
            tf = frames[name]
            assert tf.parent_frame_id == "world"
            assert tf.timestamp.ToNanoseconds() == msg.log_time
            t, r = tf.translation, tf.rotation
            np.testing.assert_allclose([t.x, t.y, t.z], d.xpos[b], rtol=0, atol=1e-9)
            np.testing.assert_allclose([r.w, r.x, r.y, r.z], d.xquat[b], rtol=0, atol=1e-9)
        moved = max(moved, float(np.abs(d.qpos - m.qpos0).max()))
    assert moved > 1e-3, "the plant moved, so the poses were not all the initial ones"
    if model == "crane3d.xml":
        assert "payload" in bodies


def test_a_20_s_neuroarm_run_is_under_10_mb(cosim_bin, tmp_path):
    out = tmp_path / "run"
    run(cosim_bin, "neuroarm_pid.toml", out)
    size = (out / "run.mcap").stat().st_size
    assert size < 10e6, size
    print(f"run.mcap of neuroarm_pid (20 s at 1 kHz): {size / 1e6:.1f} MB")


def test_no_mcap_writes_none(cosim_bin, tmp_path):
    out = tmp_path / "run"
    run(cosim_bin, "crane_pi.toml", out, "--no-mcap")
    assert not (out / "run.mcap").exists()
