"""Tetrahedral node relocation and closest points on triangles (meshes/relocate3d.py)."""

from __future__ import annotations

import numpy as np

from alesph.meshes.quality import scaled_jacobian
from alesph.meshes.relocate3d import TriangleSet, relocate_tets, tet_quality


def test_tet_quality_is_the_scaled_jacobian():
    """Random tetrahedra, about half of them inverted: the same values as quality.py's."""
    X = np.random.default_rng(0).normal(size=(2000, 4, 3))
    assert (tet_quality(X) < 0).sum() > 500
    assert np.allclose(tet_quality(X), scaled_jacobian(X), rtol=1e-12, atol=1e-14)


def _segment_distance(p, a, b):
    t = np.clip(np.einsum("ni,ni->n", p - a, b - a) / np.einsum("ni,ni->n", b - a, b - a), 0, 1)
    return np.linalg.norm(a + t[:, None] * (b - a) - p, axis=1)


def test_closest_points_match_a_brute_force_search():
    """Against every triangle for every point: the distance to its plane where the foot lies
    inside it, else to its nearest edge; the k-d tree search must find the smallest."""
    rng = np.random.default_rng(1)
    centres = rng.uniform(0, 4, size=(300, 1, 3))
    T = centres + rng.normal(scale=0.3, size=(300, 3, 3))
    P = rng.uniform(-0.5, 4.5, size=(200, 3))
    t, bary, d = TriangleSet(T).closest(P)
    a, e1, e2 = T[:, 0], T[:, 1] - T[:, 0], T[:, 2] - T[:, 0]
    n = np.cross(e1, e2)
    n /= np.linalg.norm(n, axis=1)[:, None]
    inv = np.linalg.inv(np.stack([e1, e2, n], axis=2))
    best = np.empty(len(P))
    for i, p in enumerate(P):
        s, r, h = np.einsum("tij,tj->ti", inv, p - a).T
        inside = (s >= 0) & (r >= 0) & (s + r <= 1)
        pp = np.broadcast_to(p, (len(T), 3))
        edge = np.min([_segment_distance(pp, T[:, j], T[:, (j + 1) % 3]) for j in range(3)],
                      axis=0)
        best[i] = np.where(inside, np.abs(h), edge).min()
    assert np.allclose(d, best, rtol=1e-10, atol=1e-12)
    assert np.allclose(bary.sum(axis=1), 1) and (bary >= -1e-12).all()
    assert np.allclose(np.linalg.norm(np.einsum("nk,nki->ni", bary, T[t]) - P, axis=1), d)


def _cube_star():
    """A unit cube's 8 corners and a centre node (index 8), each face split in two triangles
    joined to the centre: 12 tetrahedra, positively oriented."""
    x = np.array([[i, j, k] for k in (0, 1) for j in (0, 1) for i in (0, 1)] + [[0.5] * 3],
                 float)
    faces = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4),
             (1, 5, 7, 3)]
    tets = []
    for a, b, c, d in faces:
        tets += [(a, b, c, 8), (a, c, d, 8)]
    tets = np.array(tets)
    X = x[tets]
    flip = tet_quality(X) < 0
    tets[flip] = tets[flip][:, [1, 0, 2, 3]]
    return x, tets


def test_relocation_recentres_a_displaced_node_and_never_lowers_the_worst_cell():
    """The centre of the star moved towards a corner: relocation brings it back to within a
    few percent of the middle (where the 12 tetrahedra are best), the corners stay; a corner
    node constrained to its face plane z = 0 slides within it only."""
    x, tets = _cube_star()
    best = tet_quality(x[tets]).min()
    x[8] = [0.8, 0.75, 0.7]
    before = tet_quality(x[tets]).min()
    free = np.zeros(9, bool)
    free[8] = True
    moved = relocate_tets(x, tets, free, target=1.0)
    after = tet_quality(moved[tets]).min()
    assert after >= before and np.array_equal(moved[:8], x[:8])
    assert np.linalg.norm(moved[8] - 0.5) < 0.03 and after > 0.97 * best
    free = np.zeros(9, bool)
    free[0] = True
    normal = np.zeros((9, 3))
    normal[0] = [0, 0, 1]
    x[8] = 0.5
    x[0] = [0.2, 0.1, 0.0]
    slid = relocate_tets(x, tets, free, normal, target=1.0)
    assert slid[0, 2] == 0.0 and tet_quality(slid[tets]).min() > tet_quality(x[tets]).min()
