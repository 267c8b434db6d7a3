#!/usr/bin/env python3
"""Build head labels for a Pose2Sim demo clip from a colour-tracked cap plus hand key frames.

usage: make_labels.py --clip DIR --keys KEYS.json --out LABELS.json [--frames-dir FRAMES]

DIR is a Pose2Sim demo folder (videos/camNN.mp4, calibration/Calib.qca.txt).
KEYS.json holds the hand readings (see README.md in this folder).
FRAMES (optional) is a folder FRAMES/camNN/NNN.png of already extracted frames; without it
the videos are decoded with OpenCV.
"""
import argparse
import json
import os
import sys

import cv2
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from p2s_calib import load_qca, project, triangulate  # noqa: E402

CAMS = ['cam01', 'cam02', 'cam03', 'cam04']
_CAP_CACHE = {}  # cap tracks, reused when build() runs again on the same frames


def read_frames(args, cam):
    if args.frames_dir:
        d = os.path.join(args.frames_dir, cam)
        files = sorted(f for f in os.listdir(d) if f.endswith('.png'))
        return [cv2.imread(os.path.join(d, f)) for f in files]
    cap = cv2.VideoCapture(os.path.join(args.clip, 'videos', cam + '.mp4'))
    out = []
    while True:
        ok, im = cap.read()
        if not ok:
            break
        out.append(im)
    return out


def track_cap(frames, start, hide):
    """Cyan cap blob per frame, searched near the previous one. None when not found."""
    prev = np.array(start, float)
    out = []
    for f, im in enumerate(frames):
        if f in hide:
            out.append(None)
            continue
        hsv = cv2.cvtColor(im, cv2.COLOR_BGR2HSV)
        m = cv2.inRange(hsv, (84, 110, 50), (100, 255, 255))
        r = 90
        win = np.zeros_like(m)
        win[int(max(0, prev[1] - r)):int(prev[1] + r), int(max(0, prev[0] - r)):int(prev[0] + r)] = 1
        m = cv2.morphologyEx(m * win, cv2.MORPH_OPEN, np.ones((3, 3), np.uint8))
        n, lab, st, cen = cv2.connectedComponentsWithStats(m)
        cand = [i for i in range(1, n) if st[i, 4] >= 60]
        if not cand:
            out.append(None)
            continue
        best = max(cand, key=lambda i: st[i, 4] / (1 + np.linalg.norm(cen[i] - prev) / 40))
        keep = [i for i in cand if np.linalg.norm(cen[i] - cen[best]) < 45]
        ys, xs = np.nonzero(np.isin(lab, keep))
        c = np.array([xs.mean(), ys.mean()])
        out.append({'c': c, 'area': len(xs)})
        prev = c
    return out


def interp_keys(keys, f):
    """Linear interpolation of a {frame: vector} table at frame f (held at the ends)."""
    fs = sorted(keys)
    if f <= fs[0]:
        return np.array(keys[fs[0]], float)
    if f >= fs[-1]:
        return np.array(keys[fs[-1]], float)
    for a, b in zip(fs, fs[1:]):
        if a <= f <= b:
            w = (f - a) / (b - a)
            return (1 - w) * np.array(keys[a], float) + w * np.array(keys[b], float)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('--clip', required=True, help='Pose2Sim demo folder (videos/, calibration/)')
    ap.add_argument('--keys', required=True, help='hand key-frame readings (JSON)')
    ap.add_argument('--out', required=True, help='label file to write')
    ap.add_argument('--frames-dir', help='folder of extracted frames camNN/NNN.png (optional)')
    args = ap.parse_args()
    keys = json.load(open(args.keys))
    cams, frames = load_clip(args)
    out = build(keys, cams, frames)
    with open(args.out, 'w') as fh:
        json.dump(out, fh, indent=None, separators=(',', ':'))
        fh.write('\n')
    print('wrote', args.out)


