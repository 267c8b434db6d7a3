#!/usr/bin/env python3
"""Leave-one-key-out check of a label build: each inner hand key frame is removed in turn, the
labels are rebuilt without it, and the rebuilt label at that frame is compared with the hand
reading. This measures how far the interpolation between keys can be from the image (the gap
is twice the real one, so it over-estimates the error of the final labels).

usage: check_keys.py --clip DIR --keys KEYS.json [--frames-dir FRAMES]
"""
import argparse
import copy
import json
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from make_labels import build, load_clip  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('--clip', required=True, help='Pose2Sim demo folder (videos/, calibration/)')
    ap.add_argument('--keys', required=True, help='hand key-frame readings (JSON)')
    ap.add_argument('--frames-dir', help='folder of extracted frames camNN/NNN.png (optional)')
    args = ap.parse_args()
    keys = json.load(open(args.keys))
    cams, frames = load_clip(args)
    people = [('target', None)] + [('others', i) for i in range(len(keys.get('others', [])))]
    for who, i in people:
        views = keys['target']['views'] if who == 'target' else keys['others'][i]['views']
        kf = sorted({int(f) for d in views.values() for f in d})
        errs, size = [], []
        for f in kf[1:-1]:
            k2 = copy.deepcopy(keys)
            v2 = k2['target']['views'] if who == 'target' else k2['others'][i]['views']
            for d in v2.values():
                d.pop(str(f), None)
            out = build(k2, cams, frames)
            for c, d in views.items():
                if str(f) not in d:
                    continue
                e = out['cameras'][c]['frames'][f]
                lab = e if who == 'target' else (e['others'][0] if e.get('others') else None)
                if lab is None or (who == 'target' and not e['visible']):
                    continue
                x, y, hx, hy = d[str(f)]
                errs.append(np.hypot(lab['x'] - x, lab['y'] - y))
                size.append(max(abs(lab['hx'] - hx) / hx, abs(lab['hy'] - hy) / hy))
        errs = np.array(errs)
        name = 'target' if who == 'target' else 'other %d' % i
        print('%s: %d held-out readings, centre error median %.1f px, p90 %.1f px, max %.1f px; '
              'size error median %.0f %%, max %.0f %%' % (name, len(errs), np.median(errs), np.percentile(errs, 90),
                                                          errs.max(), 100 * np.median(size), 100 * max(size)))


if __name__ == '__main__':
    main()
