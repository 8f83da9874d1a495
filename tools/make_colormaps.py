#!/usr/bin/env python3
"""make_colormaps.py: prints the colour-map tables of dvr.h (dvr__cmap_knots, dvr__cmaps).

Sources (the published definitions):
- viridis, magma, inferno, plasma: the 256-entry tables of Stefan van der Walt and Nathaniel Smith
  (2015), published with matplotlib (CC0), read here from matplotlib._cm_listed; cividis: the
  256-entry table of Nuñez, Anderton and Renslow (2018, PLoS ONE 13(7): e0199239), same module.
- cool to warm: Kenneth Moreland, "Diverging Color Maps for Scientific Visualization" (ISVC 2009):
  the end points RGB (0.230, 0.299, 0.754) and (0.706, 0.016, 0.150) interpolated in his Msh space
  (CIELAB in polar form) through a white point of M = 88; computed below and checked against the
  33 values the paper tabulates (matplotlib's "coolwarm").

Each map, sampled finely and linearly interpolated (as a 256-entry table is used), is reduced to
the fewest knots (greedily, left to right) that linear interpolation takes back to within half an
8-bit step in every channel. Needs numpy and matplotlib; run it only to change the tables.
"""
import math
import numpy as np

TOL = 0.5 / 255


def srgb_to_linear(c):
    return np.where(c > 0.04045, ((c + 0.055) / 1.055) ** 2.4, c / 12.92)


def linear_to_srgb(c):
    c = np.clip(c, 0, 1)
    return np.where(c > 0.0031308, 1.055 * c ** (1 / 2.4) - 0.055, 12.92 * c)


M_XYZ = np.array([[0.4124, 0.3576, 0.1805], [0.2126, 0.7152, 0.0722], [0.0193, 0.1192, 0.9505]])
WHITE = np.array([0.95047, 1.0, 1.08883])


def rgb_to_msh(rgb):
    xyz = M_XYZ @ srgb_to_linear(np.asarray(rgb, float))
    f = lambda t: t ** (1 / 3) if t > 0.008856 else 7.787 * t + 16 / 116
    fx, fy, fz = (f(v) for v in xyz / WHITE)
    L, a, b = 116 * fy - 16, 500 * (fx - fy), 200 * (fy - fz)
    M = math.sqrt(L * L + a * a + b * b)
    return np.array([M, math.acos(L / M), math.atan2(b, a)])


def msh_to_rgb(msh):
    M, s, h = msh
    L, a, b = M * math.cos(s), M * math.sin(s) * math.cos(h), M * math.sin(s) * math.sin(h)
    fy = (L + 16) / 116
    finv = lambda t: t ** 3 if t > 0.206893 else (t - 16 / 116) / 7.787
    xyz = WHITE * np.array([finv(fy + a / 500), finv(fy), finv(fy - b / 200)])
    return linear_to_srgb(np.linalg.solve(M_XYZ, xyz))


def adjust_hue(msh, m_unsat):
    M, s, h = msh
    if M >= m_unsat - 0.1:
        return h
    spin = s * math.sqrt(m_unsat * m_unsat - M * M) / (M * math.sin(s))
    return h + spin if h > -math.pi / 3 else h - spin


def moreland(rgb1, rgb2, t):
    m1, m2 = rgb_to_msh(rgb1), rgb_to_msh(rgb2)
    if m1[1] > 0.05 and m2[1] > 0.05 and abs(m1[2] - m2[2]) > math.pi / 3:
        mid = max(m1[0], m2[0], 88.0)
        if t < 0.5:
            m2, t = np.array([mid, 0.0, 0.0]), 2 * t
        else:
            m1, t = np.array([mid, 0.0, 0.0]), 2 * t - 1
    if m1[1] < 0.05 and m2[1] > 0.05:
        m1 = np.array([m1[0], m1[1], adjust_hue(m2, m1[0])])
    elif m2[1] < 0.05 and m1[1] > 0.05:
        m2 = np.array([m2[0], m2[1], adjust_hue(m1, m2[0])])
    return msh_to_rgb((1 - t) * m1 + t * m2)


def knots(table):
    """The fewest knots, left to right, within TOL of the table's linear interpolation."""
    n = len(table)
    out, i = [0], 0
    while i < n - 1:
        j = i + 1
        while j + 1 < n:
            k = j + 1
            w = (np.arange(i + 1, k) - i)[:, None] / (k - i)
            if np.abs(table[i] * (1 - w) + table[k] * w - table[i + 1:k]).max() > TOL:
                break
            j = k
        out.append(j)
        i = j
    return [(i / (n - 1), table[i]) for i in out]


def main():
    import matplotlib._cm as cm
    import matplotlib._cm_listed as listed
    maps = [(name, np.array(getattr(listed, "_%s_data" % name)))
            for name in ("viridis", "magma", "inferno", "plasma", "cividis")]
    lo, hi = (0.230, 0.299, 0.754), (0.706, 0.016, 0.150)
    cw = np.array([moreland(lo, hi, t) for t in np.linspace(0, 1, 257)])
    ref = np.array([[p[1] for p in cm._coolwarm_data[c]] for c in ("red", "green", "blue")]).T
    err = np.abs(cw[::8] - ref).max()
    assert err < 2e-3, "the Msh interpolation does not reproduce Moreland's table: %g" % err
    maps.append(("cool-to-warm", cw))
    print("static const unsigned short dvr__cmap_knots[][4] = {    /* t, r, g, b in 1/10000 */")
    index, first = [], 0
    for name, table in maps:
        ks = knots(table)
        print("    /* %s */" % name)
        cells = ["{ %d, %d, %d, %d }" % tuple(int(round(10000 * v)) for v in (t, c[0], c[1], c[2]))
                 for t, c in ks]
        for i in range(0, len(cells), 3):
            print("    " + ", ".join(cells[i:i + 3]) + ",")
        index.append('{ "%s", %d, %d }' % (name, first, len(ks)))
        first += len(ks)
    print("};")
    print("static const struct { const char *name; int first, count; } dvr__cmaps[] = {")
    for i in range(0, len(index), 3):
        print("    " + ", ".join(index[i:i + 3]) + ("," if i + 3 < len(index) else ""))
    print("};")

if __name__ == "__main__":
    main()