def load_clip(args):
    """Calibration and frames of a clip; refuses a video whose size does not fit its calibration.
    Rule for Pose2Sim's 1080-wide cam01/cam02 (calibration 1088): the 8 missing columns are on the
    right, so pixel coordinates are unchanged (see README.md for the evidence)."""
    cams = load_qca(os.path.join(args.clip, 'calibration', 'Calib.qca.txt'))
    frames = {c: read_frames(args, c) for c in CAMS}
    for c in CAMS:
        if not frames[c]:
            sys.exit('%s: no frames for %s' % (args.clip, c))
        h, w = frames[c][0].shape[:2]
        cw, ch = cams[c]['size']
        if h != ch or not (0 <= cw - w <= 8):
            sys.exit('%s: %s is %dx%d but its calibration is %dx%d (only a crop of <= 8 columns on '
                     'the right is accepted)' % (args.clip, c, w, h, cw, ch))
    return cams, frames


def build(keys, cams, frames):
    n = min(len(v) for v in frames.values())
    fx = {c: cams[c]['K'][0, 0] for c in CAMS}

    # 1. target: cap per view, 3-D cap track (for depth only)
    caps = {}
    for c in CAMS:
        start = tuple(keys['target']['cap_start'][c])
        hide = frozenset(keys['target'].get('cap_hidden', {}).get(c, []))
        if (id(frames[c]), start, hide) not in _CAP_CACHE:
            _CAP_CACHE[(id(frames[c]), start, hide)] = track_cap(frames[c], start, hide)
        caps[c] = _CAP_CACHE[(id(frames[c]), start, hide)]
    depth = {c: np.zeros(n) for c in CAMS}
    X3 = []
    for f in range(n):
        obs = {c: caps[c][f]['c'] for c in CAMS if caps[c][f] is not None}
        X3.append(triangulate(cams, obs) if len(obs) >= 2 else None)
    X3 = fill_track(X3)
    for c in CAMS:
        for f in range(n):
            depth[c][f] = project(cams[c], X3[f])[1][0]

    out = {'clip': keys['clip'], 'target': keys['target']['name'], 'fps': 60, 'cameras': {}}
    for c in CAMS:
        h, w = frames[c][0].shape[:2]
        tk = {int(k): v for k, v in keys['target']['views'][c].items()}
        # key readings [x, y, hx, hy] in pixels -> offset from cap and size, in metres at the head's depth
        mk = {}
        for f, (x, y, hx, hy) in tk.items():
            cc = caps[c][f]['c']
            s = depth[c][f] / fx[c]
            mk[f] = [(x - cc[0]) * s, (y - cc[1]) * s, hx * s, hy * s]
        hidden = set(keys['target'].get('head_hidden', {}).get(c, []))
        fr = []
        for f in range(n):
            if caps[c][f] is None or f in hidden:
                fr.append({'frame': f, 'visible': False})
                continue
            s = fx[c] / depth[c][f]
            ox, oy, rx, ry = interp_keys(mk, f) * s
            cc = caps[c][f]['c']
            fr.append({'frame': f, 'visible': True, 'x': round(float(cc[0] + ox), 1),
                       'y': round(float(cc[1] + oy), 1), 'hx': round(float(rx), 1), 'hy': round(float(ry), 1)})
        out['cameras'][c] = {'width': w, 'height': h, 'frames': fr}
    reproject_occluded(keys['target'].get('reproject', {}), cams, out, n, fx, depth)
    if keys.get('others'):
        for c in CAMS:
            for e in out['cameras'][c]['frames']:
                e['others'] = []

    # 2. others: key frames per view, 3-D interpolation between them, per-view correction
    for o in keys.get('others', []):
        add_other(o, cams, out, n, fx)
    return out


