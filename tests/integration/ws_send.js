#!/usr/bin/env node
// A raw WebSocket client for phone_page.sh (node 20 has none): connects to URL with an Origin,
// sends each HEX argument as one binary message, and prints every binary message the server
// sends back as hex, one a line, until the server closes (then "closed CODE") or 5 s pass.
//   node ws_send.js URL ORIGIN HEX...
'use strict';
const http = require('http');
const crypto = require('crypto');

const [url, origin, ...messages] = process.argv.slice(2);
if (!url) {
  console.log('usage: node ws_send.js URL ORIGIN HEX...');
  process.exit(2);
}
const u = new URL(url);
const req = http.request({host: u.hostname, port: u.port, path: u.pathname, headers: {
  Connection: 'Upgrade', Upgrade: 'websocket', 'Sec-WebSocket-Version': '13', Origin: origin,
  'Sec-WebSocket-Key': crypto.randomBytes(16).toString('base64')}});
req.on('response', (res) => { console.log('refused ' + res.statusCode); process.exit(0); });
req.on('error', (e) => { console.error('ws_send.js: ' + e.message); process.exit(1); });
req.on('upgrade', (res, socket) => {
  for (const hex of messages) {
    const payload = Buffer.from(hex, 'hex');
    const mask = crypto.randomBytes(4);
    const head = payload.length < 126 ? Buffer.from([0x82, 0x80 | payload.length])
                                      : Buffer.from([0x82, 0x80 | 126, payload.length >> 8, payload.length & 255]);
    socket.write(Buffer.concat([head, mask, Buffer.from(payload.map((b, i) => b ^ mask[i % 4]))]));
  }
  let buffer = Buffer.alloc(0);
  socket.on('data', (d) => {
    buffer = Buffer.concat([buffer, d]);
    while (buffer.length >= 2) {
      let len = buffer[1] & 0x7f, off = 2;
      if (len === 126) { if (buffer.length < 4) return; len = buffer.readUInt16BE(2); off = 4; }
      if (buffer.length < off + len) return;
      const op = buffer[0] & 0x0f, body = buffer.subarray(off, off + len);
      buffer = buffer.subarray(off + len);
      if (op === 2) console.log(body.toString('hex'));
      if (op === 8) { console.log('closed ' + (body.length >= 2 ? body.readUInt16BE(0) : 0)); process.exit(0); }
    }
  });
  socket.on('close', () => { console.log('closed'); process.exit(0); });
  setTimeout(() => { console.log('timeout'); process.exit(0); }, 5000);
});
req.end();
