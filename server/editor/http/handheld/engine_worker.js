// The phone page's Web Worker: the motion engine (client/motion compiled to WebAssembly) run
// on each camera frame, off the page's thread. Messages in: {cmd: 'mode', rotation} (a new
// engine), {cmd: 'frame', rgba (ArrayBuffer), width, height, timeUs}; out: {type: 'ready',
// simd}, {type: 'vector', valid, dx, dy, dtheta, level, confidence, timeUs, engineMs}, and
// {type: 'error', message}.
'use strict';
importScripts('roomcast_motion.js');

let engine = null, module = null, rotation = false;

RoomcastMotion().then((m) => {
  module = m;
  engine = m._rc_motion_create(rotation ? 1 : 0, 0, 0, 0);
  postMessage({type: 'ready', simd: m.UTF8ToString(m._rc_motion_simd())});
}, (e) => postMessage({type: 'error', message: 'the motion engine did not load: ' + e}));

onmessage = (event) => {
  const msg = event.data;
  if (msg.cmd === 'mode') {
    rotation = !!msg.rotation;
    if (module) {
      module._rc_motion_destroy(engine);
      engine = module._rc_motion_create(rotation ? 1 : 0, 0, 0, 0);
    }
    return;
  }
  if (msg.cmd !== 'frame' || !module) return;
  const t0 = performance.now();
  const buf = module._rc_motion_frame(engine, msg.width, msg.height, 4);
  if (!buf) return postMessage({type: 'error', message: 'bad frame size'});
  module.HEAPU8.set(new Uint8Array(msg.rgba), buf);
  module._rc_motion_step_rgba(engine, buf, msg.width, msg.height, msg.width * 4);
  const r = new Float64Array(module.HEAPU8.buffer, module._rc_motion_result(engine), 11);
  postMessage({type: 'vector', valid: r[0] === 1, dx: r[1], dy: r[2], dtheta: r[3], level: r[5],
               confidence: r[6], timeUs: msg.timeUs, drawnMs: msg.drawnMs,
               engineMs: performance.now() - t0});
};
