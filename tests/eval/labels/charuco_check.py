#!/usr/bin/env python3
"""Does a caliscope calibration fit its own extrinsic videos? Detects the ChArUco board in
every frame of every camera, triangulates each corner seen by >= 2 cameras in the same frame
and prints the reprojection error per camera (median, p90, max, px), leave-one-camera-out:
the corner is triangulated from the other cameras only, then projected into this one.

usage: charuco_check.py --videos DIR --calib camera_array.toml --charuco charuco.toml
(needs python3-opencv with aruco, python3-numpy; a local tool, not a project dependency)
"""
import argparse
import os
import sys
import tomllib

import cv2
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from caliscope_calib import load_caliscope, project, triangulate  # noqa: E402


def board(path):
    with open(path, 'rb') as fh:
        b = tomllib.load(fh)
    square = b['square_size_override_cm'] / 100.0
    d = cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, b['dictionary']))
    return cv2.aruco.CharucoBoard_create(b['columns'], b['rows'], square,
                                         square * b['aruco_scale'], d), d, b.get('inverted', False)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('--videos', required=True)
    ap.add_argument('--calib', required=True)
    ap.add_argument('--charuco', required=True)
    a = ap.parse_args()
    cams = load_caliscope(a.calib)
    brd, dic, inverted = board(a.charuco)
    corners = {}  # (cam, frame) -> {id: (u, v)}
    for c in cams:
        cap = cv2.VideoCapture(os.path.join(a.videos, c + '.mp4'))
        f = 0
        while True:
            ok, im = cap.read()
            if not ok:
                break
            g = cv2.cvtColor(im, cv2.COLOR_BGR2GRAY)
            if inverted:
                g = cv2.bitwise_not(g)
            mc, mi, _ = cv2.aruco.detectMarkers(g, dic)
            if mi is not None and len(mi) > 0:
                n, cc, ci = cv2.aruco.interpolateCornersCharuco(mc, mi, g, brd)
                if n and n > 0:
                    corners[(c, f)] = {int(i): p for i, p in zip(ci.reshape(-1), cc.reshape(-1, 2))}
            f += 1
    frames = sorted({f for _, f in corners})
    err = {c: [] for c in cams}
    for f in frames:
        seen = {c: corners[(c, f)] for c in cams if (c, f) in corners}
        ids = {i for d in seen.values() for i in d}
        for i in ids:
            obs = {c: d[i] for c, d in seen.items() if i in d}
            if len(obs) < 3:
                continue
            for c in obs:
                rest = {k: v for k, v in obs.items() if k != c}
                X = triangulate(cams, rest)
                uv, _ = project(cams[c], X)
                err[c].append(float(np.linalg.norm(uv[0] - obs[c])))
    for c in cams:
        e = np.array(err[c])
        nf = len([1 for (cc, _) in corners if cc == c])
        if len(e):
            print('%s: board in %d frames, %d corners seen by >= 2 other cameras: reprojection median %.1f px, '
                  'p90 %.1f, max %.1f' % (c, nf, len(e), np.median(e), np.percentile(e, 90), e.max()))
        else:
            print('%s: board in %d frames, no corner seen by >= 2 other cameras' % (c, nf))


if __name__ == '__main__':
    main()
