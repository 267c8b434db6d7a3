// The phone page: the rear camera at 320x240, the motion engine in a Web Worker
// (engine_worker.js), one MotionVector per frame over the editor's WebSocket (/handheld/ws)
// as one binary Envelope (envelope.js), touch areas for the buttons and the wheel, rotation
// mode with the orientation sensors as ImuSample, the state and a stop button.
//
// Pairing and trust: the pairing URL (the dashboard's QR code) carries the one-time code in
// its fragment (#code=123456, never sent in a request); the page sends it in a PairRequest,
// keeps the per-device token the editor answers in localStorage, and authenticates every
// WebSocket with the TCP handheld's HMAC challenge-response (WebCrypto). A browser cannot
// export its TLS session's keying material, so the proofs carry no channel binding.
'use strict';

const E = RoomcastEnvelope;
const $ = (id) => document.getElementById(id);
const WIDTH = 320, HEIGHT = 240, FPS = 30;
const store = window.localStorage;
const params = new URLSearchParams(location.hash.slice(1) || location.search.slice(1));

const page = {
  state: 'starting',
  deviceId: store.getItem('roomcast.device_id'),
  token: store.getItem('roomcast.token') ? b64decode(store.getItem('roomcast.token')) : null,
  code: params.get('code'),
  ws: null,
  counterNonce: null,
  controlling: false,
  stopped: false,
  refused: false,
  rotation: false,
  buttons: 0,
  wheel: 0,
  seq: 0,
  engineReady: false,
  busy: false,  // a frame is in the worker
  // engineMs: the engine's step in the worker; sendMs: the frame drawn from the camera to its
  // vector handed to the WebSocket (grey conversion, worker round trip and engine included).
  stats: {frames: 0, sent: 0, engineMs: [], sendMs: []},
};
if (!page.deviceId) {
  const r = crypto.getRandomValues(new Uint8Array(4));
  page.deviceId = 'phone-' + Array.from(r, (b) => b.toString(16).padStart(2, '0')).join('');
  store.setItem('roomcast.device_id', page.deviceId);
}
// A code in the address pairs once: take it out so a reload authenticates with the token.
if (page.code) history.replaceState(null, '', location.pathname);
window.roomcastPage = page;  // for a test driving the page through DevTools

function b64encode(bytes) { return btoa(String.fromCharCode(...bytes)); }
function b64decode(s) { return Uint8Array.from(atob(s), (c) => c.charCodeAt(0)); }
function concat(...parts) {
  const enc = new TextEncoder();
  const arrays = parts.map((p) => (typeof p === 'string' ? enc.encode(p) : p));
  const out = new Uint8Array(arrays.reduce((n, a) => n + a.length, 0));
  let i = 0;
  for (const a of arrays) { out.set(a, i); i += a.length; }
  return out;
}
async function hmac(key, data) {
  const k = await crypto.subtle.importKey('raw', key, {name: 'HMAC', hash: 'SHA-256'}, false,
                                          ['sign']);
  return new Uint8Array(await crypto.subtle.sign('HMAC', k, data));
}
function equal(a, b) {
  if (a.length !== b.length) return false;
  let d = 0;
  for (let i = 0; i < a.length; ++i) d |= a[i] ^ b[i];
  return d === 0;
}

function show(state, info) {
  page.state = state;
  const names = {
    starting: 'starting', unpaired: 'not paired: scan the code on the dashboard',
    pairing: 'pairing', authenticating: 'authenticating', waiting: 'paired, waiting',
    controlling: 'controlling the pointer', lost: 'editor lost, reconnecting',
    refused: 'refused', stopped: 'stopped',
  };
  $('state').textContent = names[state] || state;
  $('state').className = state;
  if (info !== undefined) $('info').textContent = info;
}

// ---- WebSocket ----------------------------------------------------------------------

function send(bytes) {
  if (page.ws && page.ws.readyState === WebSocket.OPEN) { page.ws.send(bytes); return true; }
  return false;
}

