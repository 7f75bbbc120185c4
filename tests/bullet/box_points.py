#!/usr/bin/env python3
"""Writes tests/bullet/box_points.txt: a seeded sample of the paper's parameter box for the
twin-vs-native agreement test (test_bullet box_sample). Run from the repository root:
    python3 tests/bullet/box_points.py > tests/bullet/box_points.txt
(optional arguments: seed and number of points, for other samples; test_bullet box_sample
reads one through UL_BULLET_BOX_POINTS=FILE)
L 0.05-1 m, M 0.1-12 kg, k 0.5-8 N m/rad, omega pi/2-8 pi rad/s and anisotropy 2-42.8
log-uniform; b 0-1 N m s/rad and amplitude 10-40 deg uniform; environments in turn dry,
viscous, hybrid. The normal coefficient is 3 (mu_n, c_n N s/m^2), the tangential one 3 /
anisotropy (the base cases' 3 and 0.07 at anisotropy 42.8)."""
import math

import sys
SEED = int(sys.argv[1]) if len(sys.argv) > 1 else 20261216
N = int(sys.argv[2]) if len(sys.argv) > 2 else 24


def splitmix64(state):
    state = (state + 0x9E3779B97F4A7C15) & 0xFFFFFFFFFFFFFFFF
    z = state
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & 0xFFFFFFFFFFFFFFFF
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & 0xFFFFFFFFFFFFFFFF
    return state, (z ^ (z >> 31)) / 2.0**64


def main():
    s = SEED
    print("# box sample for test_bullet box_sample: written by tests/bullet/box_points.py (seed %d)" % SEED)
    print("# name env L[m] M[kg] k[N m/rad] b[N m s/rad] amplitude[rad] omega[rad/s] tangential normal")
    envs = ["dry", "viscous", "hybrid"]
    for i in range(N):
        u = []
        for _ in range(7):
            s, x = splitmix64(s)
            u.append(x)
        L = 0.05 * (1.0 / 0.05) ** u[0]
        M = 0.1 * (12 / 0.1) ** u[1]
        k = 0.5 * (8 / 0.5) ** u[2]
        b = u[3]
        a = math.radians(10 + 30 * u[4])
        w = (math.pi / 2) * 16 ** u[5]
        an = 2 * (42.8 / 2) ** u[6]
        print("box%02d %s %.4g %.4g %.4g %.4g %.4g %.4g %.4g %.4g" % (i, envs[i % 3], L, M, k, b, a, w, 3 / an, 3))


main()
