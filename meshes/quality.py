"""Per-cell shape measures of a (deformed) mesh, vectorised over cells.

**Quality** (the design notes' rezoning criterion J_min/J_max < α), :func:`jacobian_ratio`:

- Q1 quadrilaterals and hexahedra, and curved (P2) or Q2 cells: the ratio of the smallest to
  the largest determinant of the isoparametric map's Jacobian, ``det J(ξ) = det ∂x/∂ξ``, over
  the cell's corners and the points of the degree-``degree`` Gauss rule (the solver's
  quadrature, degree 2 by default). It is 1 for a parallelogram (parallelepiped) or an
  undistorted straight-sided cell, falls as the cell distorts, and is ≤ 0 once a corner or a
  quadrature point has folded over (the cell is tangled). On a Q1 quadrilateral det J is affine
  in (ξ, η) (the ξη terms cancel), so the corners already hold its extremes; on a hexahedron it
  is quadratic in each ξ_i, and the quadrature points can lower the ratio.
- straight-sided (P1) simplices, where J is constant and that ratio would always be 1: the
  *scaled Jacobian* (Knupp 2000, as in Sandia's Verdict library) — the smallest over the
  corners of ``det[e₁ … e_d] / (|e₁| ⋯ |e_d|)``, e_i the edges leaving the corner in positive
  order, times 2/√3 for triangles and √2 for tetrahedra, so that the equilateral triangle and
  the regular tetrahedron give 1. It is the sine of the smallest corner angle (triangles, scaled),
  falls to 0 as the cell degenerates, and is negative for an inverted cell.

Characteristic lengths for the explicit step (the length a dilatational wave must cross):
quadrilateral A / (longest diagonal), triangle 2A / (longest edge) (its smallest altitude).

References: P. M. Knupp, "Achieving finite element mesh quality via optimization of the
Jacobian matrix norm and associated quantities", IJNME 48 (2000) 1165–1185; C. J. Stimpson et
al., "The Verdict geometric quality library", Sandia report SAND2007-1751.
"""

from __future__ import annotations

from functools import lru_cache

import basix
import numpy as np

# (nodes per cell, geometric dimension) → (basix cell, Lagrange degree of the geometry)
_CELLS = {(3, 2): ("triangle", 1), (6, 2): ("triangle", 2), (4, 2): ("quadrilateral", 1),
          (9, 2): ("quadrilateral", 2), (4, 3): ("tetrahedron", 1), (10, 3): ("tetrahedron", 2),
          (8, 3): ("hexahedron", 1), (27, 3): ("hexahedron", 2)}
# vertex orders with the orientation of (0, 1, 2[, 3]) starting at each corner
_SIMPLEX_CORNERS = {3: [(0, 1, 2), (1, 2, 0), (2, 0, 1)],
                    4: [(0, 1, 2, 3), (1, 0, 3, 2), (2, 3, 0, 1), (3, 2, 1, 0)]}
_SIMPLEX_SCALE = {3: 2.0 / np.sqrt(3.0), 4: np.sqrt(2.0)}


def _cross(a, b):
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def quad_corner_jacobians(X: np.ndarray) -> np.ndarray:
    """det J at the 4 corners of Q1 cells with dolfinx's tensor-product vertex order
    (v0 = (0,0), v1 = (1,0), v2 = (0,1), v3 = (1,1)).

    Args:
        X: vertex coordinates, shape (cells, 4, 2).

    Returns:
        shape (cells, 4).
    """
    v0, v1, v2, v3 = X[:, 0], X[:, 1], X[:, 2], X[:, 3]
    return np.stack([_cross(v1 - v0, v2 - v0), _cross(v1 - v0, v3 - v1),
                     _cross(v3 - v2, v2 - v0), _cross(v3 - v2, v3 - v1)], axis=1)


@lru_cache(maxsize=None)
def _shape_derivatives(cell: str, degree: int, qdeg: int) -> np.ndarray:
    """∂N_a/∂ξ_j of the degree-``degree`` Lagrange geometry at the reference corners followed
    by the degree-``qdeg`` Gauss points, shape (points, nodes, tdim)."""
    ct = basix.CellType[cell]
    element = basix.create_element(basix.ElementFamily.P, ct, degree,
                                   basix.LagrangeVariant.gll_warped)
    points = np.vstack([basix.geometry(ct), basix.make_quadrature(ct, qdeg)[0]])
    tab = element.tabulate(1, points)[1:, :, :, 0]  # (tdim, points, nodes)
    return np.ascontiguousarray(tab.transpose(1, 2, 0))


