"""Remeshing a deformed 3D body with tetrahedra (meshes/remesh3d.py).

The body: a hexahedral quarter cylinder (R, L) deformed by r → r(1 + a(1 − Z/L)²),
z → Z(1 − b) (a flared cylinder: radius R(1 + a) at z = 0, R at the top end), which keeps the
symmetry planes x = 0, y = 0 and the flat ends. Its new mesh must enclose the old volume up to
the chord error of the new boundary (the new boundary triangles are chords across the old
faceted boundary: the gap is at most ℓ²κ/8 for an edge ℓ across a surface of curvature κ),
keep each named side's area the same way, keep the symmetry planes exactly flat, lie on the
old boundary, follow the size field, reach the quality asked for, and not depend on the
partition.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from mpi4py import MPI

from alesph.meshes import box, quarter_cylinder
from alesph.meshes.quality import jacobian_ratio, volume_3d
from alesph.meshes.remesh import RemeshError
from alesph.meshes.remesh3d import gather_surface, patches, remesh_3d
from tests.conftest import on_two_ranks

R, L, A, B = 1.0, 2.0, 0.2, 0.1  # radius, length, barrel bulge, axial shortening
CELLS = [6, 8]
LZ = L * (1 - B)  # the deformed length
H0 = 0.25  # target size in the upper part
Z_FINE = 0.5 * LZ  # cells below ask for H0 / 2
MIN_Q = 0.3


def _barrel(comm=MPI.COMM_WORLD):
    md = quarter_cylinder(R, L, CELLS, comm=comm)
    x = md.mesh.geometry.x
    f = 1.0 + A * (1.0 - x[:, 2] / L) ** 2
    x[:, 0] *= f
    x[:, 1] *= f
    x[:, 2] *= 1.0 - B
    return md


def _cells(mesh) -> np.ndarray:
    """Vertex coordinates of this rank's owned cells."""
    n = mesh.topology.index_map(3).size_local
    return mesh.geometry.x[mesh.geometry.dofmap[:n]]


def _all_cells(mesh) -> np.ndarray:
    """Vertex coordinates of every cell of the mesh, on every rank (the checks are global)."""
    return np.concatenate(mesh.comm.allgather(_cells(mesh)))


def _size(X: np.ndarray) -> np.ndarray:
    """H0, and H0/2 for the cells whose centroid lies below Z_FINE."""
    return np.where(X.mean(axis=1)[:, 2] < Z_FINE, 0.5 * H0, H0)


def _remesh(comm=MPI.COMM_WORLD):
    md = _barrel(comm)
    return md, remesh_3d(md, _size(_cells(md.mesh)), min_quality=MIN_Q)


@pytest.fixture(scope="module")
def remeshed():
    return _remesh()


def _facets(md) -> tuple[np.ndarray, np.ndarray]:
    """Vertex coordinates (f, k, 3) of the exterior facets and their tags (0: untagged), of
    all ranks."""
    from dolfinx.mesh import entities_to_geometry, exterior_facet_indices

    mesh = md.mesh
    mesh.topology.create_connectivity(2, 3)
    facets = exterior_facet_indices(mesh.topology)
    imap = mesh.topology.index_map(2)
    tag = np.zeros(imap.size_local + imap.num_ghosts, dtype=np.int32)
    tag[md.facet_tags.indices] = md.facet_tags.values
    facets = facets[facets < imap.size_local]  # each facet once
    X = mesh.geometry.x[entities_to_geometry(mesh, 2, facets)]
    return (np.concatenate(mesh.comm.allgather(X)),
            np.concatenate(mesh.comm.allgather(tag[facets])))


def _triangles(F: np.ndarray) -> np.ndarray:
    """Triangles (t, 3, 3) covering facets F: triangles as they are, each quadrilateral
    (tensor order, cycle 0-1-3-2) split along both diagonals."""
    if F.shape[1] == 3:
        return F
    return np.concatenate([F[:, [0, 1, 3]], F[:, [0, 3, 2]], F[:, [1, 3, 2]], F[:, [1, 2, 0]]])


def _area(T: np.ndarray) -> float:
    return 0.5 * float(np.linalg.norm(np.cross(T[:, 1] - T[:, 0], T[:, 2] - T[:, 0]),
                                      axis=1).sum())


