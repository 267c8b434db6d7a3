#!/usr/bin/env python3
"""Build head labels for a caliscope session clip from hand key frames plus image tracking.

usage: caliscope_labels.py --videos DIR --keys KEYS.json --out LABELS.json [--frames-dir FRAMES]
       caliscope_labels.py --videos DIR --keys KEYS.json --check-keys
       caliscope_labels.py --labels LABELS.json --keys KEYS.json --check-calib camera_array.toml

DIR holds caliscope's cam_0.mp4 .. cam_3.mp4 (one session's calibration/extrinsic folder).
KEYS.json holds the hand readings (README.md in this folder): per view, frame: [x, y, hx, hy],
the head's upright ellipse read on a pixel grid. Between two keys of a view the head is
followed by template matching (normalised cross-correlation of the key's head patch, frame
to frame, forward from the earlier key and backward from the later one) and the two tracks
are blended so that the label is exactly the reading at both keys; where a track loses the
head (correlation < 0.6, or the two tracks disagree by more than half the head width) the
position is the linear interpolation of the keys. Half axes are interpolated linearly.
`others` (heads of other people) are key readings too, interpolated linearly, only over the
spans the keys give. FRAMES (optional): already extracted frames FRAMES/cam_N/NNN.png.

--check-keys: leave-one-key-out. Each inner key of each view is removed in turn, the view is
rebuilt without it and compared with the reading (the gap is then twice the real one, so this
overstates the error). --check-calib: at every key frame the head is triangulated from the
other views' readings and projected into each view (the calibration against the image; the
centre of a head ellipse is not quite the same 3-D point from every side, a few cm).
"""
import argparse
import json
import os
import sys

import cv2
import numpy as np

MIN_NCC = 0.6


def read_frames(args, cam):
    if args.frames_dir:
        d = os.path.join(args.frames_dir, cam)
        files = sorted(f for f in os.listdir(d) if f.endswith('.png'))
        return [cv2.imread(os.path.join(d, f)) for f in files]
    cap = cv2.VideoCapture(os.path.join(args.videos, cam + '.mp4'))
    out = []
    while True:
        ok, im = cap.read()
        if not ok:
            break
        out.append(im)
    return out


def patch_box(x, y, hx, hy, w, h):
    """The inner part of the head ellipse (face and hair, not background), clipped."""
    ax, ay = 0.7 * hx, 0.7 * hy
    x0, y0 = int(round(max(0, x - ax))), int(round(max(0, y - ay)))
    x1, y1 = int(round(min(w, x + ax))), int(round(min(h, y + ay)))
    return x0, y0, x1, y1


def track(grey, start_frame, start, step, stop, radius):
    """Follow the head from start_frame (start = [x, y, hx, hy]) in direction step up to stop
    (exclusive). Returns {frame: (x, y, ncc)}."""
    h, w = grey[0].shape
    x, y, hx, hy = start
    out = {}
    f = start_frame
    while f + step != stop:
        x0, y0, x1, y1 = patch_box(x, y, hx, hy, w, h)
        if x1 - x0 < 8 or y1 - y0 < 8:
            break
        tpl = grey[f][y0:y1, x0:x1]
        ox, oy = x - x0, y - y0  # the centre inside the patch
        nf = f + step
        sx0, sy0 = max(0, x0 - radius), max(0, y0 - radius)
        sx1, sy1 = min(w, x1 + radius), min(h, y1 + radius)
        win = grey[nf][sy0:sy1, sx0:sx1]
        if win.shape[0] < tpl.shape[0] or win.shape[1] < tpl.shape[1]:
            break
        r = cv2.matchTemplate(win, tpl, cv2.TM_CCOEFF_NORMED)
        _, ncc, _, loc = cv2.minMaxLoc(r)
        x, y = sx0 + loc[0] + ox, sy0 + loc[1] + oy
        out[nf] = (x, y, ncc)
        f = nf
    return out


