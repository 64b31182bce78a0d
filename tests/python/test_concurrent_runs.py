"""Two `cosim run`s on one machine with the same Zenoh listen endpoint: the second cannot listen
there, so it joins the first run's network (connects to it, listens on a free port) instead of
failing with "address in use"; a subscriber connected to the first sees both runs' frames, each
under its own key."""
import json
import subprocess
import threading
import time

import zenoh

from conftest import RunStatus, FMU_DIR, ROOT, built, free_port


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


def test_a_client_run_publishes_through_a_router(cosim_bin, tmp_path):
    """Client mode through a router: a Python zenoh session in router mode on loopback; cosim
    runs as a client connected to it (listening nowhere); a second client subscribed at the
    router gets every frame and the metadata."""
    built(FMU_DIR / "pi.fmu", "cargo fmu")
    port = free_port()
    endpoint = f"tcp/127.0.0.1:{port}"
    router_conf = zenoh.Config()
    router_conf.insert_json5("mode", '"router"')
    router_conf.insert_json5("listen/endpoints", json.dumps([endpoint]))
    router_conf.insert_json5("scouting/multicast/enabled", "false")
    client_conf = zenoh.Config()
    client_conf.insert_json5("mode", '"client"')
    client_conf.insert_json5("connect/endpoints", json.dumps([endpoint]))
    client_conf.insert_json5("scouting/multicast/enabled", "false")
    frames, metas, lock = [], [], threading.Lock()

    def on_frame(sample):
        with lock:
            frames.append(bytes(sample.payload.to_bytes()))

    with zenoh.open(router_conf), zenoh.open(client_conf) as client:
        subs = [client.declare_subscriber("cosim/routed/frame", on_frame),
                client.declare_subscriber("cosim/routed/meta", lambda s: metas.append(s.payload.to_bytes()))]
        status = RunStatus(client, "routed")
        p = subprocess.run(
            [str(cosim_bin), "run", str(ROOT / "scenarios" / "crane_pi.toml"), "--set", "name=routed",
             "--set", 'telemetry.mode="client"', "--set", "telemetry.listen=[]", "--connect", endpoint,
             "--wait-for-subscriber", "20", "--realtime", "10", "--quiet", "--out", str(tmp_path / "run")],
            capture_output=True, text=True, timeout=120)
        status.wait(lambda: len(frames))
        for s in subs:
            s.undeclare()
        status.undeclare()
    assert p.returncode == 0, p.stderr
    assert metas and json.loads(metas[0])["name"] == "routed"
    # Through the router too, every frame the run published arrives.
    status.assert_accounted([int.from_bytes(f[:8], "little") for f in frames], 1001)
