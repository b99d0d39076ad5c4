#!/usr/bin/env python3
"""Writes perturbed copies of a GraspNet grasp array (N x 17 .npy) for evaluator cross-checks.

  python3 tools/graspnet_grasp_variants.py IN.npy OUT_PREFIX [--seed N]

writes OUT_PREFIX_{good,shifted,rotated,random,colliding}.npy: the input; translations moved
by N(0, 5 mm); rotations turned 15 degrees about a random axis; random rotations, widths
(2-10 cm) and depths (1-4 cm) at translations within 2 cm of the input's; and depths 3 cm
deeper (fingers pushed into the objects). Scores are kept (random: uniform).
"""
import argparse

import numpy as np


def rotation(axis, angle):
    axis = axis / np.linalg.norm(axis)
    K = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * K @ K


def random_rotation(rng):
    q = rng.normal(size=4)
    q /= np.linalg.norm(q)
    w, x, y, z = q
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument('input')
    ap.add_argument('prefix')
    ap.add_argument('--seed', type=int, default=0)
    a = ap.parse_args()
    rng = np.random.default_rng(a.seed)
    g = np.load(a.input).astype(np.float64)
    out = {'good': g.copy()}
    s = g.copy()
    s[:, 13:16] += rng.normal(scale=0.005, size=(len(g), 3))
    out['shifted'] = s
    r = g.copy()
    for i in range(len(g)):
        R = g[i, 4:13].reshape(3, 3) @ rotation(rng.normal(size=3), np.radians(15))
        r[i, 4:13] = R.reshape(-1)
    out['rotated'] = r
    x = g.copy()
    for i in range(len(g)):
        x[i, 0] = rng.uniform()
        x[i, 1] = rng.uniform(0.02, 0.1)
        x[i, 3] = rng.uniform(0.01, 0.04)
        x[i, 4:13] = random_rotation(rng).reshape(-1)
        x[i, 13:16] += rng.uniform(-0.02, 0.02, size=3)
    out['random'] = x
    c = g.copy()
    c[:, 3] += 0.03
    out['colliding'] = c
    for name, arr in out.items():
        np.save(f'{a.prefix}_{name}.npy', arr.astype(np.float32))


if __name__ == '__main__':
    main()
