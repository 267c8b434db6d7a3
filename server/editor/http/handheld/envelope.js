// The few roomcast.v1 messages the phone page sends and reads (proto/roomcast.proto), in
// protobuf's binary encoding written out by hand: one WebSocket message = one serialized
// Envelope, exactly what a TCP handheld sends after its 4-byte length. Field numbers are the
// .proto's; unknown fields are skipped, as protobuf does.
'use strict';

const RoomcastEnvelope = (() => {
  const PROTOCOL_VERSION = 2;

  class Writer {
    constructor() { this.bytes = []; }
    varint(v) {  // v: a Number or a BigInt >= 0
      let x = BigInt(v);
      while (x >= 0x80n) { this.bytes.push(Number(x & 0x7fn) | 0x80); x >>= 7n; }
      this.bytes.push(Number(x));
      return this;
    }
    tag(field, wire) { return this.varint((field << 3) | wire); }
    uint(field, v) { if (v) this.tag(field, 0).varint(v); return this; }
    sint32(field, v) {  // int32: a negative value is ten bytes of two's complement
      if (v) this.tag(field, 0).varint(v < 0 ? (1n << 64n) + BigInt(v) : v);
      return this;
    }
    bool(field, v) { if (v) this.tag(field, 0).varint(1); return this; }
    float(field, v) {
      if (v === 0) return this;
      const b = new Uint8Array(4);
      new DataView(b.buffer).setFloat32(0, v, true);
      this.tag(field, 5);
      this.bytes.push(...b);
      return this;
    }
    bytesField(field, data) {
      if (!data || data.length === 0) return this;
      this.tag(field, 2).varint(data.length);
      for (const c of data) this.bytes.push(c);
      return this;
    }
    string(field, s) { return this.bytesField(field, new TextEncoder().encode(s || '')); }
    message(field, w) { this.tag(field, 2).varint(w.bytes.length); this.bytes.push(...w.bytes); return this; }
    finish() { return new Uint8Array(this.bytes); }
  }

  // Fields of one message: {number: [values]}; varints as BigInt, fixed32 as the 4 bytes,
  // length-delimited as Uint8Array.
  function parse(bytes) {
    const fields = {};
    let i = 0;
    const varint = () => {
      let x = 0n, shift = 0n;
      for (;;) {
        if (i >= bytes.length) throw new Error('truncated varint');
        const b = bytes[i++];
        x |= BigInt(b & 0x7f) << shift;
        if ((b & 0x80) === 0) return x;
        shift += 7n;
        if (shift > 63n) throw new Error('varint too long');
      }
    };
    while (i < bytes.length) {
      const key = Number(varint());
      const field = key >> 3, wire = key & 7;
      let value;
      if (wire === 0) value = varint();
      else if (wire === 1) { value = bytes.subarray(i, i + 8); i += 8; }
      else if (wire === 5) { value = bytes.subarray(i, i + 4); i += 4; }
      else if (wire === 2) { const n = Number(varint()); value = bytes.subarray(i, i + n); i += n; }
      else throw new Error('wire type ' + wire);
      if (i > bytes.length) throw new Error('truncated field');
      (fields[field] = fields[field] || []).push(value);
    }
    return fields;
  }
  const text = (f, n) => (f[n] ? new TextDecoder().decode(f[n][0]) : '');
  const num = (f, n) => (f[n] ? Number(f[n][0]) : 0);

  const envelope = (field, w) => new Writer().message(field, w).finish();

  return {
    PROTOCOL_VERSION,
    pairRequest: (deviceId, name, code) => envelope(18, new Writer().string(1, deviceId)
        .string(2, name).string(3, code).uint(4, PROTOCOL_VERSION)),
    authResponse: (identity, counterNonce, mac) => envelope(12, new Writer().string(1, 'handheld')
        .string(2, identity).bytesField(3, counterNonce).bytesField(4, mac)
        .uint(5, mac ? 0 : PROTOCOL_VERSION)),
    handheldHello: (h) => envelope(9, new Writer().uint(1, PROTOCOL_VERSION).string(2, h.deviceId)
        .string(3, h.name).string(4, h.mode).uint(5, h.width).uint(6, h.height).float(7, h.fps)),
    motionVector: (v) => envelope(10, new Writer().uint(1, BigInt(v.seq))
        .uint(2, BigInt(Math.round(v.timeUs))).float(3, v.dx).float(4, v.dy).float(5, v.dtheta)
        .sint32(6, v.level).float(7, v.confidence).uint(8, v.buttons).float(9, v.wheel)),
    imuSample: (s) => envelope(16, new Writer().uint(1, BigInt(Math.round(s.timeUs)))
        .float(2, s.ax).float(3, s.ay).float(4, s.az).float(5, s.gx).float(6, s.gy).float(7, s.gz)),
    // {type, ...}: pair_response, auth_challenge, handheld_status, error; else {type: 'other'}.
    decode(bytes) {
      const env = parse(bytes);
      if (env[19]) {
        const f = parse(env[19][0]);
        return {type: 'pair_response', ok: num(f, 1) === 1, token: f[2] ? f[2][0].slice() : null,
                message: text(f, 3)};
      }
      if (env[11]) {
        const f = parse(env[11][0]);
        return {type: 'auth_challenge', nonce: f[1] ? f[1][0].slice() : new Uint8Array(0),
                mac: f[2] ? f[2][0].slice() : new Uint8Array(0), realm: text(f, 3),
                protocolVersion: num(f, 4)};
      }
      if (env[15]) {
        const f = parse(env[15][0]);
        const states = ['unspecified', 'controlling', 'waiting', 'refused'];
        return {type: 'handheld_status', state: states[num(f, 1)] || 'unspecified',
                message: text(f, 2), injector: text(f, 3)};
      }
      if (env[13]) {
        const f = parse(env[13][0]);
        return {type: 'error', code: num(f, 1), message: text(f, 2)};
      }
      return {type: 'other'};
    },
  };
})();
if (typeof module !== 'undefined') module.exports = RoomcastEnvelope;
