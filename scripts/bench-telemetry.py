#!/usr/bin/env python3
"""What watching a run costs, on this machine, in one command.

1. Loop speed of the crane (`crane_pi`: 10 MuJoCo substeps of 1 ms per 10 ms communication step,
   unpaced, --stop-time seconds) with its outputs switched on one after another, each figure the
   ratio of the loop's speed to the loop with every output off (1.0 = free):
   - off: --no-telemetry --no-mcap;
   - Zenoh: frames over tcp/127.0.0.1, a Python zenoh subscriber receiving every frame;
   - Zenoh + MCAP: and run.mcap written, the 3D scene included;
   - Zenoh + MCAP + WebSocket: and a Python Foxglove WebSocket client subscribed to every
     channel (--foxglove), reading as fast as it can.
   Each run waits for its subscribers before stepping (--wait-for-subscriber). The loop's time
   is run.json's outcome.wall_time_s (stepping and observers, not start-up). The variants are
   interleaved, --repeat times, and each figure is the median (best). The clients run in a
   process of their own at `nice --client-nice` (default 10): on a machine of few cores a
   client that reads every message of an unpaced run needs a core of its own, which a viewer on
   another machine would not take from the loop; --client-nice 0 shows the cost when it does.
2. A stalled Foxglove client: `crane_pi` unpaced with the WebSocket server serving every row
   (--foxglove --foxglove-rate 0, Zenoh and MCAP off), alone and with a client that subscribes
   to every channel and never reads (its queue fills and the rest is dropped); the ratio of the
   loop's speed with the stalled client to the speed alone (1.0 = the client costs nothing),
   median of --repeat interleaved pairs, and the messages dropped. tests/python/test_foxglove_ws.py
   checks what holds whatever the machine's load: such a run finishes, records every row and
   counts every message it dropped.
3. Frame latency over Zenoh at 1 kHz: `neuroarm_pid` (1 ms steps) paced at real time for
   --latency-seconds, frames stamped by the publisher's clock (telemetry.timestamps), received
   by a Python zenoh client on this machine: p50 and p99 of receive time - stamp, over TCP and
   over TLS (a test CA made with openssl).

    .venv/bin/python scripts/bench-telemetry.py          # uses target/release/cosim
    .venv/bin/python scripts/bench-telemetry.py --repeat 1 --stop-time 100 --latency-seconds 2
"""

from __future__ import annotations

import argparse
import asyncio
import json
import re
import socket
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import websockets
import zenoh

ROOT = Path(__file__).resolve().parents[1]


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def zenoh_client(endpoint: str, ca: Path | None = None) -> zenoh.Config:
    conf = zenoh.Config()
    conf.insert_json5("mode", '"client"')
    conf.insert_json5("connect/endpoints", json.dumps([endpoint]))
    conf.insert_json5("scouting/multicast/enabled", "false")
    if ca:
        conf.insert_json5("transport/link/tls/root_ca_certificate", json.dumps(str(ca)))
    return conf


def open_zenoh(conf: zenoh.Config) -> zenoh.Session:
    deadline = time.time() + 30
    while True:
        try:
            return zenoh.open(conf)
        except Exception:
            if time.time() > deadline:
                raise
            time.sleep(0.1)


async def subscribe_all(port: int, **kw):
    """A Foxglove WebSocket client connected to the run on `port` and subscribed to every
    channel it advertises (None if no server came up in 15 s)."""
    for _ in range(300):
        try:
            ws = await websockets.connect(f"ws://127.0.0.1:{port}", subprotocols=["foxglove.websocket.v1"],
                                          max_size=None, **kw)
            break
        except OSError:
            await asyncio.sleep(0.05)
    else:
        return None
    await ws.recv()  # serverInfo
    channels = json.loads(await ws.recv())["channels"]
    await ws.send(json.dumps({"op": "subscribe", "subscriptions": [
        {"id": i, "channelId": c["id"]} for i, c in enumerate(channels)]}))
    return ws


class WsClient(threading.Thread):
    """A Foxglove WebSocket client subscribing to every channel and reading every message."""

    def __init__(self, port: int):
        super().__init__(daemon=True)
        self.port, self.messages = port, 0

    def run(self):
        asyncio.run(self.main())

    async def main(self):
        ws = await subscribe_all(self.port)
        if ws is None:
            return
        try:
            async for frame in ws:
                if isinstance(frame, bytes):
                    self.messages += 1
        except websockets.ConnectionClosed:
            pass


def serve_clients(zenoh_endpoint: str, ws_port: int | None):
    """The clients of one run (this script re-run with --serve-clients, in its own process)."""
    frames = [0]
    finished = threading.Event()
    session = open_zenoh(zenoh_client(zenoh_endpoint))
    session.declare_subscriber("cosim/crane_pi/frame", lambda s: frames.__setitem__(0, frames[0] + 1))

    def on_status(sample):
        if json.loads(bytes(sample.payload.to_bytes()))["state"] != "running":
            finished.set()
    session.declare_subscriber("cosim/crane_pi/status", on_status)
    ws = None
    if ws_port:
        ws = WsClient(ws_port)
        ws.start()
    finished.wait(600)
    time.sleep(0.2)
    session.close()
    if ws:
        ws.join(timeout=10)
    print(json.dumps({"frames": frames[0], "ws_messages": ws.messages if ws else 0}))


