#!/usr/bin/env python3
"""Which side of Pose2Sim's 1080-wide cam01/cam02 videos (single-person demo) is cropped against
the 1088-wide calibration: registers frame 0 of a 1080-wide video on frame 0 of the 1088-wide
video of the same fixed camera in the multi-person demo (ORB features on the static upper half,
RANSAC affine). The shift is where a point of the 1080-wide frame lies in the 1088-wide one,
minus where it lies in the 1080-wide one: ~0 px means the right 8 columns are missing (coordinates
unchanged), +4 px a centred crop, +8 px the left 8 columns.

usage: crop_side.py SINGLE_DEMO_DIR MULTI_DEMO_DIR
"""
import os
import sys

import cv2
import numpy as np


def frame0(path):
    cap = cv2.VideoCapture(path)
    ok, im = cap.read()
    if not ok:
        sys.exit('cannot read ' + path)
    return cv2.cvtColor(im, cv2.COLOR_BGR2GRAY)


def main():
    if len(sys.argv) != 3 or sys.argv[1] in ('-h', '--help'):
        print(__doc__)
        sys.exit(0 if len(sys.argv) == 2 else 2)
    for cam in ('cam01', 'cam02'):
        a = frame0(os.path.join(sys.argv[1], 'videos', cam + '.mp4'))
        b = frame0(os.path.join(sys.argv[2], 'videos', cam + '.mp4'))
        orb = cv2.ORB_create(5000)
        ka, da = orb.detectAndCompute(a, None)
        kb, db = orb.detectAndCompute(b, None)
        m = cv2.BFMatcher(cv2.NORM_HAMMING, crossCheck=True).match(da, db)
        pa = np.float32([ka[x.queryIdx].pt for x in m])
        pb = np.float32([kb[x.trainIdx].pt for x in m])
        sel = pa[:, 1] < a.shape[0] / 2
        A, inl = cv2.estimateAffine2D(pa[sel], pb[sel], ransacReprojThreshold=2)
        cx, cy = a.shape[1] / 2, a.shape[0] / 4
        shift = A @ np.array([cx, cy, 1]) - np.array([cx, cy])
        print('%s: %dx%d vs %dx%d, %d inliers, scale %.4f, shift at the upper centre (%.1f, %.1f) px'
              % (cam, a.shape[1], a.shape[0], b.shape[1], b.shape[0], int(inl.sum()), np.sqrt(abs(np.linalg.det(A[:, :2]))),
                 shift[0], shift[1]))


if __name__ == '__main__':
    main()
