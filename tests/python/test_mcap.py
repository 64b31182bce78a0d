"""run.mcap, read with the `mcap` package (the reference Python reader): every channel's messages
validate against their JSON Schema, carry the units, and equal signals.csv row by row; the run's
metadata and metrics are there; the 3D scene's body poses are MuJoCo's, recomputed by the Python
`mujoco` package from the recorded joint positions; a 20 s NeuroArm run at 1 kHz stays well under
50 MB."""
import csv
import json
import subprocess

import jsonschema
import mujoco
import numpy as np
import pytest
from mcap.reader import make_reader

from conftest import FMU_DIR, ROOT, built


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


def read_mcap(path):
    with open(path, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        metadata = {m.name: m.metadata for m in reader.iter_metadata()}
        messages = [(channel, schema, msg) for schema, channel, msg in reader.iter_messages()]
    return summary, metadata, messages


@pytest.mark.parametrize("scenario,stop", [("crane_pi.toml", None), ("neuroarm_pid.toml", "2.0")])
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

    # One channel per component, JSON messages against a JSON Schema.
    components = sorted({n.split(".", 1)[0] for n in names if "." in n})
    topics = sorted(c.topic for c in summary.channels.values())
    scene = ["/scene/transforms", "/scene/geometry", "/scene/qpos"]
    assert topics == sorted([f"/{c}" for c in components] + ["/metrics"] + scene)
    validators = {}
    per_row = {}
    for channel, schema, msg in messages:
        assert schema.encoding == "jsonschema" and channel.message_encoding == "json"
        validator = validators.setdefault(schema.id, jsonschema.Draft202012Validator(json.loads(schema.data)))
        body = json.loads(msg.data)
        validator.validate(body)
        if channel.topic == "/metrics":
            assert body["metrics"] == run_json["metrics"] and body["outcome"] == "finished"
            continue
        if channel.topic.startswith("/scene/"):
            continue
        component = channel.topic[1:]
        # Units: in the schema and in the channel metadata, the CSV header's.
        props = json.loads(schema.data)["properties"]
        for field in body:
            if field != "time":
                assert props[field]["unit"] == units[f"{component}.{field}"]
                assert channel.metadata[f"unit.{field}"] == units[f"{component}.{field}"]
        # Simulation time: log and publish time are the communication point's, in ns.
        assert msg.log_time == msg.publish_time == round(body["time"] * 1e9)
        per_row.setdefault(body["time"], {}).update({f"{component}.{k}": v for k, v in body.items() if k != "time"})
    assert len(per_row) == len(rows)
    for row in rows:
        decoded = per_row[row[0]]
        for name, value in zip(names[1:], row[1:]):
            assert decoded[name] == value, (row[0], name)
    # Log times never go back.
    times = [m.log_time for _, _, m in messages]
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
    for channel, schema, msg in messages:
        by_topic.setdefault(channel.topic, []).append((schema, msg))

    m = mujoco.MjModel.from_xml_path(str(ROOT / "models" / model))
    d = mujoco.MjData(m)
    bodies = [m.body(i).name for i in range(m.nbody)]

    # The geometry: once, at time 0, Foxglove's SceneUpdate, every entity on a body's frame.
    [(schema, geometry)] = by_topic["/scene/geometry"]
    assert schema.name == "foxglove.SceneUpdate" and geometry.log_time == 0
    update = json.loads(geometry.data)
    jsonschema.Draft202012Validator(json.loads(schema.data)).validate(update)
    visible = [g for g in range(m.ngeom) if m.geom_group[g] <= 2]
    assert len(update["entities"]) == len(visible)
    assert {e["frame_id"] for e in update["entities"]} <= set(bodies)
    assert all(e["frame_locked"] for e in update["entities"])

    # Per point: the joint positions and the poses; the poses are mj_kinematics of the qpos.
    qpos = {msg.log_time: json.loads(msg.data)["qpos"] for _, msg in by_topic["/scene/qpos"]}
    transforms = by_topic["/scene/transforms"]
    assert transforms[0][0].name == "foxglove.FrameTransforms"
    validator = jsonschema.Draft202012Validator(json.loads(transforms[0][0].data))
    assert len(transforms) == len(qpos) > 10
    moved = 0.0
    for k, (_, msg) in enumerate(transforms):
        body = json.loads(msg.data)
        if k % 10 == 0:
            validator.validate(body)
        d.qpos[:] = qpos[msg.log_time]
        mujoco.mj_kinematics(m, d)
        frames = {tf["child_frame_id"]: tf for tf in body["transforms"]}
        assert sorted(frames) == sorted(bodies[1:])
        for b, name in enumerate(bodies[1:], start=1):
            tf = frames[name]
            assert tf["parent_frame_id"] == "world"
            assert tf["timestamp"]["sec"] * 10**9 + tf["timestamp"]["nsec"] == msg.log_time
            t, r = tf["translation"], tf["rotation"]
            np.testing.assert_allclose([t["x"], t["y"], t["z"]], d.xpos[b], rtol=0, atol=1e-9)
            np.testing.assert_allclose([r["w"], r["x"], r["y"], r["z"]], d.xquat[b], rtol=0, atol=1e-9)
        moved = max(moved, float(np.abs(d.qpos - m.qpos0).max()))
    assert moved > 1e-3, "the plant moved, so the poses were not all the initial ones"
    if model == "crane3d.xml":
        assert "payload" in bodies


def test_a_20_s_neuroarm_run_is_well_under_50_mb(cosim_bin, tmp_path):
    out = tmp_path / "run"
    run(cosim_bin, "neuroarm_pid.toml", out)
    size = (out / "run.mcap").stat().st_size
    assert size < 50e6, size
    print(f"run.mcap of neuroarm_pid (20 s at 1 kHz): {size / 1e6:.1f} MB")


def test_no_mcap_writes_none(cosim_bin, tmp_path):
    out = tmp_path / "run"
    run(cosim_bin, "crane_pi.toml", out, "--no-mcap")
    assert not (out / "run.mcap").exists()
