#!/usr/bin/env python3
"""A pairing-code guesser for the lab: sends COUNT PairRequests with wrong six-digit codes to
roomcast-editor, one connection each, from several source addresses at once (one thread per
address, e.g. 127.0.0.2 to 127.0.0.17 on loopback, which any user may bind). Written from the
wire format alone (proto/roomcast.proto: 4-byte big-endian length, then one serialized
roomcast.v1.Envelope), encoded by hand: no protobuf module needed.

  guess.py --editor HOST:PORT --count 10000 --sources 127.0.0.2,127.0.0.3 [--avoid CODE]

Every code is random, never --avoid (the real code, when the lab knows it: the guesses are
then all wrong). Prints one JSON line: how many requests were sent, how the editor answered
(closed: pairing closed; locked: the address locked out; wrong: the code was compared and
wrong; ok: paired; none: no answer, the connection failed; other: another refusal), the seconds it took, and one
message of each kind. Exit 0 when every request got a closed, locked or wrong answer, else 1."""
import argparse
import json
import random
import socket
import sys
import threading
import time

from envelope import envelope_fields, field, fields, frame, uint_field


def pair_request(device, code):
    # device_id, code, protocol_version = 2
    body = field(1, device.encode()) + field(3, code.encode()) + uint_field(4, 2)
    return frame(field(18, body))  # Envelope.pair_request = 18


def pair_response(data):
    """(ok, message) of the first Envelope.pair_response (field 19), or None."""
    for body in envelope_fields(data, 19):
        f = dict(fields(body))
        return f.get(1, 0) != 0, f.get(3, b"").decode(errors="replace")
    return None


def classify(answer):
    if answer is None:
        return "none"
    ok, msg = answer
    if ok:
        return "ok"
    if msg.startswith("wrong"):  # the last allowed one also says the window closed
        return "wrong"
    if "pairing is closed" in msg:
        return "closed"
    if "from this address" in msg:
        return "locked"
    return "other"


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter,
                                 epilog=__doc__.split("\n\n", 1)[1])
    ap.add_argument("--editor", required=True, help="HOST:PORT of the editor")
    ap.add_argument("--count", type=int, default=10000)
    ap.add_argument("--sources", required=True, help="comma-separated source addresses")
    ap.add_argument("--avoid", default="", help="a code never sent (the right one)")
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args()
    host, port = args.editor.rsplit(":", 1)
    sources = args.sources.split(",")
    counts = {k: 0 for k in ("closed", "locked", "wrong", "ok", "none", "other")}
    examples = {}
    lock = threading.Lock()
    next_index = [0]

    def worker(source, rng):
        while True:
            with lock:
                if next_index[0] >= args.count:
                    return
                next_index[0] += 1
            code = args.avoid
            while code == args.avoid:
                code = f"{rng.randrange(1000000):06d}"
            answer = None
            try:
                with socket.create_connection((host, int(port)), timeout=5,
                                              source_address=(source, 0)) as s:
                    s.sendall(pair_request("guesser", code))
                    data = b""
                    while True:  # the editor answers and closes
                        chunk = s.recv(4096)
                        if not chunk:
                            break
                        data += chunk
                answer = pair_response(data)
            except OSError as e:
                answer = None
                with lock:
                    examples.setdefault("none", str(e))
            kind = classify(answer)
            with lock:
                counts[kind] += 1
                if answer is not None:
                    examples.setdefault(kind, answer[1])

    t0 = time.monotonic()
    threads = [threading.Thread(target=worker, args=(src, random.Random(args.seed + n)))
               for n, src in enumerate(sources)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    out = {"sent": sum(counts.values()), "sources": len(sources),
           "seconds": round(time.monotonic() - t0, 2), **counts, "examples": examples}
    print(json.dumps(out))
    return 0 if counts["none"] == counts["ok"] == counts["other"] == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
