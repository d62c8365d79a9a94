#!/usr/bin/env python3
"""An external agent for mcr-bench, in plain Python (no dependencies): race it with
    harness race --track-seed 0 --agents "external:python3 scripts/external_agent.py,racer" --json
    harness tournament --agents "mine@external:python3 scripts/external_agent.py,random,racer" ...

Protocol (JSON lines on stdin/stdout; see baselines/src/external.rs):
  1. print {"name", "uses_pixels", "uses_state"} once;
  2. on {"type": "reset", "seed", "car", "num_agents", "direction", "track": [[x, y, beta], ...]}
     prepare for a race (no reply);
  3. on {"type": "act", "car", "pixels"?: base64 96x96x3 RGB, "state"?: RaceState} reply
     {"steer", "gas", "brake"}.
This one drives pure pursuit on the privileged state; replace `act` with your policy. To use pixels,
set USES_PIXELS and decode with base64.b64decode(msg["pixels"]) (row 0 is the top of the image).
"""
import json
import math
import sys

USES_PIXELS = False
USES_STATE = True
LOOKAHEAD, GAIN, TARGET_SPEED, GAS = 6, 2.0, 30.0, 0.3


def send(obj):
    sys.stdout.write(json.dumps(obj) + "\n")
    sys.stdout.flush()


def main():
    send({"name": "python-pure-pursuit", "uses_pixels": USES_PIXELS, "uses_state": USES_STATE})
    track, cw = [], False
    for line in sys.stdin:
        msg = json.loads(line)
        if msg["type"] == "reset":
            track, cw = msg["track"], msg["direction"] == "cw"
            continue
        car = msg["state"]["cars"][msg["car"]]
        px, py = car["position"]
        k = min(range(len(track)), key=lambda i: (track[i][0] - px) ** 2 + (track[i][1] - py) ** 2)
        qx, qy, _ = track[(k - LOOKAHEAD if cw else k + LOOKAHEAD) % len(track)]
        desired = math.atan2(-(qx - px), qy - py)  # heading convention: angle a faces (-sin a, cos a)
        e = (car["angle"] - desired + math.pi) % (2 * math.pi) - math.pi
        steer = max(-1.0, min(1.0, GAIN * e))
        send({"steer": steer, "gas": GAS if car["speed"] < TARGET_SPEED else 0.0, "brake": 0.0})


if __name__ == "__main__":
    main()
