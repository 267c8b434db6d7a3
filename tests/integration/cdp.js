#!/usr/bin/env node
// A minimal Chrome DevTools Protocol client for the phone page's integration test
// (phone_page.sh): node 20 has no WebSocket client, so this speaks the WebSocket framing
// itself (text frames, masked as a client must). Commands:
//   node cdp.js PORT eval EXPR           prints the JSON value of EXPR in the page
//   node cdp.js PORT press SELECTOR MS   mouse down on the element's centre, MS ms, up
//                                        (the page's pointer events, as a finger's tap)
'use strict';
const http = require('http');
const crypto = require('crypto');

const [port, cmd, ...args] = process.argv.slice(2);
if (!port || !cmd) {
  console.log('usage: node cdp.js PORT eval EXPR | press SELECTOR MS');
  process.exit(2);
}

function getJson(path) {
  return new Promise((resolve, reject) => {
    http.get({host: '127.0.0.1', port, path}, (res) => {
      let body = '';
      res.on('data', (d) => (body += d));
      res.on('end', () => resolve(JSON.parse(body)));
    }).on('error', reject);
  });
}

function connect(url) {
  const u = new URL(url);
  return new Promise((resolve, reject) => {
    const req = http.request({host: u.hostname, port: u.port, path: u.pathname, headers: {
      Connection: 'Upgrade', Upgrade: 'websocket', 'Sec-WebSocket-Version': '13',
      'Sec-WebSocket-Key': crypto.randomBytes(16).toString('base64')}});
    req.on('upgrade', (res, socket) => resolve(socket));
    req.on('error', reject);
    req.end();
  });
}

function frame(text) {
  const payload = Buffer.from(text);
  const mask = crypto.randomBytes(4);
  let head;
  if (payload.length < 126) head = Buffer.from([0x81, 0x80 | payload.length]);
  else if (payload.length < 65536) {
    head = Buffer.alloc(4);
    head[0] = 0x81; head[1] = 0x80 | 126; head.writeUInt16BE(payload.length, 2);
  } else throw new Error('message too long');
  const body = Buffer.from(payload.map((b, i) => b ^ mask[i % 4]));
  return Buffer.concat([head, mask, body]);
}

async function main() {
  const pages = (await getJson('/json/list')).filter((t) => t.type === 'page');
  if (pages.length === 0) throw new Error('no page');
  const socket = await connect(pages[0].webSocketDebuggerUrl);
  let buffer = Buffer.alloc(0), nextId = 1;
  const waiting = new Map();
  socket.on('data', (d) => {
    buffer = Buffer.concat([buffer, d]);
    for (;;) {  // unmasked server frames
      if (buffer.length < 2) return;
      let len = buffer[1] & 0x7f, off = 2;
      if (len === 126) { if (buffer.length < 4) return; len = buffer.readUInt16BE(2); off = 4; }
      else if (len === 127) { if (buffer.length < 10) return; len = Number(buffer.readBigUInt64BE(2)); off = 10; }
      if (buffer.length < off + len) return;
      const msg = JSON.parse(buffer.subarray(off, off + len).toString());
      buffer = buffer.subarray(off + len);
      if (msg.id && waiting.has(msg.id)) { waiting.get(msg.id)(msg); waiting.delete(msg.id); }
    }
  });
  const call = (method, params = {}) => new Promise((resolve) => {
    const id = nextId++;
    waiting.set(id, resolve);
    socket.write(frame(JSON.stringify({id, method, params})));
  });
  const evaluate = async (expression) => {
    const r = await call('Runtime.evaluate', {expression, returnByValue: true, awaitPromise: true});
    if (r.result.exceptionDetails) throw new Error(JSON.stringify(r.result.exceptionDetails));
    return r.result.result.value;
  };
  if (cmd === 'eval') {
    console.log(JSON.stringify(await evaluate(args[0])));
  } else if (cmd === 'press') {
    const rect = await evaluate(`(() => { const r = document.querySelector(${JSON.stringify(args[0])})
        .getBoundingClientRect(); return {x: r.x + r.width / 2, y: r.y + r.height / 2}; })()`);
    const mouse = (type, buttons) => call('Input.dispatchMouseEvent',
        {type, x: rect.x, y: rect.y, button: 'left', buttons, clickCount: 1});
    await mouse('mousePressed', 1);
    await new Promise((r) => setTimeout(r, Number(args[1] || 300)));
    await mouse('mouseReleased', 0);
  } else {
    throw new Error('unknown command ' + cmd);
  }
  socket.destroy();
}
main().catch((e) => { console.error('cdp.js: ' + e.message); process.exit(1); });
