#!/usr/bin/env python3
"""The 4-moment reconstruction of moment_shadow_maps_4(_interp) in double, apart from the shader (docs/peers.md,
"What was checked"): test_peers' dense slab (ten leaves 10 cm apart, transparency 0.3) with the depth range fitted
to the slab or wider, the moment bias 0 or 3e-5, and the overestimation 0 (lower bound) or 0.25.
Run: python3 ctest/bench/peers/moments_model.py (no packages needed)."""
import math


def det3(m):
    return (m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]))


def solve3(m, rhs):
    d = det3(m)
    return [det3([[rhs[r] if k == col else m[r][k] for k in range(3)] for r in range(3)]) / d for col in range(3)]


def transmittance(depths, tau, zf, bias, overestimation):
    """T at depth zf behind atoms of optical depth tau at `depths`, and the bounds (L, L + w0) of the fraction."""
    b0 = tau * len(depths)
    b = [sum(tau * z ** k for z in depths) / b0 for k in range(1, 5)]
    b = [(1 - bias) * v + bias * 0.5 for v in b]
    c = solve3([[1, b[0], b[1]], [b[0], b[1], b[2]], [b[1], b[2], b[3]]], [1, zf, zf * zf])
    r = math.sqrt(max(c[1] ** 2 - 4 * c[2] * c[0], 0.0))
    z2, z3 = sorted([(-c[1] - r) / (2 * c[2]), (-c[1] + r) / (2 * c[2])])
    # The atoms' weights reproduce (1, b1, b2) on the support {zf, z2, z3}.
    w = solve3([[1, 1, 1], [zf, z2, z3], [zf * zf, z2 * z2, z3 * z3]], [1, b[0], b[1]])
    lower = (w[1] if z2 < zf else 0.0) + (w[2] if z3 < zf else 0.0)
    g = min(max(lower + overestimation * w[0], 0.0), 1.0)
    return math.exp(-b0 * g), lower, lower + w[0]


def main():
    alpha = 0.3
    tau = -math.log(alpha)
    heights = [2.5 - 0.1 * k for k in range(10)]  # nearest to the light first (test_peers' "dense slab")
    for margin in (0.0, 2.0):  # metres of empty depth range on either side of the slab
        top, span = heights[0] + margin, heights[0] - heights[-1] + 2 * margin
        depth = lambda y: (top - y) / span
        for y in (2.7, 2.25, 2.05, 1.75):
            exact = alpha ** sum(h > y for h in heights)
            cells = []
            for bias in (0.0, 3e-5):
                for beta in (0.0, 0.25):
                    t, lo, hi = transmittance([depth(h) for h in heights], tau, depth(y), bias, beta)
                    cells.append(f"bias={bias:g} beta={beta:g} T={t:.4f}")
            print(f"depth_range={span:.1f}m y={y} exact={exact:.5f} L_bias3e-5={lo:.3f} U_bias3e-5={hi:.3f} " + " ".join(cells))


if __name__ == "__main__":
    main()