def reproject_occluded(ranges, cams, out, n, fx, depth):
    """Frames [a, b] of a view where the cap is partly hidden (its blob centre is biased):
    the head there is the 3-D head triangulated from the other views' labels, reprojected,
    plus this view's own offset (label - reprojection) measured just outside the range."""
    if not ranges:
        return
    X = [None] * n
    for f in range(n):
        obs = {}
        for c in CAMS:
            e = out['cameras'][c]['frames'][f]
            if e['visible'] and not any(a <= f <= b for a, b in ranges.get(c, [])):
                obs[c] = (e['x'], e['y'])
        if len(obs) >= 2:
            X[f] = triangulate(cams, obs)
    X = fill_track(X)
    for c, rs in ranges.items():
        fr = out['cameras'][c]['frames']

        def offset(f):
            uv, _ = project(cams[c], X[f])
            e = fr[f]
            s = depth[c][f] / fx[c]
            return np.array([(e['x'] - uv[0][0]) * s, (e['y'] - uv[0][1]) * s, e['hx'] * s, e['hy'] * s])

        for a, b in rs:
            before = np.mean([offset(f) for f in range(max(0, a - 3), a) if fr[f]['visible']] or [offset(b + 1)], 0)
            after = np.mean([offset(f) for f in range(b + 1, min(n, b + 4)) if fr[f]['visible']] or [before], 0)
            for f in range(a, b + 1):
                w = (f - a + 1) / (b - a + 2)
                ox, oy, rx, ry = ((1 - w) * before + w * after) * fx[c] / depth[c][f]
                uv, _ = project(cams[c], X[f])
                fr[f] = {'frame': f, 'visible': True, 'x': round(float(uv[0][0] + ox), 1),
                         'y': round(float(uv[0][1] + oy), 1), 'hx': round(float(rx), 1), 'hy': round(float(ry), 1)}


def fill_track(X3):
    idx = [i for i, x in enumerate(X3) if x is not None]
    arr = np.array([X3[i] for i in idx])
    return [np.array([np.interp(f, idx, arr[:, k]) for k in range(3)]) for f in range(len(X3))]


def add_other(o, cams, out, n, fx):
    """A person without a colour marker: hand key frames [x, y, hx, hy] in >= 2 views,
    triangulated, interpolated in 3-D, reprojected, plus the per-view residual at the keys
    (interpolated), so the label is where the image shows the head, not where the calibration says."""
    views = {c: {int(k): v for k, v in d.items()} for c, d in o['views'].items()}
    kf = sorted({f for d in views.values() for f in d})
    X = {}
    for f in kf:
        obs = {c: d[f][:2] for c, d in views.items() if f in d and d[f] is not None}
        if len(obs) >= 2:
            X[f] = triangulate(cams, obs)
    fs = sorted(X)
    arr = np.array([X[f] for f in fs])

    def X_at(f):
        return np.array([np.interp(f, fs, arr[:, k]) for k in range(3)])

    for c in CAMS:
        w, h = out['cameras'][c]['width'], out['cameras'][c]['height']
        corr = {}
        for f, v in views.get(c, {}).items():
            if v is None:
                continue
            uv, d = project(cams[c], X_at(f))
            s = d[0] / fx[c]
            corr[f] = [v[0] - uv[0][0], v[1] - uv[0][1], v[2] * s, v[3] * s]
        hidden = o.get('hidden', {}).get(c, [])
        for f in range(n):
            if any(a <= f <= b for a, b in hidden):
                continue
            uv, d = project(cams[c], X_at(f))
            if corr:
                dx, dy, rx, ry = interp_keys(corr, f)
            else:
                dx, dy, rx, ry = 0, 0, o['radius'][0], o['radius'][1]
            s = fx[c] / d[0]
            x, y = uv[0][0] + dx, uv[0][1] + dy
            if not (0 <= x < w and 0 <= y < h):
                continue
            out['cameras'][c]['frames'][f].setdefault('others', []).append(
                {'x': round(float(x), 1), 'y': round(float(y), 1), 'hx': round(float(rx * s), 1),
                 'hy': round(float(ry * s), 1)})


if __name__ == '__main__':
    main()
