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
import struct
import sys
import time


def varint(n):
    out = bytearray()
    while True:
        b = n & 0x7F
        n >>= 7
        out.append(b | (0x80 if n else 0))
        if not n:
            return bytes(out)


def ping(i, pad):
    body = b"\x08" + varint(i) + b"\x10" + varint(int(time.time() * 1e6))  # id, t0_us
    env = b"\x3a" + varint(len(body)) + body  # Envelope.clock_ping = 7 (LEN)
    if pad:
        env += varint((1000 << 3) | 2) + varint(len(pad)) + pad  # unknown field 1000
    return struct.pack(">I", len(env)) + env


def read_varint(buf, i):
    n = shift = 0
    while True:
        b = buf[i]
        i += 1
        n |= (b & 0x7F) << shift
        shift += 7
        if not b & 0x80:
            return n, i


def errors_in(data):
    """(code, message) of every Envelope.error (field 13) among complete frames."""
    out, i = [], 0
    while i + 4 <= len(data):
        (n,) = struct.unpack(">I", data[i:i + 4])
        if i + 4 + n > len(data):
            break
        env = data[i + 4:i + 4 + n]
        i += 4 + n
        if env[:1] != b"\x6a":
            continue
        ln, j = read_varint(env, 1)
        err, k, code, msg = env[j:j + ln], 0, 0, ""
        while k < len(err):
            tag, k = read_varint(err, k)
            if tag == 0x08:
                code, k = read_varint(err, k)
            elif tag == 0x12:
                ln2, k = read_varint(err, k)
                msg = err[k:k + ln2].decode(errors="replace")
                k += ln2
            else:
                break
        out.append((code, msg))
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
