"""`cosim run --foxglove`: a Python client speaking the Foxglove WebSocket protocol
(foxglove.websocket.v1, over the `websockets` package) connects to a run, gets the advertised
channels, subscribes, and receives protobuf messages (decoded by the `protobuf` package from the
advertised schemas) and ROS 2 CDR messages (decoded by `mcap-ros2-support` from the advertised
`ros2msg` schema) whose values equal the run's recording; a
client that subscribes late still gets the scene's geometry; a client that stalls does not hold
the loop, and what it missed is counted at the end."""
import asyncio
import base64
import csv
import json
import re
import struct
import subprocess

import pytest
import websockets
from google.protobuf import descriptor_pb2, descriptor_pool, message_factory
from mcap.records import Schema
from mcap_ros2.decoder import DecoderFactory as Ros2DecoderFactory

from conftest import FMU_DIR, ROOT, built, free_port

SUBPROTOCOL = "foxglove.websocket.v1"
#: Messages a client's data queue holds (orchestrator/live/src/foxglove/server.rs, DATA_QUEUE).
DATA_QUEUE = 8192


def start_run(cosim_bin, out, port, *extra):
    return subprocess.Popen(
        [str(cosim_bin), "run", str(ROOT / "scenarios" / "crane_pi.toml"), "--no-telemetry", "--no-mcap",
         "--quiet", "--out", str(out), "--foxglove", f"127.0.0.1:{port}", *extra],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


async def connect(port, **kw):
    for _ in range(200):
        try:
            return await websockets.connect(f"ws://127.0.0.1:{port}", subprotocols=[SUBPROTOCOL],
                                            max_size=None, **kw)
        except OSError:
            await asyncio.sleep(0.05)
    raise AssertionError(f"no Foxglove server on port {port}")


async def handshake(ws):
    """serverInfo, then advertise: {topic: channel}."""
    info = json.loads(await ws.recv())
    assert info["op"] == "serverInfo" and info["name"] == "crane_pi"
    advertise = json.loads(await ws.recv())
    assert advertise["op"] == "advertise"
    return {c["topic"]: c for c in advertise["channels"]}


def message_class(channel):
    """The class of a protobuf channel's messages, from its advertised schema (a base64
    FileDescriptorSet), its files added dependencies first."""
    files = list(descriptor_pb2.FileDescriptorSet.FromString(base64.b64decode(channel["schema"])).file)
    pool, added = descriptor_pool.DescriptorPool(), set()
    while files:
        ready = [f for f in files if set(f.dependency) <= added]
        assert ready, "a schema file depends on one that is not in the set"
        for f in ready:
            pool.Add(f)
            added.add(f.name)
            files.remove(f)
    return message_factory.GetMessageClass(pool.FindMessageTypeByName(channel["schemaName"]))


def ros2_decoder(channel):
    """The decoder of a CDR channel's messages, from its advertised `ros2msg` schema (text)."""
    schema = Schema(id=1, name=channel["schemaName"], encoding=channel["schemaEncoding"],
                    data=channel["schema"].encode())
    return Ros2DecoderFactory().decoder_for(channel["encoding"], schema)


def decoders(channels):
    """topic -> bytes -> message: protobuf and CDR by their schemas, JSON as JSON."""
    by_encoding = {"protobuf": lambda c: message_class(c).FromString, "cdr": ros2_decoder,
                   "json": lambda c: json.loads}
    return {t: by_encoding[c["encoding"]](c) for t, c in channels.items()}


def decode(frame, decoder):
    assert frame[0] == 0x01, "messageData"
    sub, ns = struct.unpack_from("<IQ", frame, 1)
    return sub, ns, decoder(frame[13:])


def frame_subscription(frame):
    return struct.unpack_from("<I", frame, 1)[0]


def csv_rows(out):
    with open(out / "signals.csv", newline="") as f:
        rows = list(csv.reader(f))
    names = [h.rsplit(" [", 1)[0] for h in rows[0]]
    return names, [[float(v) for v in r] for r in rows[1:]]


def report(stderr):
    m = re.search(r"(\d+) client\(s\), (\d+) messages sent, (\d+) dropped", stderr)
    assert m, stderr
    return tuple(int(g) for g in m.groups())


def test_a_client_receives_the_recording_and_a_late_one_the_geometry(cosim_bin, tmp_path):
    built(FMU_DIR / "pi.fmu", "cargo fmu")
    port, out = free_port(), tmp_path / "run"
    # 2 s of crane at 4× real time: 0.5 s of wall time, paced.
    run = start_run(cosim_bin, out, port, "--stop-time", "2", "--realtime", "4", "--wait-for-subscriber", "30")

    async def client():
        ws = await connect(port)
        channels = await handshake(ws)
        assert set(channels) == {"/signals", "/ros2/signals", "/scene/transforms", "/scene/geometry",
                                 "/scene/qpos", "/metrics"}
        ros2 = channels["/ros2/signals"]
        assert (ros2["encoding"], ros2["schemaEncoding"], ros2["schemaName"]) == (
            "cdr", "ros2msg", "sensor_msgs/msg/JointState")
        assert ros2["metadata"]["unit.plant.x"] == "m"
        signals = channels["/signals"]
        assert signals["encoding"] == "protobuf" and signals["schemaEncoding"] == "protobuf"
        assert signals["schemaName"] == "cosim.Signals"
        assert signals["metadata"]["unit.plant.x"] == "m"
        assert signals["metadata"]["field.plant.x"] == "plant_x"
        assert channels["/scene/transforms"]["schemaName"] == "foxglove.FrameTransforms"
        decode_as = decoders(channels)
        got = {"metadata": signals["metadata"]}
        subs = {i: c for i, c in enumerate(channels.values())}
        await ws.send(json.dumps({"op": "subscribe",
                                  "subscriptions": [{"id": i, "channelId": c["id"]} for i, c in subs.items()]}))
        async for frame in ws:
            if isinstance(frame, bytes):
                topic = subs[frame_subscription(frame)]["topic"]
                _, ns, body = decode(frame, decode_as[topic])
                got.setdefault(topic, []).append((ns, body))
        return got

    async def late_client():
        await asyncio.sleep(0.3)
        ws = await connect(port)
        channels = await handshake(ws)
        await ws.send(json.dumps({"op": "subscribe", "subscriptions": [
            {"id": 9, "channelId": channels["/scene/geometry"]["id"]}]}))
        frame = await asyncio.wait_for(ws.recv(), 5)
        await ws.close()
        return decode(frame, decoders(channels)["/scene/geometry"])

    async def both():
        return await asyncio.gather(client(), late_client())

    got, (sub, ns, geometry) = asyncio.run(both())
    stdout, stderr = run.communicate(timeout=120)
    assert run.returncode == 0, stderr

    names, rows = csv_rows(out)
    # Every row reached the client, each value equal to signals.csv's.
    signals = got["/signals"]
    metadata = got.pop("metadata")
    fields = {k[len("field."):]: v for k, v in metadata.items() if k.startswith("field.")}
    assert sorted(fields) == sorted(names[1:])
    assert len(signals) == len(rows)
    for (ns_, body), row in zip(signals, rows):
        assert ns_ == round(row[0] * 1e9) and body.time == row[0]
        for name, value in zip(names[1:], row[1:]):
            assert getattr(body, fields[name]) == value, (row[0], name)
    assert len(got["/ros2/signals"]) == len(rows)
    for (ns_, body), row in zip(got["/ros2/signals"], rows):
        assert ns_ == round(row[0] * 1e9) and list(body.name) == names[1:]
        assert list(body.position) == row[1:], row[0]
    assert len(got["/scene/transforms"]) == len(rows)
    assert [b["outcome"] for _, b in got["/metrics"]] == ["finished"]
    # The geometry: once for the first client, and on subscribing for the late one.
    assert len(got["/scene/geometry"]) == 1
    # (Decoded by classes of two clients' schema pools: compared by their bytes.)
    assert sub == 9 and ns == 0
    assert geometry.SerializeToString(deterministic=True) == \
        got["/scene/geometry"][0][1].SerializeToString(deterministic=True)
    assert any(e.frame_id == "payload" for e in geometry.entities)
    clients, sent, dropped = report(stderr)
    assert clients == 2 and dropped == 0 and sent > 0


def rows_not_served(stderr):
    """Rows the live feeder could not keep up with (0 when the report does not mention any)."""
    m = re.search(r"(\d+) rows not served \(the feeder lagged\)", stderr)
    return int(m.group(1)) if m else 0


#: Messages per row for a client subscribed to everything of crane_pi: /signals, /ros2/signals,
#: /scene/transforms and /scene/qpos (the geometry goes once, on subscribing, the metrics once
#: at the end).
MESSAGES_PER_ROW = 4


def test_a_stalled_client_does_not_hold_the_loop(cosim_bin, tmp_path):
    """A client that never reads: the run still finishes, records every row, and every message
    meant for the client is either queued or dropped and counted. A loop that waited for the
    client would never finish (the client never reads), so the run's ending is the check; how
    much the stalled client costs the loop's speed is a figure of scripts/bench-telemetry.py,
    not a pass/fail here (on a shared machine a wall-time ratio fails by chance)."""
    built(FMU_DIR / "pi.fmu", "cargo fmu")
    port, out = free_port(), tmp_path / "stalled"
    # Every row served (no live rate limit): the hardest case for the loop.
    stop_time, step = 200, 0.01
    run = start_run(cosim_bin, out, port, "--stop-time", str(stop_time), "--foxglove-rate", "0",
                    "--wait-for-subscriber", "30")

    async def stall():
        # max_queue=1: the client library stops reading after one frame, so the TCP window
        # closes and the server's queue for it fills.
        ws = await connect(port, max_queue=1)
        channels = await handshake(ws)
        await ws.send(json.dumps({"op": "subscribe", "subscriptions": [
            {"id": i, "channelId": c["id"]} for i, c in enumerate(channels.values())]}))
        while run.poll() is None:
            await asyncio.sleep(0.05)
        ws.transport.abort()

    asyncio.run(stall())
    _, stderr = run.communicate(timeout=300)
    assert run.returncode == 0, stderr
    outcome = json.loads((out / "run.json").read_text())["outcome"]
    names, rows = csv_rows(out)
    steps = round(stop_time / step)
    assert outcome["state"] == "finished" and outcome["rows"] == steps + 1, outcome
    assert len(rows) == steps + 1 and rows[-1][0] == pytest.approx(stop_time, abs=1e-9)
    clients, sent, dropped = report(stderr)
    lagged = rows_not_served(stderr)
    print(f"crane_pi {stop_time} s unpaced with a stalled client: {sent} messages queued, "
          f"{dropped} dropped, {lagged} rows not served")
    assert clients == 1 and dropped > 0, stderr
    # The queue filled before anything was dropped.
    assert sent >= DATA_QUEUE, (sent, stderr)
    # Every message of every row (and the metrics message) was queued or counted as dropped;
    # rows the feeder skipped are counted by the report too.
    assert sent + dropped + MESSAGES_PER_ROW * lagged == MESSAGES_PER_ROW * len(rows) + 1, stderr