function connect() {
  if (page.stopped || page.refused) return;
  if (!page.token && !page.code) return show('unpaired', '');
  const ws = new WebSocket((location.protocol === 'https:' ? 'wss://' : 'ws://') + location.host +
                           '/handheld/ws');
  ws.binaryType = 'arraybuffer';
  page.ws = ws;
  ws.onopen = () => {
    if (page.code && !page.token) {
      show('pairing');
      send(E.pairRequest(page.deviceId, 'phone ' + page.deviceId, page.code));
    } else {
      startAuth();
    }
  };
  ws.onmessage = (event) => onMessage(new Uint8Array(event.data)).catch((e) => {
    show('refused', String(e));
    ws.close();
  });
  ws.onclose = (event) => {
    if (page.ws !== ws) return;
    page.ws = null;
    page.controlling = false;
    if (page.stopped || page.refused) return;
    show('lost', event.reason || 'the connection closed');
    setTimeout(connect, 2000);
  };
}

function startAuth() {
  show('authenticating');
  page.counterNonce = crypto.getRandomValues(new Uint8Array(32));
  send(E.authResponse(page.deviceId, page.counterNonce, null));
}

async function onMessage(bytes) {
  const m = E.decode(bytes);
  if (m.type === 'pair_response') {
    if (!m.ok || !m.token) return refuse('pairing refused: ' + m.message);
    page.token = m.token;
    page.code = null;
    store.setItem('roomcast.token', b64encode(m.token));
    startAuth();
  } else if (m.type === 'auth_challenge') {
    if (m.protocolVersion !== E.PROTOCOL_VERSION)
      return refuse(`the editor speaks protocol ${m.protocolVersion}, this page ${E.PROTOCOL_VERSION}`);
    // The editor proves it holds the token too before the page proves anything.
    const mine = await hmac(page.token, concat('roomcast-v1-editor', page.deviceId,
                                                page.counterNonce, m.nonce));
    if (m.nonce.length !== 32 || !equal(mine, m.mac))
      return refuse('the editor could not prove it knows this device: pair again');
    const mac = await hmac(page.token, concat('roomcast-v1', 'handheld', page.deviceId, m.nonce,
                                               page.counterNonce));
    send(E.authResponse(page.deviceId, null, mac));
    send(E.handheldHello({deviceId: page.deviceId, name: 'phone ' + page.deviceId,
                          mode: page.rotation ? 'rotation' : 'mouse', width: WIDTH,
                          height: HEIGHT, fps: FPS}));
  } else if (m.type === 'handheld_status') {
    page.controlling = m.state === 'controlling';
    if (m.state === 'refused') return refuse(m.message);
    show(page.controlling ? 'controlling' : 'waiting', m.message);
  } else if (m.type === 'error') {
    // ERROR_AUTH: not paired, revoked or a wrong code; the stored token is of no use.
    if (m.code === 4) {
      store.removeItem('roomcast.token');
      page.token = null;
    }
    refuse(m.message);
  }
}

function refuse(message) {
  page.refused = true;
  page.controlling = false;
  show('refused', message);
  if (page.ws) page.ws.close();
}

// ---- camera and engine ------------------------------------------------------------------

// Absolute: the page may be /handheld or /handheld/ (relative names would differ).
const worker = new Worker('/handheld/engine_worker.js');
const canvas = document.createElement('canvas');
canvas.width = WIDTH;
canvas.height = HEIGHT;
const ctx = canvas.getContext('2d', {willReadFrequently: true});
const video = $('preview');

worker.onmessage = (event) => {
  const m = event.data;
  if (m.type === 'ready') { page.engineReady = true; page.simd = m.simd; return; }
  if (m.type === 'error') return show(page.state, m.message);
  page.busy = false;
  page.stats.frames += 1;
  page.stats.last = {valid: m.valid, dx: m.dx, dy: m.dy, dtheta: m.dtheta};
  page.stats.engineMs.push(m.engineMs);
  if (page.stats.engineMs.length > 1000) page.stats.engineMs.shift();
  if (!page.controlling || page.stopped) return;
  const sent = send(E.motionVector({seq: ++page.seq, timeUs: m.timeUs, dx: m.valid ? m.dx : 0,
                                    dy: m.valid ? m.dy : 0, dtheta: m.valid ? m.dtheta : 0,
                                    level: m.level, confidence: m.valid ? m.confidence : 0,
                                    buttons: page.buttons, wheel: page.wheel}));
  if (sent) {
    page.wheel = 0;
    page.stats.sent += 1;
    page.stats.sendMs.push(performance.now() - m.drawnMs);
    if (page.stats.sendMs.length > 1000) page.stats.sendMs.shift();
  }
};

