"""Pose2Sim Calib.qca.txt reader, projection and triangulation (OpenCV convention).

Conversion as in shared SOURCE.md / Pose2Sim's calib_qca_fun: fx = focalLengthU/64,
cx = centerPointU/64 - fov_video.left, raw radialDistortion1/2 and tangentalDistortion1/2
as OpenCV k1 k2 p1 p2, R = diag(1,-1,-1) M, t = -R C with C in metres.
"""
import xml.etree.ElementTree as ET

import cv2
import numpy as np


def load_qca(path):
    cams = {}
    root = ET.parse(path).getroot()
    for c in root.iter('camera'):
        fov = c.find('fov_video').attrib
        tr = c.find('transform').attrib
        it = c.find('intrinsic').attrib
        left, top = float(fov['left']), float(fov['top'])
        w = int(float(fov['right']) - left + 1)
        h = int(float(fov['bottom']) - top + 1)
        K = np.array([[float(it['focalLengthU']) / 64, 0, float(it['centerPointU']) / 64 - left],
                      [0, float(it['focalLengthV']) / 64, float(it['centerPointV']) / 64 - top],
                      [0, 0, 1]])
        dist = np.array([float(it['radialDistortion1']), float(it['radialDistortion2']),
                         float(it['tangentalDistortion1']), float(it['tangentalDistortion2'])])
        M = np.array([[float(tr['r%d%d' % (i, j)]) for j in (1, 2, 3)] for i in (1, 2, 3)])
        R = np.diag([1.0, -1.0, -1.0]) @ M
        C = np.array([float(tr['x']), float(tr['y']), float(tr['z'])]) / 1000.0
        cams[c.attrib['serial']] = {'K': K, 'dist': dist, 'R': R, 't': -R @ C, 'C': C,
                                    'size': (w, h)}
    return cams


def project(cam, X):
    """World points (N,3) -> pixels (N,2) and depth (N,)."""
    X = np.atleast_2d(np.asarray(X, float))
    rvec, _ = cv2.Rodrigues(cam['R'])
    uv, _ = cv2.projectPoints(X, rvec, cam['t'], cam['K'], cam['dist'])
    depth = (X @ cam['R'].T + cam['t'])[:, 2]
    return uv.reshape(-1, 2), depth


def normalised(cam, uv):
    """Pixels (N,2) -> undistorted normalised image coordinates (N,2)."""
    uv = np.asarray(uv, float).reshape(-1, 1, 2)
    return cv2.undistortPoints(uv, cam['K'], cam['dist']).reshape(-1, 2)


def triangulate(cams, obs, weights=None):
    """Linear least-squares triangulation. obs: {camname: (u, v)} (>= 2 views)."""
    rows = []
    for name, uv in obs.items():
        c = cams[name]
        x, y = normalised(c, [uv])[0]
        P = np.hstack([c['R'], c['t'].reshape(3, 1)])
        wgt = 1.0 if weights is None else weights.get(name, 1.0)
        rows.append(wgt * (x * P[2] - P[0]))
        rows.append(wgt * (y * P[2] - P[1]))
    A = np.array(rows)
    _, _, vt = np.linalg.svd(A)
    X = vt[-1]
    return X[:3] / X[3]
