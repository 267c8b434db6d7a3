#!/usr/bin/env node
// motion_replay.js: the WebAssembly half of the native/WASM comparison (tests/wasm/README.md).
// Loads the page's engine module (roomcast_motion.js + .wasm, built by emcc from the same
// sources), feeds it a clip written by `motion_replay frames` and prints the same lines as
// `motion_replay run`: the frame index and every double of the result as its 64-bit pattern.
//   node motion_replay.js MODULE.js CLIP [translation|rotation] [repeat]
'use strict';
const fs = require('fs');
const path = require('path');

const [modulePath, clipPath, mode = 'translation', repeatArg = '1'] = process.argv.slice(2);
if (!modulePath || !clipPath || process.argv.includes('--help')) {
  console.log('usage: node motion_replay.js MODULE.js CLIP [translation|rotation] [repeat]');
  process.exit(modulePath ? 0 : 2);
}
const clip = fs.readFileSync(clipPath);
const nl = clip.indexOf(10);
const [magic, w, h, n] = clip.subarray(0, nl).toString().split(' ');
if (magic !== 'RCGREY') {
  console.error(`motion_replay.js: ${clipPath} is not a clip`);
  process.exit(1);
}
const width = Number(w), height = Number(h), count = Number(n), size = width * height;
const factory = require(path.resolve(modulePath));
// Node has fetch() but no file URLs for it: hand the module its bytes.
const wasmPath = path.resolve(modulePath).replace(/\.js$/, '.wasm');
factory({wasmBinary: fs.readFileSync(wasmPath)}).then((m) => {
  const bits = new DataView(new ArrayBuffer(8));
  const hex = (v) => {
    bits.setFloat64(0, v, true);
    return bits.getBigUint64(0, true).toString(16).padStart(16, '0');
  };
  const times = [];
  const out = [];
  for (let r = 0; r < Math.max(1, Number(repeatArg)); ++r) {
    const e = m._rc_motion_create(mode === 'rotation' ? 1 : 0, 0, 0, 0);
    for (let i = 0; i < count; ++i) {
      const buf = m._rc_motion_frame(e, width, height, 1);
      m.HEAPU8.set(clip.subarray(nl + 1 + i * size, nl + 1 + (i + 1) * size), buf);
      const t0 = performance.now();
      m._rc_motion_step_grey(e, buf, width, height, width);
      // The first run warms the JIT up (V8 compiles the module in tiers): timed only alone.
      if (r > 0 || Number(repeatArg) <= 1) times.push((performance.now() - t0) * 1000);
      if (r > 0) continue;
      const res = new Float64Array(m.HEAPU8.buffer, m._rc_motion_result(e), 11);
      out.push(`${i} ${Array.from(res, hex).join(' ')}`);
    }
    m._rc_motion_destroy(e);
  }
  process.stdout.write(out.join('\n') + '\n');
  times.sort((a, b) => a - b);
  const pct = (p) => times[Math.min(times.length - 1, Math.floor(p * times.length))];
  console.error(`wasm ${m.UTF8ToString(m._rc_motion_simd())} ${clipPath} mode=${mode} ` +
                `frames=${times.length} p50_us=${pct(0.5).toFixed(1)} p99_us=${pct(0.99).toFixed(1)}`);
});