function onFrame() {
  if (video.readyState >= 2 && page.engineReady && !page.busy) {
    const drawnMs = performance.now();
    const timeUs = (performance.timeOrigin + drawnMs) * 1000;
    ctx.drawImage(video, 0, 0, WIDTH, HEIGHT);
    const image = ctx.getImageData(0, 0, WIDTH, HEIGHT);
    page.busy = true;
    worker.postMessage({cmd: 'frame', rgba: image.data.buffer, width: WIDTH, height: HEIGHT,
                        timeUs, drawnMs}, [image.data.buffer]);
  }
  if (video.requestVideoFrameCallback) video.requestVideoFrameCallback(onFrame);
  else setTimeout(onFrame, 1000 / FPS);
}

async function startCamera() {
  try {
    const stream = await navigator.mediaDevices.getUserMedia({
      video: {facingMode: 'environment', width: WIDTH, height: HEIGHT, frameRate: FPS},
      audio: false});
    video.srcObject = stream;
    await video.play();
    onFrame();
  } catch (e) {
    show(page.state, 'no camera: ' + e + (window.isSecureContext ? ''
        : ' (the page needs https://: see the README on the certificate)'));
  }
}

// ---- touch areas ------------------------------------------------------------------------

function holdKey(id, bit) {
  const el = $(id);
  const up = () => { page.buttons &= ~bit; el.classList.remove('down'); };
  el.addEventListener('pointerdown', (e) => {
    e.preventDefault();
    page.buttons |= bit;
    el.classList.add('down');
  });
  el.addEventListener('pointerup', up);
  el.addEventListener('pointercancel', up);
  el.addEventListener('pointerleave', up);
}
holdKey('left', 1);
holdKey('right', 2);
holdKey('middle', 4);

let scrollY = null;
$('scroll').addEventListener('pointerdown', (e) => { scrollY = e.clientY; });
$('scroll').addEventListener('pointermove', (e) => {
  if (scrollY === null) return;
  const steps = Math.trunc((scrollY - e.clientY) / 24);  // a finger's 24 px: one wheel step
  if (steps !== 0) { page.wheel += steps; scrollY -= steps * 24; }
});
for (const ev of ['pointerup', 'pointercancel', 'pointerleave'])
  $('scroll').addEventListener(ev, () => { scrollY = null; });

$('stop').addEventListener('click', () => {
  page.stopped = !page.stopped;
  $('stop').classList.toggle('stopped', page.stopped);
  $('stop').textContent = page.stopped ? 'START' : 'STOP';
  if (page.stopped) {
    // Buttons up, then the connection closes: the editor releases the pointer.
    page.buttons = 0;
    send(E.motionVector({seq: ++page.seq, timeUs: Date.now() * 1000, dx: 0, dy: 0, dtheta: 0,
                         level: 0, confidence: 0, buttons: 0, wheel: 0}));
    if (page.ws) page.ws.close();
    show('stopped', '');
  } else {
    page.refused = false;
    connect();
  }
});

// Rotation mode: the engine tracks two blocks, and the phone's accelerometer (gravity gives
// the roll) goes to the editor as ImuSample, as a roomcast-handheld's IMU does.
function onMotion(e) {
  const a = e.accelerationIncludingGravity, r = e.rotationRate;
  if (!a || !page.controlling || page.stopped) return;
  const rad = Math.PI / 180;
  send(E.imuSample({timeUs: Date.now() * 1000, ax: a.x || 0, ay: a.y || 0, az: a.z || 0,
                    gx: r ? (r.beta || 0) * rad : 0, gy: r ? (r.gamma || 0) * rad : 0,
                    gz: r ? (r.alpha || 0) * rad : 0}));
}
$('rotation').addEventListener('click', async () => {
  page.rotation = !page.rotation;
  $('rotation').textContent = 'rotation: ' + (page.rotation ? 'on' : 'off');
  worker.postMessage({cmd: 'mode', rotation: page.rotation});
  if (page.rotation) {
    // iOS asks the user once, and only from a tap.
    if (typeof DeviceMotionEvent !== 'undefined' && DeviceMotionEvent.requestPermission) {
      try { await DeviceMotionEvent.requestPermission(); } catch (e) { /* refused: no IMU */ }
    }
    window.addEventListener('devicemotion', onMotion);
  } else {
    window.removeEventListener('devicemotion', onMotion);
  }
  // The hello names the mode: reconnect so the editor knows.
  if (page.ws) page.ws.close();
});

show('starting');
startCamera();
connect();
