#!/usr/bin/env python3
"""Connections that never authenticate, against the editor port.

conn_flood.py --port P --connections N --sources A --duration-s S --out STATS.json

Keeps N connections open at once (from A source addresses 127.0.0.2, 127.0.0.3, ...,
round-robin), each announcing one large frame and then trickling its body a byte every
100 ms, the way a slow-loris peer holds an editor's buffers: even connections announce a frame
just under the editor's maximum (8 MiB - 16 bytes), odd ones 60 KiB (under the limit before
authentication). A connection the editor closes is opened again 0.5 s later, so the pressure
stays for the whole run. Writes what happened to STATS.json: connects, connections refused at
once (closed without a byte and within 0.2 s), closed with an Error frame (the editor said
why), closed later without one (a timeout), connect errors, and the most open at once.
"""
import argparse
import errno
import json
import resource
import selectors
import socket
import struct
import time

ap = argparse.ArgumentParser()
ap.add_argument("--port", type=int, required=True)
ap.add_argument("--connections", type=int, default=1100)
ap.add_argument("--sources", type=int, default=4)
ap.add_argument("--duration-s", type=float, default=20)
ap.add_argument("--out", required=True)
args = ap.parse_args()

soft, hard = resource.getrlimit(resource.RLIMIT_NOFILE)
want = args.connections + 256
if soft < want:
    resource.setrlimit(resource.RLIMIT_NOFILE, (min(want, hard), hard))

BIG = 8 * 1024 * 1024 - 16
SMALL = 60 * 1024
sources = ["127.0.0.%d" % (2 + i) for i in range(args.sources)]
sel = selectors.DefaultSelector()
stats = dict(connects=0, refused_at_once=0, closed_with_error=0, closed_later=0,
             connect_errors=0, most_open=0)


class Conn:
    def __init__(self, i):
        self.i = i
        self.sock = None
        self.due = 0.0  # when to (re)open
        self.opened = 0.0
        self.got = b""
        self.connected = False


conns = [Conn(i) for i in range(args.connections)]
open_now = 0


def close(c, now):
    global open_now
    try:
        sel.unregister(c.sock)
    except (KeyError, ValueError):
        pass
    c.sock.close()
    c.sock = None
    if c.connected:
        open_now -= 1
    c.connected = False
    c.due = now + 0.5


def start(c, now):
    s = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    s.setblocking(False)
    try:
        s.bind((sources[c.i % len(sources)], 0))
        rc = s.connect_ex(("127.0.0.1", args.port))
    except OSError:
        s.close()
        stats["connect_errors"] += 1
        c.due = now + 0.5
        return
    if rc not in (0, errno.EINPROGRESS):
        s.close()
        stats["connect_errors"] += 1
        c.due = now + 0.5
        return
    c.sock, c.opened, c.got = s, now, b""
    sel.register(s, selectors.EVENT_WRITE, c)


t0 = time.monotonic()
next_trickle = t0
while True:
    now = time.monotonic()
    if now - t0 > args.duration_s:
        break
    for c in conns:
        if c.sock is None and now >= c.due:
            start(c, now)
    for key, ev in sel.select(timeout=0.05):
        c = key.data
        now = time.monotonic()
        if not c.connected:
            err = c.sock.getsockopt(socket.SOL_SOCKET, socket.SO_ERROR)
            if err:
                stats["connect_errors"] += 1
                close(c, now)
                continue
            c.connected = True
            open_now += 1
            stats["most_open"] = max(stats["most_open"], open_now)
            stats["connects"] += 1
            try:
                c.sock.send(struct.pack(">I", BIG if c.i % 2 == 0 else SMALL))
            except OSError:
                pass
            sel.modify(c.sock, selectors.EVENT_READ, c)
            continue
        try:
            data = c.sock.recv(4096)
        except OSError:
            data = b""
        if data:
            c.got += data
            continue
        if c.got:
            stats["closed_with_error"] += 1
        elif now - c.opened < 0.2:
            stats["refused_at_once"] += 1
        else:
            stats["closed_later"] += 1
        close(c, now)
    now = time.monotonic()
    if now >= next_trickle:
        next_trickle = now + 0.1
        for c in conns:
            if c.connected:
                try:
                    c.sock.send(b"x")
                except OSError:
                    pass
for c in conns:
    if c.sock is not None:
        c.sock.close()
stats["seconds"] = round(time.monotonic() - t0, 1)
json.dump(stats, open(args.out, "w"))