def view_labels(grey, keys, n, radius):
    """keys {frame: [x, y, hx, hy]} -> per frame [x, y, hx, hy] or None outside the keys' span,
    and per frame how it was made ('key', 'track', 'interp')."""
    fs = sorted(keys)
    lab = [None] * n
    how = [None] * n
    for f in fs:
        lab[f] = list(map(float, keys[f]))
        how[f] = 'key'
    for a, b in zip(fs, fs[1:]):
        ka, kb = np.array(keys[a], float), np.array(keys[b], float)
        fwd = track(grey, a, ka, 1, b, radius)
        bwd = track(grey, b, kb, -1, a, radius)
        for f in range(a + 1, b):
            wgt = (f - a) / (b - a)
            lin = (1 - wgt) * ka + wgt * kb
            p, q = fwd.get(f), bwd.get(f)
            ok = (p and q and p[2] >= MIN_NCC and q[2] >= MIN_NCC and
                  np.hypot(p[0] - q[0], p[1] - q[1]) <= 0.5 * lin[2])
            if ok:
                # drift of each track is 0 at its own key; blend so both keys are met exactly
                x = (1 - wgt) * p[0] + wgt * q[0]
                y = (1 - wgt) * p[1] + wgt * q[1]
                lab[f] = [x, y, lin[2], lin[3]]
                how[f] = 'track'
            else:
                lab[f] = list(lin)
                how[f] = 'interp'
    return lab, how


def interp_span(keys, f):
    fs = sorted(keys)
    if f < fs[0] or f > fs[-1]:
        return None
    for a, b in zip(fs, fs[1:]):
        if a <= f <= b:
            if keys[a] is None or keys[b] is None:
                return None
            w = (f - a) / (b - a) if b > a else 0.0
            return (1 - w) * np.array(keys[a], float) + w * np.array(keys[b], float)
    return np.array(keys[fs[-1]], float) if keys[fs[-1]] is not None else None


def build(keys, frames, radius=60, how_out=None):
    cams = sorted(keys['target']['views'])
    n = min(len(frames[c]) for c in cams)
    out = {'clip': keys['clip'], 'target': keys['target']['name'], 'fps': keys['fps'], 'cameras': {}}
    for c in cams:
        grey = [cv2.cvtColor(im, cv2.COLOR_BGR2GRAY) for im in frames[c][:n]]
        h, w = grey[0].shape
        tk = {int(k): v for k, v in keys['target']['views'][c].items()}
        hidden = set()
        for a, b in keys['target'].get('hidden', {}).get(c, []):
            hidden.update(range(a, b + 1))
        lab, how = view_labels(grey, {f: v for f, v in tk.items() if v is not None}, n, radius)
        if how_out is not None:
            how_out[c] = how
        fr = []
        for f in range(n):
            if lab[f] is None or f in hidden:
                fr.append({'frame': f, 'visible': False})
                continue
            x, y, hx, hy = lab[f]
            fr.append({'frame': f, 'visible': True, 'x': round(x, 1), 'y': round(y, 1),
                       'hx': round(hx, 1), 'hy': round(hy, 1)})
        if keys.get('others') is not None:
            for e in fr:
                e['others'] = []
            for o in keys['others']:
                ok = {int(k): v for k, v in o['views'].get(c, {}).items()}
                if not ok:
                    continue
                for f in range(n):
                    v = interp_span(ok, f)
                    if v is None:
                        continue
                    x, y, hx, hy = (float(t) for t in v)
                    fr[f]['others'].append({'x': round(x, 1), 'y': round(y, 1),
                                            'hx': round(hx, 1), 'hy': round(hy, 1)})
        out['cameras'][c] = {'width': w, 'height': h, 'frames': fr}
    return out


def load_frames(args, cams):
    frames = {c: read_frames(args, c) for c in cams}
    for c in cams:
        if not frames[c]:
            sys.exit('%s: no frames for %s' % (args.videos or args.frames_dir, c))
    return frames


