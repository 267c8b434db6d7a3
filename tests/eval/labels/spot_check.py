#!/usr/bin/env python3
"""Compare label files with independent visual readings (spot_readings.json).

usage: spot_check.py [--readings spot_readings.json] LABELS.json...
Prints the centre distance (px) per reading and its median / max per clip and person.
"""
import argparse
import json
import os

import numpy as np


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('--readings', default=os.path.join(os.path.dirname(os.path.abspath(__file__)), 'spot_readings.json'),
                    help='visual readings (default: spot_readings.json beside this script)')
    ap.add_argument('labels', nargs='+', help='label files to check')
    args = ap.parse_args()
    labels = {}
    for p in args.labels:
        d = json.load(open(p))
        labels[d['clip']] = d
    groups = {}
    for clip, who, cam, f, x, y in json.load(open(args.readings))['readings']:
        if clip not in labels:
            continue
        e = labels[clip]['cameras'][cam]['frames'][f]
        h = e if who == 'target' else (e.get('others') or [None])[0]
        if h is None or (who == 'target' and not e['visible']):
            print('%s %s %s f%d: no label' % (clip, who, cam, f))
            continue
        d = float(np.hypot(h['x'] - x, h['y'] - y))
        print('%s %s %s f%d: %.1f px (%.2f of hx)' % (clip, who, cam, f, d, d / h['hx']))
        groups.setdefault((clip, who), []).append(d)
    alld = []
    for (clip, who), v in groups.items():
        alld += v
        print('%s %s: %d readings, median %.1f px, max %.1f px' % (clip, who, len(v), np.median(v), max(v)))
    if alld:
        print('all: %d readings, median %.1f px, mean %.1f px, max %.1f px' % (len(alld), np.median(alld), np.mean(alld), max(alld)))


if __name__ == '__main__':
    main()
