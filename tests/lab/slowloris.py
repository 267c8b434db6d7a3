#!/usr/bin/env python3
"""Slowloris against an HTTP port, and the probes that watch the port's real users.

  slowloris.py attack --target 127.0.0.1:8080 --connections 500 --sources 50 --duration-s 25
      holds up to --connections connections from --sources loopback addresses (127.0.1.1 ...),
      each trickling one header byte every --byte-interval-s and never finishing its
      request; a connection the server closes is opened again (at most --connect-rate new
      connections a second over all). Prints one JSON line: connects, closed by the server,
      the most open at once.
  slowloris.py probe --url http://127.0.0.1:8080 --token T --duration-s 25
      what the dashboard and a viewer see meanwhile: /api/state with the token twice a
      second, each on a new connection (latency, failures), one MJPEG viewer of the
      programme opened at the start and one opened halfway (frames received). Prints one
      JSON line.
"""
import argparse
import errno
import json
import selectors
import socket
import statistics
import threading
import time
import urllib.request

HEADER = b"GET / HTTP/1.1\r\nHost: 127.0.0.1\r\nUser-Agent: slowloris\r\n"


def attack(args):
    host, port = args.target.rsplit(":", 1)
    port = int(port)
    sources = [f"127.0.1.{i + 1}" for i in range(args.sources)]
    sel = selectors.DefaultSelector()
    conns = {}  # socket -> state
    stats = {"connects": 0, "connect_errors": 0, "closed_by_server": 0, "max_open": 0,
             "bytes_sent": 0}
    want = [args.connections // len(sources) + (1 if i < args.connections % len(sources) else 0)
            for i in range(len(sources))]
    have = [0] * len(sources)
    end = time.monotonic() + args.duration_s
    budget = 0.0
    last = time.monotonic()

    def close(sock, by_server):
        st = conns.pop(sock)
        have[st["src"]] -= 1
        if by_server:
            stats["closed_by_server"] += 1
        try:
            sel.unregister(sock)
        except (KeyError, ValueError):
            pass
        sock.close()

    while time.monotonic() < end:
        now = time.monotonic()
        budget = min(budget + (now - last) * args.connect_rate, args.connect_rate)
        last = now
        # Open what is missing, round robin over the sources, within the connect budget.
        for i in range(len(sources)):
            while have[i] < want[i] and budget >= 1:
                budget -= 1
                s = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
                s.setblocking(False)
                try:
                    s.bind((sources[i], 0))
                    rc = s.connect_ex((host, port))
                except OSError:
                    stats["connect_errors"] += 1
                    s.close()
                    continue
                if rc not in (0, errno.EINPROGRESS):
                    stats["connect_errors"] += 1
                    s.close()
                    continue
                stats["connects"] += 1
                have[i] += 1
                conns[s] = {"src": i, "sent": 0, "next": now}
                sel.register(s, selectors.EVENT_READ)
        stats["max_open"] = max(stats["max_open"], len(conns))
        # Trickle: one byte per connection per interval, never the blank line.
        for s, st in list(conns.items()):
            if st["next"] > now:
                continue
            i = st["sent"]
            byte = HEADER[i:i + 1] if i < len(HEADER) else b"X-a: b\r\n"[(i - len(HEADER)) % 8:][:1]
            try:
                s.send(byte)
                st["sent"] += 1
                stats["bytes_sent"] += 1
            except BlockingIOError:
                pass
            except OSError:
                close(s, True)
                continue
            st["next"] = now + args.byte_interval_s
        for key, _ in sel.select(timeout=0.02):
            s = key.fileobj
            try:
                data = s.recv(4096)
            except BlockingIOError:
                continue
            except OSError:
                data = b""
            if not data:
                close(s, True)
    stats["open_at_end"] = len(conns)
    for s in list(conns):
        close(s, False)
    print(json.dumps(stats), flush=True)


def probe(args):
    result = {"state": [], "state_failures": 0, "viewers": {}}
    stop = time.monotonic() + args.duration_s
    lock = threading.Lock()

    def viewer(name, start_after_s):
        time.sleep(start_after_s)
        frames, first = 0, None
        t0 = time.monotonic()
        try:
            req = urllib.request.Request(args.url + "/stream.mjpg",
                                         headers={"Authorization": "Bearer " + args.token})
            with urllib.request.urlopen(req, timeout=5) as r:
                first = round((time.monotonic() - t0) * 1000)
                marker, tail = b"--roomcastframe", b""
                while time.monotonic() < stop:
                    chunk = r.read1(65536)
                    if not chunk:
                        break
                    data = tail + chunk  # a marker split between two reads counts once
                    frames += data.count(marker)
                    tail = data[-(len(marker) - 1):]
        except Exception as e:  # noqa: BLE001 - any failure is a result here
            with lock:
                result["viewers"][name] = {"error": str(e)}
            return
        secs = max(time.monotonic() - t0, 1e-3)
        with lock:
            result["viewers"][name] = {"frames": frames, "fps": round(frames / secs, 1),
                                       "first_response_ms": first}

    threads = [threading.Thread(target=viewer, args=("from_start", 0.0)),
               threading.Thread(target=viewer, args=("from_half", args.duration_s / 2))]
    for t in threads:
        t.start()
    while time.monotonic() < stop:
        t0 = time.monotonic()
        try:
            req = urllib.request.Request(args.url + "/api/state",
                                         headers={"Authorization": "Bearer " + args.token})
            with urllib.request.urlopen(req, timeout=5) as r:
                json.loads(r.read())
            result["state"].append((time.monotonic() - t0) * 1000)
        except Exception:  # noqa: BLE001
            result["state_failures"] += 1
        time.sleep(max(0.0, 0.5 - (time.monotonic() - t0)))
    for t in threads:
        t.join()
    lat = sorted(result.pop("state"))
    result["state_ok"] = len(lat)
    if lat:
        result["state_ms"] = {"p50": round(statistics.median(lat), 1),
                              "p95": round(lat[min(len(lat) - 1, int(len(lat) * 0.95))], 1),
                              "max": round(lat[-1], 1)}
    print(json.dumps(result), flush=True)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    a = sub.add_parser("attack")
    a.add_argument("--target", default="127.0.0.1:8080")
    a.add_argument("--connections", type=int, default=500)
    a.add_argument("--sources", type=int, default=50)
    a.add_argument("--duration-s", type=float, default=25)
    a.add_argument("--byte-interval-s", type=float, default=1.0)
    a.add_argument("--connect-rate", type=float, default=200)
    p = sub.add_parser("probe")
    p.add_argument("--url", default="http://127.0.0.1:8080")
    p.add_argument("--token", required=True)
    p.add_argument("--duration-s", type=float, default=25)
    args = ap.parse_args()
    attack(args) if args.cmd == "attack" else probe(args)


if __name__ == "__main__":
    main()