def check_keys(keys, frames, radius=60):
    errs, size = [], []
    for c in sorted(keys['target']['views']):
        n = min(len(v) for v in frames.values())
        grey = [cv2.cvtColor(im, cv2.COLOR_BGR2GRAY) for im in frames[c][:n]]
        tk = {int(k): v for k, v in keys['target']['views'][c].items() if v is not None}
        fs = sorted(tk)
        ce = []
        for f in fs[1:-1]:
            lab, _ = view_labels(grey, {k: v for k, v in tk.items() if k != f}, n, radius)
            e = float(np.hypot(lab[f][0] - tk[f][0], lab[f][1] - tk[f][1]))
            ce.append(e)
            size.extend([abs(lab[f][2] / tk[f][2] - 1), abs(lab[f][3] / tk[f][3] - 1)])
            print('%s frame %3d: %.1f px (reading %s, rebuilt %.1f %.1f)' % (c, f, e, tk[f][:2], lab[f][0], lab[f][1]))
        print('%s: %d keys, median %.1f px, max %.1f px' % (c, len(ce), np.median(ce), max(ce)))
        errs.extend(ce)
    e = np.array(errs)
    print('all: %d readings, median %.1f px, p90 %.1f px, max %.1f px; half axes median %.0f %%, max %.0f %%' % (
        len(e), np.median(e), np.percentile(e, 90), e.max(), 100 * np.median(size), 100 * max(size)))


def check_calib(keys, labels, calib):
    sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
    from caliscope_calib import load_caliscope, project, triangulate
    cams = load_caliscope(calib)
    res = {c: [] for c in cams}
    for c in cams:
        tk = {int(k): v for k, v in keys['target']['views'][c].items() if v is not None}
        for f in sorted(tk):
            obs = {o: labels['cameras'][o]['frames'][f] for o in cams if o != c}
            obs = {o: (e['x'], e['y']) for o, e in obs.items() if e['visible']}
            if len(obs) < 2:
                continue
            uv, _ = project(cams[c], triangulate(cams, obs))
            res[c].append((uv[0][0] - tk[f][0], uv[0][1] - tk[f][1], tk[f][2]))
    for c, r in res.items():
        r = np.array(r)
        d = np.hypot(r[:, 0], r[:, 1])
        print('%s: head from the other views lands %.0f px off (median; max %.0f; mean dx %+.0f dy %+.0f), '
              'head half width %.0f px' % (c, np.median(d), d.max(), r[:, 0].mean(), r[:, 1].mean(), np.median(r[:, 2])))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('--videos', help='folder of cam_N.mp4')
    ap.add_argument('--keys', required=True, help='hand key-frame readings (JSON)')
    ap.add_argument('--out', help='label file to write')
    ap.add_argument('--frames-dir', help='folder of extracted frames cam_N/NNN.png (optional)')
    ap.add_argument('--check-keys', action='store_true', help='leave-one-key-out check')
    ap.add_argument('--labels', help='labels to check against the calibration (--check-calib)')
    ap.add_argument('--check-calib', metavar='TOML', help='caliscope camera_array.toml')
    args = ap.parse_args()
    keys = json.load(open(args.keys))
    if args.check_calib:
        if not args.labels:
            ap.error('--check-calib needs --labels')
        check_calib(keys, json.load(open(args.labels)), args.check_calib)
        return
    if not args.videos and not args.frames_dir:
        ap.error('give --videos or --frames-dir')
    if not args.out and not args.check_keys:
        ap.error('give --out or --check-keys')
    frames = load_frames(args, sorted(keys['target']['views']))
    if args.check_keys:
        check_keys(keys, frames)
        return
    how = {}
    out = build(keys, frames, how_out=how)
    with open(args.out, 'w') as fh:
        json.dump(out, fh, indent=None, separators=(',', ':'))
        fh.write('\n')
    for c, h in how.items():
        print('%s: %d key, %d tracked, %d interpolated' % (c, h.count('key'), h.count('track'), h.count('interp')))
    print('wrote', args.out)


if __name__ == '__main__':
    main()