def _det(J) -> np.ndarray:
    """Determinant of a 2×2 or 3×3 matrix given as nested lists of equally shaped arrays
    J[i][j] (or an array (d, d, ...)), in closed form."""
    if len(J) == 2:
        return J[0][0] * J[1][1] - J[0][1] * J[1][0]
    return (J[0][0] * (J[1][1] * J[2][2] - J[1][2] * J[2][1])
            - J[0][1] * (J[1][0] * J[2][2] - J[1][2] * J[2][0])
            + J[0][2] * (J[1][0] * J[2][1] - J[1][1] * J[2][0]))


def jacobian_determinants(X: np.ndarray, cell: str, degree: int = 1,
                          qdeg: int = 2) -> np.ndarray:
    """det J at the corners and the Gauss points of each cell.

    Args:
        X: geometry node coordinates in dolfinx (basix) order, shape (cells, nodes, gdim),
            gdim equal to the cell's dimension.
        cell: basix cell name ("triangle", "quadrilateral", "tetrahedron", "hexahedron").
        degree: Lagrange degree of the geometry (1 straight-sided, 2 curved).
        qdeg: degree of the Gauss rule whose points are added to the corners.

    Returns:
        shape (cells, corners + quadrature points), the corners first in reference order.
    """
    dN = _shape_derivatives(cell, degree, qdeg)  # (points, nodes, tdim)
    d = X.shape[2]
    # J_ij = ∂x_i/∂ξ_j = Σ_a x_ai ∂N_a/∂ξ_j, one (cells, points) array per component
    J = [[X[:, :, i] @ dN[:, :, j].T for j in range(d)] for i in range(d)]
    return _det(J)


def scaled_jacobian(X: np.ndarray) -> np.ndarray:
    """Scaled Jacobian of straight-sided triangles (X (cells, 3, 2)) or tetrahedra
    (X (cells, 4, 3)): min over corners of det[edges]/Π|edges|, normalised to 1 on the
    equilateral triangle (× 2/√3) and the regular tetrahedron (× √2); shape (cells,)."""
    n = X.shape[1]
    out = np.full(len(X), np.inf)
    for order in _SIMPLEX_CORNERS[n]:
        E = X[:, order[1:]] - X[:, order[:1]]  # (cells, d, d): rows are the corner's edges
        det = _det(E.transpose(1, 2, 0))
        out = np.minimum(out, det / np.prod(np.linalg.norm(E, axis=2), axis=1))
    return _SIMPLEX_SCALE[n] * out


def jacobian_ratio(X: np.ndarray, qdeg: int = 2) -> np.ndarray:
    """The quality J_min/J_max per cell, shape (cells,) (see the module docstring).

    The cell type follows from X's shape (cells, nodes, gdim): 3 or 4 nodes in 2D are P1
    triangles or Q1 quadrilaterals, 4 or 8 in 3D P1 tetrahedra or Q1 hexahedra; 6 and 9 (2D),
    10 and 27 (3D) are the degree-2 (curved) cells. Straight-sided simplices get the scaled
    Jacobian; the other cells det J over corners and degree-``qdeg`` Gauss points, and −1
    where the largest of these is not positive.
    """
    try:
        cell, degree = _CELLS[X.shape[1:]]
    except KeyError:
        raise ValueError(f"no Jacobian ratio for cells of {X.shape[1]} nodes in "
                         f"{X.shape[2]}D") from None
    if degree == 1 and cell in ("triangle", "tetrahedron"):
        return scaled_jacobian(X)
    J = jacobian_determinants(X, cell, degree, qdeg)
    jmax = J.max(axis=1)
    return np.where(jmax > 0, J.min(axis=1) / np.where(jmax > 0, jmax, 1.0), -1.0)


def area_2d(X: np.ndarray) -> np.ndarray:
    """Signed area of triangles or Q1 quadrilaterals, shape (cells,)."""
    if X.shape[1] == 3:
        return 0.5 * _cross(X[:, 1] - X[:, 0], X[:, 2] - X[:, 0])
    v0, v1, v2, v3 = X[:, 0], X[:, 1], X[:, 2], X[:, 3]
    return 0.5 * (_cross(v1 - v0, v3 - v0) + _cross(v3 - v0, v2 - v0))


def characteristic_length_2d(X: np.ndarray) -> np.ndarray:
    """Wave-crossing length per cell: A/longest diagonal (quads), smallest altitude
    (triangles); shape (cells,)."""
    A = np.abs(area_2d(X))
    if X.shape[1] == 3:
        edges = np.stack([np.linalg.norm(X[:, i] - X[:, (i + 1) % 3], axis=1)
                          for i in range(3)], axis=1)
        return 2.0 * A / edges.max(axis=1)
    diag = np.maximum(np.linalg.norm(X[:, 3] - X[:, 0], axis=1),
                      np.linalg.norm(X[:, 2] - X[:, 1], axis=1))
    return A / diag


