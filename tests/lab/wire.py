#!/usr/bin/env python3
"""A userspace Ethernet wire between two TAP devices, possibly in different network
namespaces, that can drop and delay frames like `tc qdisc ... netem loss P delay D` on both
ends. The fault lab uses it where the kernel has no sch_netem.

  wire.py --a NS:TAP --b NS:TAP [--loss 0.2] [--delay-ms 100] [--seed 1]

Starts in "pass" mode (every frame forwarded at once). SIGUSR1 switches to "impaired"
(each frame dropped with probability --loss, the rest delivered --delay-ms later, order
kept), SIGUSR2 back to "pass"; SIGTERM/SIGINT stop it. One line on stderr per event.
The TAP devices must exist (ip tuntap add dev NAME mode tap) in their namespaces."""
import argparse
import collections
import ctypes
import fcntl
import os
import random
import select
import signal
import struct
import sys
import time

TUNSETIFF = 0x400454CA
IFF_TAP = 0x0002
IFF_NO_PI = 0x1000
CLONE_NEWNET = 0x40000000


def log(msg):
    sys.stderr.write(f"wire: {msg}\n")
    sys.stderr.flush()


def open_tap(ns, name):
    libc = ctypes.CDLL(None, use_errno=True)
    own = os.open("/proc/self/ns/net", os.O_RDONLY)
    target = os.open(f"/var/run/netns/{ns}", os.O_RDONLY)
    try:
        if libc.setns(target, CLONE_NEWNET) != 0:
            raise OSError(ctypes.get_errno(), f"setns into {ns}")
        fd = os.open("/dev/net/tun", os.O_RDWR | os.O_NONBLOCK)
        fcntl.ioctl(fd, TUNSETIFF, struct.pack("16sH", name.encode(), IFF_TAP | IFF_NO_PI))
    finally:
        libc.setns(own, CLONE_NEWNET)
        os.close(own)
        os.close(target)
    return fd


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter,
                                 epilog=__doc__.split("\n\n", 1)[1])
    ap.add_argument("--a", required=True, help="NS:TAP of one end")
    ap.add_argument("--b", required=True, help="NS:TAP of the other end")
    ap.add_argument("--loss", type=float, default=0.2, help="drop probability when impaired")
    ap.add_argument("--delay-ms", type=float, default=100.0, help="one-way delay when impaired")
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args()
    if not 0 <= args.loss <= 1 or args.delay_ms < 0:
        ap.error("--loss must be in [0, 1] and --delay-ms >= 0")
    ends = []
    for spec in (args.a, args.b):
        ns, _, dev = spec.partition(":")
        if not ns or not dev:
            ap.error(f"'{spec}' is not NS:TAP")
        try:
            ends.append(open_tap(ns, dev))
        except OSError as e:
            log(f"cannot open TAP {dev} in namespace {ns}: {e}; exiting")
            return 1
    other = {ends[0]: ends[1], ends[1]: ends[0]}
    state = {"impaired": False, "stop": False}
    rng = random.Random(args.seed)
    stats = collections.Counter()
    queue = collections.deque()  # (due monotonic s, out fd, frame)

    def on_signal(sig, _frame):
        if sig == signal.SIGUSR1:
            state["impaired"] = True
            log(f"impaired: loss {args.loss * 100:.0f} %, delay {args.delay_ms:.0f} ms each way")
        elif sig == signal.SIGUSR2:
            state["impaired"] = False
            log("pass: frames forwarded at once")
        else:
            state["stop"] = True

    for s in (signal.SIGUSR1, signal.SIGUSR2, signal.SIGTERM, signal.SIGINT):
        signal.signal(s, on_signal)
    log(f"forwarding {args.a} <-> {args.b} (pass)")

    def write(fd, frame):
        try:
            os.write(fd, frame)
            stats["forwarded"] += 1
        except OSError:  # that end is down: the frame is lost, as on a cable
            stats["lost_down"] += 1

    while not state["stop"]:
        now = time.monotonic()
        while queue and queue[0][0] <= now:
            _, fd, frame = queue.popleft()
            write(fd, frame)
        timeout = max(0.0, queue[0][0] - now) if queue else 0.2
        try:
            ready, _, _ = select.select(ends, [], [], timeout)
        except InterruptedError:
            continue
        for fd in ready:
            for _ in range(64):
                try:
                    frame = os.read(fd, 65536)
                except BlockingIOError:
                    break
                except OSError:
                    break
                if not state["impaired"]:
                    if queue:  # keep the order behind frames still in flight
                        queue.append((time.monotonic(), other[fd], frame))
                    else:
                        write(other[fd], frame)
                elif rng.random() < args.loss:
                    stats["dropped"] += 1
                else:
                    queue.append((time.monotonic() + args.delay_ms / 1000.0, other[fd], frame))
    log(f"stopped: {stats['forwarded']} frames forwarded, {stats['dropped']} dropped, "
        f"{stats['lost_down']} lost on a down end")
    return 0


if __name__ == "__main__":
    sys.exit(main())
