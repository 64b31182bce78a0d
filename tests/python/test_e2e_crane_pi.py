"""End-to-end: `cosim run scenarios/crane_pi.toml` with the PI FMU against the MuJoCo crane,
watched by an eclipse-zenoh subscriber (code no one here wrote) that must decode the published
frames to exactly the values of the CSV."""
import csv
import json
import struct
import subprocess
import sys
import threading
import time

import zenoh

from conftest import RunStatus, FMU_DIR, ROOT, built, free_port

sys.path.insert(0, str(ROOT / "clients" / "python"))
import cosim_watch  # noqa: E402  (the README's client: its decoder is exercised here)


def read_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header = rows[0]
    return header, [[float(v) for v in r] for r in rows[1:]]


def test_crane_pi_run_csv_metrics_and_zenoh(tmp_path, cosim_bin):
    built(FMU_DIR / "pi.fmu", "cargo fmu")
    sub_port, cosim_port = free_port(), free_port()
    session = cosim_watch.open_session(listen=[f"tcp/127.0.0.1:{sub_port}"])
    frames, metas = [], []
    lock = threading.Lock()

    def on_frame(sample):
        # Decode independently of our client: the documented layout, with struct.
        payload = sample.payload.to_bytes()
        n = (len(payload) - 8) // 8
        step, *values = struct.unpack(f"<Q{n}d", payload)
        assert str(sample.encoding).startswith("application/octet-stream")
        with lock:
            frames.append((step, values))

    subs = [
        session.declare_subscriber("cosim/crane_pi/frame", on_frame),
        session.declare_subscriber("cosim/crane_pi/meta", lambda s: metas.append(json.loads(s.payload.to_bytes()))),
    ]
    status = RunStatus(session, "crane_pi")
    out = tmp_path / "run"
    proc = subprocess.run(
        [str(cosim_bin), "run", str(ROOT / "scenarios" / "crane_pi.toml"), "--out", str(out),
         "--listen", f"tcp/127.0.0.1:{cosim_port}", "--connect", f"tcp/127.0.0.1:{sub_port}",
         # Paced at 20× real time (0.5 s), so a subscriber keeps up; a frame it could miss is
         # counted by the run (RunStatus).
         "--wait-for-subscriber", "20", "--realtime", "20", "--quiet"],
        capture_output=True, text=True, timeout=120,
    )
    assert proc.returncode == 0, proc.stderr
    header, rows = read_csv(out / "signals.csv")
    status.wait(lambda: len(frames))
    for s in subs:
        s.undeclare()
    status.undeclare()

    # The CSV: time plus every signal, units in the header, 10 s at 10 ms.
    assert header[0] == "time [s]"
    assert "plant.x [m]" in header and "ref.x [m]" in header
    assert any(h.startswith("pi_x.u [") for h in header) and any(h.startswith("plant.ux [") for h in header)
    assert len(rows) == 1001
    ix, ir = header.index("plant.x [m]"), header.index("ref.x [m]")
    final_x = rows[-1][ix]
    # The payload swing moves x by a few mm (see tests/tests/integration/e2e_crane_pi.rs): mean of
    # the last 2 s.
    tail = [r[ix] for r in rows[-201:]]
    assert abs(sum(tail) / len(tail) - 0.27) < 0.27 * 0.01, f"x does not settle at the 0.27 m reference"
    assert abs(final_x - 0.27) < 0.27 * 0.03, f"final x {final_x} m does not reach the 0.27 m reference"

    # Metrics in run.json agree with the CSV. The reference step's window runs from 0.5 s to the
    # disturbance at 5 s; the disturbance gets its own window, from 5 s to the end.
    run = json.loads((out / "run.json").read_text())
    step, dist = run["metrics"]
    assert step["signal"] == "plant.x" and step["event"] == "reference step" and step["window_end"] == 5.0
    assert dist["event"] == "disturbance[0] on plant.ux" and dist["step_time"] == 5.0 and dist["window_end"] is None
    t = [r[0] for r in rows]
    e = [abs(r[ir] - r[ix]) for r in rows]
    k5 = next(k for k, tk in enumerate(t) if tk >= 5.0)
    assert step["final_value"] == rows[k5 - 1][ix] and dist["final_value"] == final_x
    k0 = next(k for k, tk in enumerate(t) if tk >= 0.5)  # IAE from the reference step on
    iae = sum(0.5 * (t[k] - t[k - 1]) * (e[k] + e[k - 1]) for k in range(k0 + 1, k5))
    assert abs(step["iae"] - iae) < 1e-9 * max(1.0, iae)
    # The disturbance's peak deviation is from x(5 s).
    peak = max(abs(r[ix] - rows[k5][ix]) for r in rows[k5:])
    assert abs(dist["peak_deviation"] - peak) < 1e-12
    assert (out / "plot.svg").stat().st_size > 1000

    # Zenoh: every published frame arrived, decodes to exactly the CSV values, in the meta's
    # signal order.
    assert metas, "no metadata received"
    names = [f"{s['name']} [{s['unit']}]" for s in metas[0]["signals"]]
    assert names == header
    status.assert_accounted([k for k, _ in frames], len(rows))
    for k, values in frames:
        assert values == rows[k], f"frame {k} differs from CSV row {k}"
    assert status.samples[-1]["state"] == "finished"
    # The client's decoder agrees with the documented layout.
    payload = struct.pack("<Q3d", 7, 1.0, -2.5, 3.25)
    assert cosim_watch.decode_frame(payload) == (7, [1.0, -2.5, 3.25])
    session.close()


def test_late_subscriber_can_query_metadata(tmp_path, cosim_bin):
    built(FMU_DIR / "pi.fmu", "cargo fmu")
    port = free_port()
    # A long run so the query happens while it is still going.
    proc = subprocess.Popen(
        [str(cosim_bin), "run", str(ROOT / "scenarios" / "crane_pi.toml"), "--out", str(tmp_path / "r"),
         "--listen", f"tcp/127.0.0.1:{port}", "--stop-time", "60", "--realtime", "1", "--quiet"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )
    try:
        session = cosim_watch.open_session(connect=[f"tcp/127.0.0.1:{port}"])
        meta = None
        deadline = time.time() + 20
        while meta is None and time.time() < deadline and proc.poll() is None:
            meta = cosim_watch.query_meta(session, "cosim", "crane_pi", timeout=1.0)
        assert meta is not None, "no reply to cosim/crane_pi/meta"
        assert meta["name"] == "crane_pi" and meta["signals"][0] == {"name": "time", "unit": "s", "description": "simulation time"}
        # Joined mid-run: the frames it gets decode with the metadata's layout, and their step
        # indices run on without a gap (a gap would show as a jump).
        steps = []
        sub = session.declare_subscriber(
            "cosim/crane_pi/frame",
            lambda s: steps.append(cosim_watch.decode_frame(bytes(s.payload.to_bytes()))))
        deadline = time.time() + 10
        while len(steps) < 20 and time.time() < deadline:
            time.sleep(0.05)
        sub.undeclare()
        session.close()
        assert len(steps) >= 20, f"{len(steps)} frames in 10 s"
        indices = [k for k, _ in steps]
        assert indices[0] > 0, "joined after the start"
        assert all(b - a == 1 for a, b in zip(indices, indices[1:])), indices
        assert all(len(v) == len(meta["signals"]) for _, v in steps)
        assert all(abs(v[0] - k * meta["step"]) < 1e-9 for k, v in steps), "time = step index × h"
    finally:
        proc.kill()
        proc.wait()
