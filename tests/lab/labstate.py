#!/usr/bin/env python3
"""Reads roomcast-editor's /api/state for the fault lab, without a process per poll.

  labstate.py --url URL get EXPR
      print EXPR evaluated on the state (s), once
  labstate.py --url URL wait EXPR [--timeout S] [--since EPOCH_S] [--interval S]
      poll until EXPR is true; print the milliseconds since --since (default: the start);
      exit 1 (printing the last state's summary) on timeout
      --kill PID: once the first state has been read, SIGKILL PID and count from then
      (the poller is already running, so its own start-up is not measured)
  labstate.py --url URL kill-on-air --pids cam1=PID,cam2=PID,... [--timeout S]
      read the state, SIGKILL the worker of the camera on air at once, then poll until that
      camera is offline and another is on air; print "CAMERA MS KILL_EPOCH_S"
  labstate.py --url URL watch --seconds S [--camera ID] [--interval S]
      poll for S seconds; print one JSON line: the statuses (and reasons) the camera went
      through, the programme frames per interval (min/max), polls that failed, and the
      cameras online at the end
  labstate.py log FILE REGEX [--after EPOCH_S] [--last]
      print the time (epoch seconds) of the first (--last: last) line of an editor log
      (spdlog's local-time stamp) after --after that matches REGEX; exit 1 when none

EXPR is Python over `s` (the state) with helpers cam(id) (that camera's entry),
online() (cameras not offline), tracking() (cameras tracking)."""
import argparse
import datetime
import json
import os
import re
import signal
import sys
import time
import urllib.request


def fetch(url):
    with urllib.request.urlopen(url, timeout=2) as r:
        return json.load(r)


def env_for(s):
    cams = {c["id"]: c for c in s.get("cameras", [])}
    return {
        "s": s,
        "cam": lambda i: cams[i],
        "online": lambda: sum(1 for c in cams.values() if c["status"] != "offline"),
        "tracking": lambda: sum(1 for c in cams.values() if c["track_status"] == "tracking"),
    }


def summary(s):
    if s is None:
        return "no state"
    return json.dumps({"on_air": s.get("on_air"),
                       "cameras": {c["id"]: [c["status"], c["reason"], c["track_status"]]
                                   for c in s.get("cameras", [])},
                       "programme_frames": s.get("programme", {}).get("frames")})


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter,
                                 epilog=__doc__.split("\n\n", 1)[1])
    ap.add_argument("--url", default=None, help="http://127.0.0.1:PORT/api/state")
    sub = ap.add_subparsers(dest="cmd", required=True)
    g = sub.add_parser("get")
    g.add_argument("expr")
    w = sub.add_parser("wait")
    w.add_argument("expr")
    w.add_argument("--timeout", type=float, default=10)
    w.add_argument("--since", type=float, default=None)
    w.add_argument("--interval", type=float, default=0.05)
    w.add_argument("--kill", type=int, default=None)
    k = sub.add_parser("kill-on-air")
    k.add_argument("--pids", required=True)
    k.add_argument("--timeout", type=float, default=10)
    k.add_argument("--interval", type=float, default=0.02)
    lg = sub.add_parser("log")
    lg.add_argument("file")
    lg.add_argument("regex")
    lg.add_argument("--after", type=float, default=0)
    lg.add_argument("--last", action="store_true")
    wa = sub.add_parser("watch")
    wa.add_argument("--seconds", type=float, required=True)
    wa.add_argument("--camera", default=None)
    wa.add_argument("--interval", type=float, default=0.5)
    a = ap.parse_args()
    if a.cmd == "log":
        found = None
        pat = re.compile(a.regex)
        with open(a.file, errors="replace") as f:
            for line in f:
                m = re.match(r"(\d{4}-\d\d-\d\dT\d\d:\d\d:\d\d\.\d{3}) ", line)
                if not m or not pat.search(line):
                    continue
                t = datetime.datetime.strptime(m.group(1), "%Y-%m-%dT%H:%M:%S.%f").timestamp()
                if t >= a.after:
                    found = t
                    if not a.last:
                        break
        if found is None:
            return 1
        print(f"{found:.3f}")
        return 0
    if not a.url:
        ap.error("--url is required for " + a.cmd)

    if a.cmd == "get":
        try:
            s = fetch(a.url)
        except OSError as e:
            print(f"labstate: {a.url}: {e}", file=sys.stderr)
            return 2
        print(eval(a.expr, env_for(s)))
        return 0

    if a.cmd == "kill-on-air":
        pids = dict(x.split("=", 1) for x in a.pids.split(","))
        s = fetch(a.url)
        cam = s["on_air"]
        if cam not in pids:
            print(f"labstate: '{cam}' is on air, no pid given for it", file=sys.stderr)
            return 2
        since = time.time()
        os.kill(int(pids[cam]), signal.SIGKILL)
        deadline = time.monotonic() + a.timeout
        while time.monotonic() < deadline:
            try:
                s = fetch(a.url)
                if env_for(s)["cam"](cam)["status"] == "offline" and s["on_air"] not in (cam, ""):
                    print(cam, round((time.time() - since) * 1000), f"{since:.3f}")
                    return 0
            except (OSError, KeyError, ValueError):
                pass
            time.sleep(a.interval)
        print(f"timeout after {a.timeout:g} s; last state: {summary(s)}")
        return 1

    if a.cmd == "wait":
        since = a.since if a.since is not None else time.time()
        deadline = time.monotonic() + a.timeout
        last = None
        if a.kill is not None:
            while time.monotonic() < deadline:
                try:
                    fetch(a.url)
                    break
                except OSError:
                    time.sleep(a.interval)
            since = time.time()
            os.kill(a.kill, signal.SIGKILL)
        while time.monotonic() < deadline:
            try:
                last = fetch(a.url)
                if eval(a.expr, env_for(last)):
                    print(round((time.time() - since) * 1000))
                    return 0
            except (OSError, KeyError, ValueError):
                pass
            time.sleep(a.interval)
        print(f"timeout after {a.timeout:g} s; last state: {summary(last)}")
        return 1

    # watch
    statuses, frames, on_air, failed = [], [], [], 0
    prev_frames = None
    end = time.monotonic() + a.seconds
    last = None
    while time.monotonic() < end:
        t = time.monotonic()
        try:
            last = fetch(a.url)
            f = last["programme"]["frames"]
            if prev_frames is not None:
                frames.append(f - prev_frames)
            prev_frames = f
            if not on_air or on_air[-1] != last.get("on_air"):
                on_air.append(last.get("on_air"))
            if a.camera:
                c = env_for(last)["cam"](a.camera)
                entry = f"{c['status']}" + (f" ({c['reason']})" if c["reason"] else "")
                # One entry per state and kind of reason (numbers in a reason change).
                kind = re.sub(r"[0-9.]+", "#", entry)
                if not statuses or statuses[-1][0] != kind:
                    statuses.append((kind, entry))
        except (OSError, KeyError, ValueError):
            failed += 1
            prev_frames = None
        time.sleep(max(0.0, a.interval - (time.monotonic() - t)))
    print(json.dumps({"statuses": [e for _, e in statuses],
                      "frames_per_interval_min": min(frames) if frames else None,
                      "frames_per_interval_max": max(frames) if frames else None,
                      "frames_per_interval": frames, "on_air": on_air,
                      "intervals": len(frames), "interval_s": a.interval,
                      "failed_polls": failed,
                      "online_at_end": env_for(last)["online"]() if last else None}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