# dolfinx's hexahedron: vertex k = (i, j, l) with k = i + 2 j + 4 l (tensor-product order)


def hex_corner_jacobians(X: np.ndarray) -> np.ndarray:
    """det J at the 8 corners of Q1 hexahedra, shape (cells, 8); X shape (cells, 8, 3)."""
    out = np.empty(X.shape[:2])
    for k in range(8):  # the edges from corner k along x, y and z
        ex = X[:, (1 | (k & 6))] - X[:, (k & 6)]
        ey = X[:, (k & 5) | 2] - X[:, k & 5]
        ez = X[:, (k & 3) | 4] - X[:, k & 3]
        out[:, k] = np.einsum("ci,ci->c", ex, np.cross(ey, ez))
    return out


def characteristic_length_hex(X: np.ndarray) -> np.ndarray:
    """Wave-crossing length of Q1 hexahedra: the smallest over the 8 corners of
    J_k / √(|e₂×e₃|² + |e₃×e₁|² + |e₁×e₂|²), e_a the corner's edges and J_k = e₁·(e₂×e₃) —
    the 3D form of A/(longest diagonal) for quadrilaterals; for a box of sides h_i it is
    1/√(Σ 1/h_i²), the bound of Flanagan & Belytschko (1981), and a thin or skewed corner
    lowers it."""
    out = np.full(len(X), np.inf)
    for k in range(8):  # the edges from corner k along x, y and z
        ex = X[:, (1 | (k & 6))] - X[:, (k & 6)]
        ey = X[:, (k & 5) | 2] - X[:, k & 5]
        ez = X[:, (k & 3) | 4] - X[:, k & 3]
        a, b, c = np.cross(ey, ez), np.cross(ez, ex), np.cross(ex, ey)
        J = np.einsum("ci,ci->c", ex, a)
        area2 = (a * a).sum(axis=1) + (b * b).sum(axis=1) + (c * c).sum(axis=1)
        out = np.minimum(out, np.abs(J) / np.sqrt(area2))
    return out


def volume_3d(X: np.ndarray) -> np.ndarray:
    """Signed volume of P1 tetrahedra (X (cells, 4, 3)) or Q1 hexahedra (X (cells, 8, 3),
    tensor order; the trilinear volume ∫ det J dξ by the 2×2×2 Gauss rule, exact for it);
    shape (cells,)."""
    if X.shape[1] == 4:
        E = X[:, 1:] - X[:, :1]
        return _det(E.transpose(1, 2, 0)) / 6.0
    _, w = basix.make_quadrature(basix.CellType.hexahedron, 2)
    return jacobian_determinants(X, "hexahedron", 1, 2)[:, 8:] @ w


def cell_measure(X: np.ndarray) -> np.ndarray:
    """|area| (2D) or |volume| (3D) of straight P1 or Q1 cells, shape (cells,)."""
    return np.abs(area_2d(X) if X.shape[2] == 2 else volume_3d(X))


def characteristic_length_tet(X: np.ndarray) -> np.ndarray:
    """Wave-crossing length of P1 tetrahedra: the smallest altitude, 3V / (largest face
    area); shape (cells,)."""
    V = np.abs(volume_3d(X))
    faces = [(1, 2, 3), (0, 2, 3), (0, 1, 3), (0, 1, 2)]
    area = np.stack([0.5 * np.linalg.norm(np.cross(X[:, b] - X[:, a], X[:, c] - X[:, a]),
                                          axis=1) for a, b, c in faces], axis=1)
    return 3.0 * V / area.max(axis=1)


def characteristic_length(X: np.ndarray) -> np.ndarray:
    """The explicit step's wave-crossing length of P1/Q1 cells of any dimension (dispatch on
    X's shape (cells, vertices, gdim)); shape (cells,)."""
    if X.shape[2] == 2:
        return characteristic_length_2d(X)
    return characteristic_length_tet(X) if X.shape[1] == 4 else characteristic_length_hex(X)


#: measure of the regular simplex of unit edge: the equilateral triangle √3/4, the regular
#: tetrahedron 1/(6√2); the unit square and cube have measure 1
_REGULAR_MEASURE = {(3, 2): np.sqrt(3.0) / 4.0, (4, 3): 1.0 / (6.0 * np.sqrt(2.0))}


def equivalent_size(measure, vertices: int, gdim: int):
    """The edge length of the regular cell (square, cube, equilateral triangle, regular
    tetrahedron) of the given area or volume: what a mesh generator's element size means for
    cells of ``vertices`` vertices in ``gdim`` dimensions. (∛V alone would call a regular
    tetrahedron half as large as its edges.)"""
    return (np.asarray(measure) / _REGULAR_MEASURE.get((vertices, gdim), 1.0)) ** (1.0 / gdim)