def loop_run(cosim: str, variant: str, stop: float, out: Path, nice: int) -> float:
    args = [cosim, "run", str(ROOT / "scenarios" / "crane_pi.toml"), "--quiet", "--out", str(out),
            "--stop-time", str(stop)]
    clients = None
    if variant == "off":
        args += ["--no-telemetry", "--no-mcap"]
    else:
        port = free_port()
        args += ["--listen", f"tcp/127.0.0.1:{port}", "--wait-for-subscriber", "30"]
        if variant == "zenoh":
            args.append("--no-mcap")
        if variant == "ws":
            ws_port = free_port()
            args += ["--foxglove", f"127.0.0.1:{ws_port}"]
    run = subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    if variant != "off":
        clients = subprocess.Popen(
            ["nice", "-n", str(nice), sys.executable, __file__, "--serve-clients", f"tcp/127.0.0.1:{port}",
             "--ws-port", str(ws_port if variant == "ws" else 0)],
            stdout=subprocess.PIPE, text=True)
    _, err = run.communicate(timeout=600)
    if run.returncode != 0:
        sys.exit(f"{variant}: cosim failed: {err}")
    if clients:
        got = json.loads(clients.communicate(timeout=60)[0])
        if got["frames"] == 0 or (variant == "ws" and got["ws_messages"] == 0):
            sys.exit(f"{variant}: the clients received nothing: {got}")
    return json.loads((out / "run.json").read_text())["outcome"]["wall_time_s"]


class StalledClient(threading.Thread):
    """A Foxglove WebSocket client that subscribes to every channel and then never reads."""

    def __init__(self, port: int):
        super().__init__(daemon=True)
        self.port, self.done = port, threading.Event()

    def run(self):
        asyncio.run(self.main())

    async def main(self):
        # max_queue=1: the library stops reading after one frame, the TCP window closes.
        ws = await subscribe_all(self.port, max_queue=1)
        if ws is None:
            return
        while not self.done.is_set():
            await asyncio.sleep(0.05)
        ws.transport.abort()


def stalled_run(cosim: str, stalled: bool, stop: float, out: Path) -> tuple[float, int]:
    """The loop's wall time of one WebSocket-serving run, and the messages it dropped."""
    port = free_port()
    args = [cosim, "run", str(ROOT / "scenarios" / "crane_pi.toml"), "--quiet", "--out", str(out),
            "--stop-time", str(stop), "--no-telemetry", "--no-mcap",
            "--foxglove", f"127.0.0.1:{port}", "--foxglove-rate", "0"]
    client = None
    if stalled:
        args += ["--wait-for-subscriber", "30"]
        client = StalledClient(port)
    run = subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    if client:
        client.start()
    _, err = run.communicate(timeout=600)
    if client:
        client.done.set()
        client.join(timeout=10)
    if run.returncode != 0:
        sys.exit(f"stalled client: cosim failed: {err}")
    m = re.search(r"(\d+) client\(s\), (\d+) messages sent, (\d+) dropped", err)
    if not m:
        sys.exit(f"stalled client: no Foxglove report in {err!r}")
    if stalled and (int(m.group(1)) != 1 or int(m.group(3)) == 0):
        sys.exit(f"stalled client: nothing was dropped ({m.group(0)}): the run was too short to fill "
                 f"the client's queue and the socket's buffers; raise --stalled-stop-time")
    return json.loads((out / "run.json").read_text())["outcome"]["wall_time_s"], int(m.group(3))


def openssl(*args, cwd):
    subprocess.run(["openssl", *args], cwd=cwd, check=True, capture_output=True)


def make_pki(d: Path) -> dict:
    openssl("req", "-x509", "-newkey", "rsa:2048", "-nodes", "-days", "2", "-subj", "/CN=bench-ca",
            "-keyout", "ca.key", "-out", "ca.pem", cwd=d)
    (d / "san.cnf").write_text("subjectAltName=IP:127.0.0.1,DNS:localhost\n")
    openssl("req", "-newkey", "rsa:2048", "-nodes", "-subj", "/CN=127.0.0.1", "-keyout", "run.key",
            "-out", "run.csr", cwd=d)
    openssl("x509", "-req", "-in", "run.csr", "-CA", "ca.pem", "-CAkey", "ca.key", "-CAcreateserial",
            "-days", "2", "-extfile", "san.cnf", "-out", "run.pem", cwd=d)
    return {"ca": d / "ca.pem", "cert": d / "run.pem", "key": d / "run.key"}


