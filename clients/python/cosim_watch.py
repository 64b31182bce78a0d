#!/usr/bin/env python3
"""Watch a running `cosim run` over Zenoh and print its signals.

Needs only `pip install eclipse-zenoh==1.10.2`. Decodes the documented payloads:
  cosim/<run>/meta    JSON with "signals": [{"name", "unit", ...}, ...]
  cosim/<run>/frame   little-endian u64 step index, then one f64 per signal (meta order)
  cosim/<run>/status  JSON {"state": ...}

Example (cosim listens on tcp/127.0.0.1:7447 by default):
  python3 clients/python/cosim_watch.py --connect tcp/127.0.0.1:7447 --run crane_pi
"""
import argparse
import json
import struct
import sys
import time

import zenoh


def decode_frame(payload: bytes):
    """Returns (step, [values]) of a cosim-frame-v1 payload."""
    if len(payload) < 8 or (len(payload) - 8) % 8:
        raise ValueError(f"not a cosim frame: {len(payload)} bytes")
    n = (len(payload) - 8) // 8
    step, *values = struct.unpack(f"<Q{n}d", payload)
    return step, values


def open_session(connect=(), listen=()):
    conf = zenoh.Config()
    conf.insert_json5("mode", '"peer"')
    conf.insert_json5("scouting/multicast/enabled", "false")
    conf.insert_json5("connect/endpoints", json.dumps(list(connect)))
    conf.insert_json5("listen/endpoints", json.dumps(list(listen)))
    return zenoh.open(conf)


def query_meta(session, prefix, run, timeout=2.0):
    """Asks the running cosim for its metadata (works for late subscribers)."""
    for reply in session.get(f"{prefix}/{run}/meta", timeout=timeout):
        if reply.ok is not None:
            return json.loads(reply.ok.payload.to_bytes())
    return None


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--connect", action="append", default=[], help="endpoint of the cosim peer")
    ap.add_argument("--listen", action="append", default=[], help="endpoint to listen on")
    ap.add_argument("--run", default="*", help="scenario name (default: any)")
    ap.add_argument("--prefix", default="cosim")
    ap.add_argument("--every", type=int, default=10, help="print every N-th frame")
    args = ap.parse_args()

    session = open_session(args.connect, args.listen)
    names = {}
    done = []

    def on_meta(sample):
        meta = json.loads(sample.payload.to_bytes())
        names[str(sample.key_expr).rsplit("/", 2)[-2]] = [f"{s['name']} [{s['unit']}]" for s in meta["signals"]]

    def on_frame(sample):
        run = str(sample.key_expr).rsplit("/", 2)[-2]
        step, values = decode_frame(sample.payload.to_bytes())
        if step % args.every == 0:
            labels = names.get(run) or [f"v{i}" for i in range(len(values))]
            print(run, step, "  ".join(f"{n}={v:.5g}" for n, v in zip(labels, values)), flush=True)

    def on_status(sample):
        status = json.loads(sample.payload.to_bytes())
        print("status:", status.get("state"), flush=True)
        if status.get("state") in ("finished", "failed", "interrupted"):
            done.append(status)

    subs = [
        session.declare_subscriber(f"{args.prefix}/{args.run}/meta", on_meta),
        session.declare_subscriber(f"{args.prefix}/{args.run}/frame", on_frame),
        session.declare_subscriber(f"{args.prefix}/{args.run}/status", on_status),
    ]
    if args.run != "*":
        meta = query_meta(session, args.prefix, args.run)
        if meta:
            names[args.run] = [f"{s['name']} [{s['unit']}]" for s in meta["signals"]]
    try:
        while not done:
            time.sleep(0.1)
    except KeyboardInterrupt:
        pass
    for s in subs:
        s.undeclare()
    session.close()
    return 0 if not done or done[-1].get("state") == "finished" else 1


if __name__ == "__main__":
    sys.exit(main())
