#!/usr/bin/env python3
"""A hostile peer for the fault lab: connects to roomcast-editor and floods it, without
authenticating, with what the editor must accept before a hello (proto/roomcast.proto:
ClockPing envelopes). Written from the wire format alone (4-byte big-endian length, then
one serialized roomcast.v1.Envelope), encoded by hand: no protobuf module needed.

  flood.py --editor HOST:PORT [--mode messages|bytes] [--seconds 5]

messages: small pings as fast as the socket takes them; bytes: pings carrying a 60 kB
unknown field (under the 64 KiB an unauthenticated peer may send in one message, so the
byte budget, not the size limit, cuts it off). Prints one JSON line: what was sent, how long until the editor closed the
connection (close_ms), and the Error the editor sent (code 6 = ERROR_RATE_LIMIT).
Exit 0 when the editor cut it off, 1 when the flood went on for --seconds."""
import argparse
import json
import socket
import sys
import time

from envelope import envelope_fields, field, fields, frame, uint_field


def ping(i, pad):
    body = uint_field(1, i) + uint_field(2, int(time.time() * 1e6))  # id, t0_us
    env = field(7, body)  # Envelope.clock_ping = 7
    if pad:
        env += field(1000, pad)  # an unknown field
    return frame(env)


def errors_in(data):
    """(code, message) of every Envelope.error (field 13) among complete frames."""
    out = []
    for err in envelope_fields(data, 13):
        f = dict(fields(err))
        out.append((f.get(1, 0), f.get(2, b"").decode(errors="replace")))
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter,
                                 epilog=__doc__.split("\n\n", 1)[1])
    ap.add_argument("--editor", required=True, help="HOST:PORT")
    ap.add_argument("--mode", choices=["messages", "bytes"], default="messages")
    ap.add_argument("--seconds", type=float, default=5.0, help="give up after this long")
    args = ap.parse_args()
    host, _, port = args.editor.rpartition(":")
    if not host or not port.isdigit():
        ap.error(f"--editor '{args.editor}' is not HOST:PORT")
    pad = b"\xaa" * (60 * 1024) if args.mode == "bytes" else b""
    try:
        s = socket.create_connection((host, int(port)), timeout=3)
    except OSError as e:
        print(f"flood.py: cannot connect to {args.editor}: {e}", file=sys.stderr)
        return 2
    s.setblocking(False)
    t0 = time.monotonic()
    sent_msgs = sent_bytes = 0
    received = bytearray()
    closed_ms = None
    pending = b""
    i = 0
    while time.monotonic() - t0 < args.seconds:
        if not pending:
            pending = b"".join(ping(i + k, pad) for k in range(1 if pad else 64))
            batch = 1 if pad else 64
        try:
            n = s.send(pending)
            sent_bytes += n
            pending = pending[n:]
            if not pending:
                sent_msgs += batch
                i += batch
        except BlockingIOError:
            pass
        except OSError:  # reset or broken pipe: the editor closed it
            closed_ms = (time.monotonic() - t0) * 1000
            break
        try:
            chunk = s.recv(65536)
            if not chunk:
                closed_ms = (time.monotonic() - t0) * 1000
                break
            received += chunk
        except BlockingIOError:
            pass
        except OSError:
            closed_ms = (time.monotonic() - t0) * 1000
            break
    # Collect what the editor said before closing.
    s.setblocking(True)
    s.settimeout(0.5)
    try:
        while True:
            chunk = s.recv(65536)
            if not chunk:
                break
            received += chunk
    except OSError:
        pass
    errs = errors_in(bytes(received))
    print(json.dumps({"mode": args.mode, "sent_messages": sent_msgs, "sent_bytes": sent_bytes,
                      "close_ms": None if closed_ms is None else round(closed_ms),
                      "errors": [{"code": c, "message": m} for c, m in errs]}))
    return 0 if closed_ms is not None else 1


if __name__ == "__main__":
    sys.exit(main())