def latency(cosim: str, transport: str, seconds: float, tmp: Path) -> tuple[float, float, int]:
    port = free_port()
    endpoint = f"{transport}/127.0.0.1:{port}"
    args = [cosim, "run", str(ROOT / "scenarios" / "neuroarm_pid.toml"), "--quiet", "--no-mcap",
            "--out", str(tmp / f"lat-{transport}"), "--stop-time", str(seconds), "--realtime", "1",
            "--listen", endpoint, "--set", "telemetry.timestamps=true", "--wait-for-subscriber", "30"]
    ca = None
    if transport == "tls":
        pki = make_pki(tmp)
        ca = pki["ca"]
        args += ["--tls-cert", str(pki["cert"]), "--tls-key", str(pki["key"]), "--tls-ca", str(ca)]
    run = subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    delays: list[float] = []

    def on_frame(sample):
        now = time.time()
        stamp = sample.timestamp
        if stamp is not None:
            delays.append(now - stamp.get_time().timestamp())

    session = open_zenoh(zenoh_client(endpoint, ca))
    session.declare_subscriber("cosim/neuroarm_pid/frame", on_frame)
    _, err = run.communicate(timeout=600)
    if run.returncode != 0:
        sys.exit(f"latency over {transport}: cosim failed: {err}")
    time.sleep(0.2)
    session.close()
    if len(delays) < 100:
        sys.exit(f"latency over {transport}: only {len(delays)} stamped frames")
    delays.sort()
    q = statistics.quantiles(delays, n=100)
    return q[49] * 1e3, q[98] * 1e3, len(delays)


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--cosim", default=str(ROOT / "target" / "release" / "cosim"))
    p.add_argument("--repeat", type=int, default=3)
    p.add_argument("--stop-time", type=float, default=600.0, help="simulated seconds of crane per run")
    p.add_argument("--stalled-stop-time", type=float, default=200.0,
                   help="simulated seconds of crane per run of the stalled-client figure")
    p.add_argument("--latency-seconds", type=float, default=5.0)
    p.add_argument("--client-nice", type=int, default=10, help="niceness of the loop benchmark's clients")
    p.add_argument("--serve-clients", metavar="ENDPOINT", help=argparse.SUPPRESS)
    p.add_argument("--ws-port", type=int, default=0, help=argparse.SUPPRESS)
    a = p.parse_args()
    if a.serve_clients:
        serve_clients(a.serve_clients, a.ws_port)
        return
    if not Path(a.cosim).exists():
        sys.exit(f"{a.cosim} is missing: build it with `cargo build --release -p cosim --bin cosim`")
    variants = {"off": "off", "zenoh": "Zenoh", "mcap": "Zenoh + MCAP", "ws": "Zenoh + MCAP + WebSocket client"}
    times: dict[str, list[float]] = {v: [] for v in variants}
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        for r in range(a.repeat):
            for v in variants:
                times[v].append(loop_run(a.cosim, v, a.stop_time, tmp / f"{v}{r}", a.client_nice))
        steps = round(a.stop_time / 0.01)
        base = statistics.median(times["off"])
        print(f"loop speed, crane_pi (10 substeps), {steps} steps, median (best) of {a.repeat}, "
              f"clients at nice {a.client_nice}:")
        for v, label in variants.items():
            med, best = statistics.median(times[v]), min(times[v])
            print(f"  {label:<34} {med / steps * 1e6:8.2f} µs/step ({best / steps * 1e6:.2f})   "
                  f"ratio {base / med:.3f}")
        alone, stalled, dropped = [], [], []
        for r in range(a.repeat):
            alone.append(stalled_run(a.cosim, False, a.stalled_stop_time, tmp / f"alone{r}")[0])
            wall, n = stalled_run(a.cosim, True, a.stalled_stop_time, tmp / f"stalled{r}")
            stalled.append(wall)
            dropped.append(n)
        steps = round(a.stalled_stop_time / 0.01)
        print(f"a stalled Foxglove client, crane_pi, {steps} steps, every row served, "
              f"median of {a.repeat} (min … max):")
        for label, walls in (("alone", alone), ("with a stalled client", stalled)):
            print(f"  {label:<34} {statistics.median(walls) / steps * 1e6:8.2f} µs/step "
                  f"({min(walls):.3f} … {max(walls):.3f} s)")
        print(f"  ratio {statistics.median(alone) / statistics.median(stalled):.3f}   "
              f"({statistics.median(dropped):.0f} messages dropped)")
        print(f"frame latency over Zenoh, neuroarm_pid at 1 kHz, {a.latency_seconds:g} s paced:")
        for transport in ["tcp", "tls"]:
            p50, p99, n = latency(a.cosim, transport, a.latency_seconds, tmp)
            print(f"  {transport.upper():<4} p50 {p50:.3f} ms   p99 {p99:.3f} ms   ({n} frames)")


if __name__ == "__main__":
    main()
