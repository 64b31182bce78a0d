"""Two `cosim run`s on one machine with the same Zenoh listen endpoint: the second cannot listen
there, so it joins the first run's network (connects to it, listens on a free port) instead of
failing with "address in use"; a subscriber connected to the first sees both runs' frames, each
under its own key."""
import json
import subprocess
import threading
import time

import zenoh

from conftest import FMU_DIR, ROOT, built, free_port


def test_a_second_run_joins_the_first_runs_network(cosim_bin, tmp_path):
    built(FMU_DIR / "pi.fmu", "cargo fmu")
    port = free_port()
    endpoint = f"tcp/127.0.0.1:{port}"

    def run(name):
        return subprocess.Popen(
            [str(cosim_bin), "run", str(ROOT / "scenarios" / "crane_pi.toml"), "--listen", endpoint,
             "--set", f"name={name}", "--realtime", "2", "--quiet", "--out", str(tmp_path / name)],
            stderr=subprocess.PIPE, text=True)

    first = run("first")
    # The first run listens before the second starts.
    deadline = time.time() + 20
    while not (tmp_path / "first" / "signals.csv").exists() and time.time() < deadline:
        time.sleep(0.05)
    conf = zenoh.Config()
    conf.insert_json5("mode", '"client"')
    conf.insert_json5("connect/endpoints", json.dumps([endpoint]))
    conf.insert_json5("scouting/multicast/enabled", "false")
    counts, lock = {}, threading.Lock()

    def on_frame(sample):
        with lock:
            key = str(sample.key_expr)
            counts[key] = counts.get(key, 0) + 1

    with zenoh.open(conf) as session:
        sub = session.declare_subscriber("cosim/*/frame", on_frame)
        second = run("second")
        _, err2 = second.communicate(timeout=120)
        _, err1 = first.communicate(timeout=120)
        sub.undeclare()
    assert first.returncode == 0, err1
    assert second.returncode == 0, err2
    assert f"{endpoint} is taken" in err2 and "joining its Zenoh network" in err2, err2
    # Both runs' frames arrived (the second's from its start; congestion control may drop a few).
    assert counts.get("cosim/second/frame", 0) > 500, counts
    assert counts.get("cosim/first/frame", 0) > 100, counts
