"""The editor's wire format for the lab's hostile peers, encoded and decoded by hand (no
protobuf module needed): a frame is a 4-byte big-endian length, then one serialized
roomcast.v1.Envelope (proto/roomcast.proto)."""
import struct


def varint(n):
    out = bytearray()
    while True:
        b = n & 0x7F
        n >>= 7
        out.append(b | (0x80 if n else 0))
        if not n:
            return bytes(out)


def field(number, payload):
    """A LEN field (wire type 2)."""
    return varint((number << 3) | 2) + varint(len(payload)) + payload


def uint_field(number, value):
    """A varint field (wire type 0)."""
    return varint(number << 3) + varint(value)


def frame(envelope):
    return struct.pack(">I", len(envelope)) + envelope


def read_varint(buf, i):
    n = shift = 0
    while True:
        b = buf[i]
        i += 1
        n |= (b & 0x7F) << shift
        shift += 7
        if not b & 0x80:
            return n, i


def fields(msg):
    """(number, value) of every field of one message: an int for varints, bytes for LEN
    fields. Stops at the first field of another wire type (the lab reads no others)."""
    k = 0
    while k < len(msg):
        tag, k = read_varint(msg, k)
        if tag & 7 == 0:
            v, k = read_varint(msg, k)
        elif tag & 7 == 2:
            ln, k = read_varint(msg, k)
            v, k = msg[k:k + ln], k + ln
        else:
            return
        yield tag >> 3, v


def envelope_fields(data, number):
    """The payload of Envelope field `number` in every complete frame of `data`."""
    i = 0
    while i + 4 <= len(data):
        (n,) = struct.unpack(">I", data[i:i + 4])
        if i + 4 + n > len(data):
            return
        env = data[i + 4:i + 4 + n]
        i += 4 + n
        for num, v in fields(env):
            if num == number and isinstance(v, bytes):
                yield v
