"""run.mcap opened by Rerun, read back through Rerun's own Python reader (`rerun.chunk`), not
ours: `rerun mcap convert` (the rerun-sdk pinned in requirements.txt) makes an .rrd in which

- `/ros2/signals/position` holds Rerun `Scalars` by Rerun's own ROS 2 decoder, no lens needed:
  one scalar per signal at every point, the series named by the signals' names (`SeriesLines`),
  on the simulation-time timeline, equal to signals.csv, for crane_pi and NeuroArm runs;
- `/signals` holds one `cosim.Signals:message` per point, a struct of one float64 field per
  signal (Rerun keeps unknown protobuf messages so); a lens (`DeriveLens` to `Scalars`) gives
  the same series from it;
- `/scene/transforms` holds Rerun `Transform3D`s (child frame, parent frame, translation,
  quaternion) equal to the file's FrameTransforms (which tests/python/test_mcap.py checks
  against MuJoCo's kinematics), to float32 (Rerun's type for them)."""
import csv
import pathlib
import subprocess
import sys

import numpy as np
import pyarrow as pa
import pytest
import rerun as rr
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory
from rerun.chunk import DeriveLens, RrdReader, Selector

from conftest import FMU_DIR, RECORDED_RUNS, ROOT, built, same_value

#: The pinned rerun-sdk's command line, beside this interpreter.
RERUN = pathlib.Path(sys.executable).parent / "rerun"


def run_and_convert(cosim_bin, scenario, out, *extra):
    """Runs the scenario, converts run.mcap with `rerun mcap convert`; the CSV's names and rows
    and the .rrd's path."""
    p = subprocess.run([str(cosim_bin), "run", str(ROOT / "scenarios" / scenario), "--no-telemetry",
                        "--quiet", "--out", str(out), *extra], capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    rrd = out / "run.rrd"
    p = subprocess.run([str(RERUN), "mcap", "convert", str(out / "run.mcap"), "-o", str(rrd)],
                       capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    with open(out / "signals.csv", newline="") as f:
        rows = list(csv.reader(f))
    names = [h.rsplit(" [", 1)[0] for h in rows[0]]
    return names, [[float(v) for v in r] for r in rows[1:]], rrd


def column(chunks, entity, component):
    """A component's cells over the entity's chunks that have it, in log-time order, with those
    times (ns)."""
    cells = []
    for c in chunks:
        batch = c.to_record_batch()
        if c.entity_path == entity and component in batch.schema.names:
            times = batch.column("message_log_time").cast(pa.int64()).to_pylist()
            cells += zip(times, batch.column(component).to_pylist())
    assert cells, f"no {component} on {entity}"
    cells.sort(key=lambda tc: tc[0])
    return [t for t, _ in cells], [c for _, c in cells]


def channel_metadata(chunks, entity):
    """The MCAP channel metadata, as Rerun keeps it (`McapChannel:metadata`)."""
    for c in chunks:
        batch = c.to_record_batch()
        if c.entity_path == entity and "McapChannel:metadata" in batch.schema.names:
            [[pairs]] = batch.column("McapChannel:metadata").to_pylist()
            return {p["first"]: p["second"] for p in pairs}
    raise AssertionError(f"no channel metadata on {entity}")


@pytest.mark.parametrize("scenario,stop", RECORDED_RUNS)
def test_rerun_reads_every_signal_as_a_scalar_equal_to_the_csv(cosim_bin, tmp_path, scenario, stop):
    built(FMU_DIR / "pi.fmu", "cargo fmu")
    out = tmp_path / "run"
    names, rows, rrd = run_and_convert(cosim_bin, scenario, out, *(["--stop-time", stop] if stop else []))
    chunks = RrdReader(rrd).stream().to_chunks()

    # Rerun's ROS 2 decoder: Scalars, one per signal, named, at the point's time.
    times, cells = column(chunks, "/ros2/signals/position", "Scalars:scalars")
    _, series = column(chunks, "/ros2/signals/position", "SeriesLines:names")
    assert times == [round(r[0] * 1e9) for r in rows]
    assert all(s == names[1:] for s in series)
    assert len(cells) == len(rows)
    for cell, row in zip(cells, rows):
        assert len(cell) == len(row) - 1 and all(same_value(a, b) for a, b in zip(cell, row[1:])), row[0]

    # The protobuf message: one struct per point, every field a float64, and a lens makes each
    # field Scalars equal to the CSV column.
    metadata = channel_metadata(chunks, "/signals")
    fields = {k[len("field."):]: v for k, v in metadata.items() if k.startswith("field.")}
    assert sorted(fields) == sorted(names[1:])
    message = next(c.to_record_batch().schema.field("cosim.Signals:message") for c in chunks
                   if c.entity_path == "/signals" and c.num_rows > 1)
    struct = message.type.value_type
    assert [struct.field(i).name for i in range(struct.num_fields)] == ["time"] + [fields[n] for n in names[1:]]
    assert all(struct.field(i).type == pa.float64() for i in range(struct.num_fields))
    lenses = [DeriveLens("cosim.Signals:message", output_entity=f"/signals/{f}")
              .to_component(rr.Scalars.descriptor_scalars(), Selector(f".{f}"), cast_to="auto")
              for f in fields.values()]
    derived = RrdReader(rrd).stream().lenses(lenses).to_chunks()
    for j, name in enumerate(names[1:], start=1):
        _, cells = column(derived, f"/signals/{fields[name]}", "Scalars:scalars")
        assert len(cells) == len(rows)
        for cell, row in zip(cells, rows):
            assert len(cell) == 1 and same_value(cell[0], row[j]), (name, row[0])


def test_rerun_reads_the_scene_as_transforms(cosim_bin, tmp_path):
    built(FMU_DIR / "pi.fmu", "cargo fmu")
    out = tmp_path / "run"
    _, rows, rrd = run_and_convert(cosim_bin, "crane_pi.toml", out, "--stop-time", "2")
    chunks = RrdReader(rrd).stream().to_chunks()
    # The file's FrameTransforms, decoded by the mcap reader's protobuf decoder.
    expected = {}
    with open(out / "run.mcap", "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for _, _, msg, body in reader.iter_decoded_messages(topics=["/scene/transforms"]):
            for tf in body.transforms:
                expected.setdefault(tf.child_frame_id, []).append((
                    msg.log_time, tf.parent_frame_id,
                    [tf.translation.x, tf.translation.y, tf.translation.z],
                    [tf.rotation.x, tf.rotation.y, tf.rotation.z, tf.rotation.w]))
    assert "payload" in expected

    got = {}
    parts = [column(chunks, "/scene/transforms", f"Transform3D:{c}")
             for c in ("child_frame", "parent_frame", "translation", "quaternion")]
    times = parts[0][0]
    assert all(p[0] == times for p in parts)
    for t, child, parent, translation, quaternion in zip(times, *(p[1] for p in parts)):
        for c, p, tr, q in zip(child, parent, translation, quaternion):
            got.setdefault(c, []).append((t, p, tr, q))
    assert sorted(got) == sorted(expected)
    for frame, poses in expected.items():
        mine = got[frame]
        assert len(mine) == len(poses) == len(rows), frame
        assert [(t, p) for t, p, _, _ in mine] == [(t, p) for t, p, _, _ in poses]
        for k in (2, 3):
            np.testing.assert_allclose([m[k] for m in mine], [p[k] for p in poses], rtol=1e-6, atol=1e-7)
