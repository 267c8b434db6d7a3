"""caliscope camera_array.toml reader (mprib/caliscope), in the same form as p2s_calib.py.

caliscope stores per camera [cameras.N]: size [w, h], matrix (3x3), distortions (OpenCV
k1 k2 p1 p2 k3), rotation (3x3) and translation (m), world to camera (x_cam = R X + t, as
its CameraData.transformation), and rotation_count (quarter turns for display only; the
calibration is in the video's own pixels). Cameras are named cam_N, as caliscope's videos.
project() and triangulate() are p2s_calib's.
"""
import tomllib

import numpy as np

from p2s_calib import normalised, project, triangulate  # noqa: F401  (re-exported)


def load_caliscope(path):
    with open(path, 'rb') as fh:
        root = tomllib.load(fh)
    cams = {}
    for key, c in root['cameras'].items():
        if c.get('ignore'):
            continue
        R = np.array(c['rotation'], float)
        t = np.array(c['translation'], float)
        cams['cam_%d' % c.get('cam_id', int(key))] = {
            'K': np.array(c['matrix'], float), 'dist': np.array(c['distortions'], float),
            'R': R, 't': t, 'C': -R.T @ t, 'size': tuple(c['size']),
            'rotation_count': c.get('rotation_count', 0)}
    return cams