def _on_triangles(P: np.ndarray, T: np.ndarray, tol: float) -> np.ndarray:
    """Whether each point lies within ``tol`` of one of the triangles (its projection onto the
    triangle's plane inside the triangle, barycentric coordinates ≥ −1e-9)."""
    a, e1, e2 = T[:, 0], T[:, 1] - T[:, 0], T[:, 2] - T[:, 0]
    n = np.cross(e1, e2)
    n /= np.linalg.norm(n, axis=1)[:, None]
    M = np.stack([e1, e2, n], axis=2)  # columns: p − a = s e1 + t e2 + d n
    inv = np.linalg.inv(M)
    found = np.zeros(len(P), bool)
    for chunk in np.array_split(np.arange(len(P)), max(1, len(P) // 200)):
        sol = np.einsum("tij,ptj->pti", inv, P[chunk, None] - a[None])
        s, t, d = sol[..., 0], sol[..., 1], sol[..., 2]
        inside = (s >= -1e-9) & (t >= -1e-9) & (s + t <= 1 + 1e-9) & (np.abs(d) < tol)
        found[chunk] = inside.any(axis=1)
    return found


def _edges(X: np.ndarray) -> np.ndarray:
    """Edge lengths (cells, 6) of tetrahedra."""
    pairs = [(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)]
    return np.stack([np.linalg.norm(X[:, i] - X[:, j], axis=1) for i, j in pairs], axis=1)


def test_new_cells_are_sound_tetrahedra(remeshed):
    """Every new cell is a positively oriented tetrahedron with scaled Jacobian ≥ the
    min_quality asked for, and the result reports that worst value."""
    _, res = remeshed
    X = _all_cells(res.mesh_data.mesh)
    assert X.shape[1:] == (4, 3)
    q = jacobian_ratio(X)
    assert q.min() >= MIN_Q and math.isclose(q.min(), res.min_quality, rel_tol=1e-12)
    assert volume_3d(X).min() > 0 and res.cells == len(X)


def test_volume_is_kept_to_the_chord_error(remeshed):
    """The new boundary's triangles are chords across the old faceted boundary: the volumes
    differ by at most A_lat ℓ²κ/8 (ℓ the longest new boundary edge, κ ≤ 1/R the largest
    curvature of the lateral side — the hoop 1/r ≤ 1/R; the profile's 2aR/L_z² ≈ 0.12 is
    smaller —, A_lat its area; the flat sides add no error)."""
    old, res = remeshed
    V_old = np.abs(volume_3d(_all_cells(old.mesh))).sum()
    assert math.isclose(res.area_old, V_old, rel_tol=1e-12)
    V_new = volume_3d(_all_cells(res.mesh_data.mesh)).sum()
    assert math.isclose(res.area_new, V_new, rel_tol=1e-12)
    F, tags = _facets(res.mesh_data)
    ell = np.linalg.norm(F - np.roll(F, 1, axis=1), axis=2).max()
    F_old, t_old = _facets(old)
    A_lat = 0.5 * _area(_triangles(F_old[t_old == 0]))  # both diagonals: half
    bound = A_lat * ell**2 / (8 * R)
    assert abs(V_old - V_new) <= bound, (V_old - V_new, bound)
    print(f"volume {V_old:.6f} -> {V_new:.6f}: {V_new / V_old - 1:.2e} (bound "
          f"{-bound / V_old:.2e}); boundary deviation {res.boundary_deviation:.3g}")


def test_named_sides_keep_their_area_and_the_symmetry_planes_stay_exact(remeshed):
    """Each named side is kept (same name and tag value); its area changes by at most the
    chord error of its curved rim (rim length × ℓ²κ/8: the ends' rims are arcs of radius
    R(1 + a) and R, the symmetry planes' rim the profile r(z), of curvature ≤ 2aR/L_z²); the
    flat sides' new nodes lie exactly (1e-14 relative) on their planes x = 0, y = 0, z = 0,
    z = L_z."""
    old, res = remeshed
    new = res.mesh_data
    assert new.boundaries == old.boundaries
    assert set(new.boundaries) == {"xmin", "ymin", "zmin", "zmax"}
    F_old, t_old = _facets(old)
    F_new, t_new = _facets(new)
    ell = np.linalg.norm(F_new - np.roll(F_new, 1, axis=1), axis=2).max()
    kappa_profile = 2 * A * R / LZ**2
    rims = {"xmin": (LZ * 1.01, kappa_profile), "ymin": (LZ * 1.01, kappa_profile),
            "zmin": (0.5 * math.pi * R * (1 + A), 1 / (R * (1 + A))),
            "zmax": (0.5 * math.pi * R, 1 / R)}
    plane = {"xmin": (0, 0.0), "ymin": (1, 0.0), "zmin": (2, 0.0), "zmax": (2, LZ)}
    for name, tag in new.boundaries.items():
        a_old = 0.5 * _area(_triangles(F_old[t_old == tag]))  # both diagonals: half
        a_new = _area(F_new[t_new == tag])
        length, kappa = rims[name]
        assert abs(a_old - a_new) <= length * ell**2 * kappa / 8 + 1e-14 * a_old, name
        axis, value = plane[name]
        coord = F_new[t_new == tag][:, :, axis]
        assert np.abs(coord - value).max() <= 1e-14 * R, name


def test_new_boundary_nodes_lie_on_the_old_boundary(remeshed):
    """Every vertex of the new boundary lies on the old boundary surface (its facets, split
    along either diagonal) within 1e-6 of the cell size (to round-off, in fact)."""
    old, res = remeshed
    F_old, _ = _facets(old)
    F_new, _ = _facets(res.mesh_data)
    P = np.unique(F_new.reshape(-1, 3), axis=0)
    assert _on_triangles(P, _triangles(F_old), 1e-6 * 0.5 * H0).all()


def test_new_cells_follow_the_size_field(remeshed):
    """The lower part, asked for H0/2, gets edges half as long as the upper part's (ratio
    within 15 %); the upper part's mean edge length is H0 within 25 % (gmsh aims at edges of
    the target length). The bands leave out the transition across the old cells around
    Z_FINE."""
    _, res = remeshed
    X = _all_cells(res.mesh_data.mesh)
    z = X.mean(axis=1)[:, 2]
    e = _edges(X).mean(axis=1)
    fine, coarse = e[z < 0.8 * Z_FINE].mean(), e[z > 1.4 * Z_FINE].mean()
    print(f"mean edge: fine {fine:.4f} coarse {coarse:.4f} ratio {fine / coarse:.3f}")
    assert abs(fine / coarse - 0.5) < 0.15 * 0.5
    assert abs(coarse / H0 - 1) < 0.25


def test_a_tetrahedral_mesh_remeshes_too(remeshed):
    """The new (tetrahedral) mesh remeshed again, uniformly at H0: sound cells, the same named
    sides, exact symmetry planes, the volume kept to its chord error."""
    _, first = remeshed
    md = first.mesh_data
    X = _cells(md.mesh)
    again = remesh_3d(md, np.full(len(X), H0), min_quality=MIN_Q)
    Y = _all_cells(again.mesh_data.mesh)
    assert jacobian_ratio(Y).min() >= MIN_Q and volume_3d(Y).min() > 0
    assert again.mesh_data.boundaries == md.boundaries
    F, tags = _facets(again.mesh_data)
    assert np.abs(F[tags == md.boundaries["xmin"]][:, :, 0]).max() <= 1e-14 * R
    ell = np.linalg.norm(F - np.roll(F, 1, axis=1), axis=2).max()
    A_lat = _area(_facets(md)[0][_facets(md)[1] == 0])
    assert abs(first.area_new - again.area_new) <= A_lat * ell**2 / (8 * R)
    assert math.isclose(again.area_old, first.area_new, rel_tol=1e-12)


def test_unreachable_quality_is_a_remesh_error():
    md = _barrel()
    with pytest.raises(RemeshError, match="scaled Jacobian"):
        remesh_3d(md, np.full(len(_cells(md.mesh)), H0), min_quality=0.95)


def test_sides_without_names_split_at_kinks_and_into_discs():
    """A box with every facet untagged: the 90° edges cut its boundary into the 6 faces; with
    no kink angle the closed surface (not a disc) is bisected until every patch is a
    topological disc (Euler characteristic V − E + F = 1)."""
    md = box([1.0, 2.0, 3.0], [2, 3, 4], cell="quadrilateral")
    from dolfinx.mesh import meshtags

    untagged = meshtags(md.mesh, 2, md.facet_tags.indices, np.zeros_like(md.facet_tags.values))
    surface = gather_surface(md.mesh, untagged)  # on rank 0
    if surface is None:
        return
    assert patches(surface, math.radians(35.0)).max() + 1 == 6
    p = patches(surface, math.pi)
    assert p.max() + 1 >= 2
    for k in range(p.max() + 1):
        tri = surface.tri[p == k]
        edges = np.unique(np.sort(tri[:, [[0, 1], [1, 2], [2, 0]]].reshape(-1, 2), axis=1),
                          axis=0)
        assert len(np.unique(tri)) - len(edges) + len(tri) == 1


# -- two ranks --------------------------------------------------------------------------------


def fingerprint() -> dict:
    """Rank-independent figures of the remeshed barrel: cell count, worst quality, volume and
    the sorted coordinates of the new mesh's nodes."""
    _, res = _remesh()
    mesh = res.mesh_data.mesh
    n = mesh.geometry.index_map().size_local
    x = np.concatenate(MPI.COMM_WORLD.allgather(mesh.geometry.x[:n]))
    x = x[np.lexsort((x[:, 2], x[:, 1], x[:, 0]))]
    return {"cells": res.cells, "q": res.min_quality, "V": res.area_new, "x": x.tolist()}


@pytest.mark.mpi
@pytest.mark.skipif(MPI.COMM_WORLD.size > 1, reason="starts its own 2-rank job")
def test_two_ranks_give_the_same_mesh():
    two, one = on_two_ranks("tests.meshes.test_remesh3d", "fingerprint"), fingerprint()
    assert two["cells"] == one["cells"] > 0
    assert two["q"] == one["q"] and two["V"] == one["V"]
    assert np.array_equal(np.array(two["x"]), np.array(one["x"]))
