"""Vortex-ring lattice of a lifting surface from beam nodes and rigid sections (Eqs. 33-34).

Each surface has M+1 chordwise points on each of its N+1 spanwise lines, and every
spanwise line sits at a beam node (the beam discretisation coincides with the spanwise
aerodynamic grid, Sec. IV.A). Geometric panel corners are

    X_a = R_a[node] + C^{aB}(Psi[node]) xi_a        (Eq. 33, xi_B = xi_a, reference Psi = 0)

Vortex rings are the panels shifted a quarter panel aft (ring leading edge at the panel
quarter-chord, last ring a quarter panel behind the trailing edge); collocation points
lie at the panel three-quarter chord, mid-span. Grids are (M+1, N+1, 3).
"""
from dataclasses import dataclass
from functools import cached_property

import numba as nb
import numpy as np

from sharpfmu.common import crv_kernels as crv
from sharpfmu.common.rotations import crv_to_rotation, quat_to_rotation
from sharpfmu.uvlm.params import Surface


def chord_distribution(M, spacing="uniform"):
    """M+1 chordwise stations in [0, 1]: 'uniform' or 'cosine' (full cosine)."""
    s = np.linspace(0.0, 1.0, M + 1)
    if spacing == "uniform":
        return s
    if spacing == "cosine":
        return 0.5 * (1.0 - np.cos(np.pi * s))
    raise ValueError(f"spacing must be 'uniform' or 'cosine', got {spacing!r}")


def span_stations(span, N, spacing="uniform"):
    """N+1 spanwise stations from -span/2 to span/2 (uniform or cosine)."""
    return span * (chord_distribution(N, spacing) - 0.5)


def hinge_stations(s, x_hinge):
    """Chordwise stations s (M+1,) from 0 to 1 with the interior station nearest to x_hinge moved onto
    it and the others between stretched linearly: (stations, hinge index). A flap's hinge line is a
    lattice line, so every panel stays rigid and planar under a deflection (as in SHARPy)."""
    M = s.size - 1
    if M < 2:
        raise ValueError(f"a flap needs M >= 2 chordwise panels, got M = {M}")
    if not 0.0 < x_hinge < 1.0:
        raise ValueError(f"the hinge must lie inside the chord (0 < x/c < 1), got {x_hinge}")
    h = int(np.clip(np.argmin(np.abs(s - x_hinge)), 1, M - 1))
    out = np.where(s <= s[h], s * (x_hinge / s[h]), x_hinge + (s - s[h]) * ((1.0 - x_hinge) / (1.0 - s[h])))
    out[h] = x_hinge
    return out, h


def rectangular_surface(name, node_indices, chord, M, spacing="uniform", elastic_axis=0.25,
                        camber=None, control_index=-1, flap_chord_fraction=0.0, twist=None,
                        all_moving_hinge=None):
    """Surface with straight sections along +x_a: xi from -elastic_axis*chord to the TE.

    camber : callable z/c(x/c) or None; twist : (N+1,) rad nose-up about y_a or None.
    flap_chord_fraction : the aft fraction of chord that a control deflection rotates; a
    chordwise lattice line is put at the hinge (hinge_stations).
    all_moving_hinge : x/c of the hinge of an all-moving surface (the whole section rotates;
    instead of a flap).
    """
    node_indices = np.asarray(node_indices)
    chord = np.broadcast_to(np.asarray(chord, dtype=float), node_indices.shape)
    s, hinge = chord_distribution(M, spacing), M
    if flap_chord_fraction > 0:
        s, hinge = hinge_stations(s, 1.0 - flap_chord_fraction)
    z = np.zeros_like(s) if camber is None else np.asarray([camber(v) for v in s])
    xi = np.zeros((node_indices.size, M + 1, 3))
    xi[..., 0] = (s[None, :] - elastic_axis) * chord[:, None]
    xi[..., 2] = z[None, :] * chord[:, None]
    if twist is not None:
        C = crv_to_rotation(np.outer(np.asarray(twist), [0.0, 1.0, 0.0]))
        xi = np.einsum("nij,nmj->nmi", C, xi)
    if all_moving_hinge is not None:
        return Surface(name=name, node_indices=node_indices, xi_a=xi, control_index=control_index,
                       control_kind="all_moving", hinge_fraction=float(all_moving_hinge))
    return Surface(name=name, node_indices=node_indices, xi_a=xi, control_index=control_index,
                   hinge_index=hinge)


def _ring_map(M):
    """(M+1, M+1) matrix taking chordwise panel points to ring points (quarter-panel shift)."""
    P = np.zeros((M + 1, M + 1))
    for m in range(M):
        P[m, m], P[m, m + 1] = 0.75, 0.25
    P[M, M], P[M, M - 1] = 1.25, -0.25
    return P


def ring_corners(X):
    """Vortex-ring corners (M+1, N+1, ...) of a corner grid X (M+1, N+1, ...): the quarter-panel shift
    (of positions, or of any field linear in them such as corner velocities)."""
    return np.einsum("mk,kn...->mn...", _ring_map(X.shape[0] - 1), X)


def control_hinge(surface, R0_a):
    """(first, hinge, axis) of the surface's control, or None without one: the rotating points are
    xi[:, first:] (a flap's aft of its hinge lattice point, every point of an all-moving surface),
    hinge (N+1, 3) the hinge-line point of every section (a flap's hinge lattice point, the chord-line
    point at hinge_fraction of an all-moving surface) and axis (N+1, 3) the unit hinge direction
    there, the spanwise tangent of the hinge line of the reference lattice (R0_a: beam node
    reference positions), in the section frame of xi."""
    xi = surface.xi_a
    if surface.control_index < 0:
        return None
    if surface.control_kind == "all_moving":
        first, f = 0, surface.hinge_fraction
        hinge = (1.0 - f) * xi[:, 0] + f * xi[:, -1]
    elif surface.hinge_index < surface.M:
        first, hinge = surface.hinge_index + 1, xi[:, surface.hinge_index]
    else:
        return None
    axis = np.gradient(R0_a[surface.node_indices] + hinge, axis=0)
    return first, hinge, axis / np.linalg.norm(axis, axis=-1, keepdims=True)


def deflected_xi(surface, delta, R0_a):
    """xi_a (N+1, M+1, 3) with the control's points rotated by delta about the hinge line
    (control_hinge)."""
    xi = surface.xi_a
    control = control_hinge(surface, R0_a)
    if control is None or delta == 0.0:
        return xi
    first, hinge, axis = control
    C = crv_to_rotation(delta * axis)
    out = xi.astype(np.result_type(xi, C))  # complex for a complex-step delta (linear UVLM)
    out[:, first:] = hinge[:, None] + np.einsum("nij,nmj->nmi", C, xi[:, first:] - hinge[:, None])
    return out


def control_rate_velocity(surface, xi, delta_dot, R0_a):
    """Velocity (N+1, M+1, 3) of the deflected section points ``xi`` (deflected_xi) relative to their
    section when the control turns at delta_dot [rad/s]: omega_delta x (xi - xi_hinge), omega_delta =
    delta_dot e_hinge, on the rotating points (control_hinge), zero elsewhere; section frame. It adds
    to the surface velocity of Eq. 34, so it enters the non-penetration condition (Eq. 3) and the
    loads (Eqs. 7-9 and the Kutta-Joukowski form) as any lattice velocity does."""
    velocity = np.zeros(xi.shape, dtype=np.result_type(xi, delta_dot))
    control = None if delta_dot == 0.0 else control_hinge(surface, R0_a)
    if control is None:
        return velocity
    first, hinge, axis = control
    velocity[:, first:] = np.cross(delta_dot * axis[:, None], xi[:, first:] - hinge[:, None])
    return velocity


@dataclass
class SurfaceGeometry:
    """Lattice of one surface at one instant (grids (M+1, N+1, 3), panels (M, N, ...)).

    X_a, X_G    : geometric panel corners in a and G [m]
    X_dot_G     : inertial velocities of the corners, G components [m/s] (Eq. 34)
    ring_a, ring_G : vortex-ring corners in a and G
    """
    X_a: np.ndarray
    X_G: np.ndarray
    X_dot_G: np.ndarray
    ring_a: np.ndarray
    ring_G: np.ndarray

    @cached_property
    def normal_area_a(self):
        """Panel unit normals (M, N, 3) in a and areas (M, N) [m^2]."""
        return panel_normals_and_areas(self.X_a)

    @cached_property
    def normal_area_G(self):
        """Panel unit normals (M, N, 3) in G and areas (M, N) [m^2]."""
        return panel_normals_and_areas(self.X_G)

    @cached_property
    def collocation_G(self):
        """Collocation points (M, N, 3) in G."""
        return collocation_points(self.X_G)

    @cached_property
    def ring_velocity_G(self):
        """Inertial velocity of the ring corners (M+1, N+1, 3), G (the quarter-panel shift of X_dot_G)."""
        return ring_corners(self.X_dot_G)

    @cached_property
    def collocation_velocity_G(self):
        """Inertial velocity of the collocation points (M, N, 3), G."""
        return collocation_points(self.X_dot_G)


def _bilinear(X, s_chord, s_span):
    """Point at fractions (s_chord, s_span) of every panel of grid X: (M, N, ...)."""
    return ((1 - s_chord) * ((1 - s_span) * X[:-1, :-1] + s_span * X[:-1, 1:])
            + s_chord * ((1 - s_span) * X[1:, :-1] + s_span * X[1:, 1:]))


def collocation_points(X):
    """Panel three-quarter-chord mid-span points (M, N, 3) of a geometric corner grid."""
    return _bilinear(X, 0.75, 0.5)


def vector_norm(x):
    """Euclidean norm over the last axis, analytic (complex-step differentiable, as sharpfmu.common.rotations)."""
    return np.sqrt(np.sum(x * x, axis=-1))


def cross(a, b):
    """a x b over the last axis, broadcasting (np.cross costs more than the product on small stacks)."""
    a, b = np.asarray(a), np.asarray(b)
    out = np.empty(np.broadcast_shapes(a.shape, b.shape), dtype=np.result_type(a, b))
    out[..., 0] = a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1]
    out[..., 1] = a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2]
    out[..., 2] = a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]
    return out


def panel_normals_and_areas(X):
    """Unit normals (M, N, 3), along tau_chord x tau_span, and areas (M, N) of a corner grid."""
    d1 = X[1:, 1:] - X[:-1, :-1]
    d2 = X[:-1, 1:] - X[1:, :-1]
    c = cross(d1, d2)
    area2 = vector_norm(c)
    return c / np.where(np.real(area2) > 0, area2, 1.0)[..., None], 0.5 * area2


@nb.njit(cache=True)
def _corners(xi, xi_dot, Psi, R_a, R_a_dot, Psi_dot, v_a, omega_a, C_Ga, p_G, X_a, X_G, X_dot_G, ring_a, ring_G):
    """Eqs. 33-34 at every corner of one surface, in place: X_a = R_a + C^{aB} xi,
    X_dot_a = C^{aB} (V_B + Omega_B x xi + xi_dot) with the section velocities V_B, Omega_B of Eq. 14
    (crv_kernels.section_velocities), their G
    components, and the ring corners (the quarter-panel shift of ``ring_corners``). xi (N+1, M+1, 3)
    and its rate in the section xi_dot (control_rate_velocity), the nodal states of the surface's
    nodes (N+1, 3), outputs (M+1, N+1, 3); real or complex (the linear UVLM's complex step)."""
    M = xi.shape[1] - 1
    w_a = (omega_a[0], omega_a[1], omega_a[2])
    for j in range(xi.shape[0]):
        psi, r = (Psi[j, 0], Psi[j, 1], Psi[j, 2]), (R_a[j, 0], R_a[j, 1], R_a[j, 2])
        co = crv.coefficients(psi)
        V_B, Omega_B, _, _ = crv.section_velocities(co, psi, r, (R_a_dot[j, 0], R_a_dot[j, 1], R_a_dot[j, 2]),
                                                    (Psi_dot[j, 0], Psi_dot[j, 1], Psi_dot[j, 2]),
                                                    (v_a[0], v_a[1], v_a[2]), w_a)
        for m in range(M + 1):
            x = (xi[j, m, 0], xi[j, m, 1], xi[j, m, 2])
            X = crv.add(r, crv.rot(co, psi, x))
            X_dot = crv.rot(co, psi, crv.add(V_B, crv.add(crv.cross(Omega_B, x),
                                                          (xi_dot[j, m, 0], xi_dot[j, m, 1], xi_dot[j, m, 2]))))
            for i in range(3):
                X_a[m, j, i] = X[i]
                X_G[m, j, i] = p_G[i] + C_Ga[i, 0] * X[0] + C_Ga[i, 1] * X[1] + C_Ga[i, 2] * X[2]
                X_dot_G[m, j, i] = C_Ga[i, 0] * X_dot[0] + C_Ga[i, 1] * X_dot[1] + C_Ga[i, 2] * X_dot[2]
    for m in range(M + 1):
        lo, hi, a, b = (m, m + 1, 0.75, 0.25) if m < M else (M, M - 1, 1.25, -0.25)
        for j in range(xi.shape[0]):
            for i in range(3):
                ring_a[m, j, i] = a * X_a[lo, j, i] + b * X_a[hi, j, i]
                ring_G[m, j, i] = a * X_G[lo, j, i] + b * X_G[hi, j, i]


def surface_geometry(surface, inputs, R0_a, xi=None, C_Ga=None):
    """SurfaceGeometry from validated UVLMInputs (Eqs. 33-34 with the velocities of Eq. 14, plus a turning
    control's control_rate_velocity); R0_a reference nodes; xi the surface's section points (default
    ``deflected_xi`` at the inputs' deflection); C_Ga the rotation of the inputs' quat if known.
    Complex inputs give a complex lattice (complex step)."""
    nodes = surface.node_indices
    control = surface.control_index
    delta, delta_dot = (inputs.delta[control], inputs.delta_dot[control]) if control >= 0 else (0.0, 0.0)
    if xi is None:
        xi = deflected_xi(surface, delta, R0_a)
    fields = (xi, control_rate_velocity(surface, xi, delta_dot, R0_a), inputs.Psi[nodes], inputs.R_a[nodes],
              inputs.R_a_dot[nodes], inputs.Psi_dot[nodes], inputs.v_a, inputs.omega_a,
              quat_to_rotation(inputs.quat) if C_Ga is None else C_Ga, inputs.p_G)
    dtype = np.result_type(*fields, float)
    out = [np.empty((xi.shape[1], xi.shape[0], 3), dtype) for _ in range(5)]
    _corners(*(np.ascontiguousarray(f, dtype=dtype) for f in fields), *out)
    return SurfaceGeometry(*out)


def check_geometry(surface, geometry, rel_tol=1e-10):
    """ValueError if the deformed lattice has a panel of (near) zero area, a panel that is not
    a convex quadrilateral (its diagonals do not cross: bow-tie or dart) or a fold (a panel
    normal more than 90 deg from a chordwise or spanwise neighbour's): a lattice crossing itself."""
    X = np.ascontiguousarray(geometry.X_a, dtype=float)
    scale = np.max(np.abs(X - X.mean(axis=(0, 1)))) ** 2
    bad = np.zeros((3, X.shape[0] - 1, X.shape[1] - 1), dtype=np.bool_)
    _defects(X, rel_tol * max(scale, 1e-300), bad)
    if not bad.any():
        return
    for what, flagged in zip(("zero area", "a non-convex or self-crossing shape",
                              "a fold (normal reversed against a neighbour)"), bad):
        _refuse(surface, what, flagged)


@nb.njit(cache=True)
def _defects(X, min_area, bad):
    """bad[0, m, j]: area <= min_area; bad[1]: a corner turn (e_k x e_k+1) . n <= 0 along the corners
    (m, j), (m+1, j), (m+1, j+1), (m, j+1) (counter-clockwise about the normal n of
    ``panel_normals_and_areas``); bad[2]: n . n of the next chordwise or spanwise panel <= 0."""
    M, N = X.shape[0] - 1, X.shape[1] - 1
    n = np.zeros((M, N, 3))
    e = np.empty((4, 3))
    for m in range(M):
        for j in range(N):
            for i in range(3):
                e[0, i] = X[m + 1, j, i] - X[m, j, i]
                e[1, i] = X[m + 1, j + 1, i] - X[m + 1, j, i]
                e[2, i] = X[m, j + 1, i] - X[m + 1, j + 1, i]
                e[3, i] = X[m, j, i] - X[m, j + 1, i]
            # the diagonals' cross product (e0 + e1) x (e1 + e2): twice the area along n
            a0, a1, a2 = e[0, 0] + e[1, 0], e[0, 1] + e[1, 1], e[0, 2] + e[1, 2]
            b0, b1, b2 = e[1, 0] + e[2, 0], e[1, 1] + e[2, 1], e[1, 2] + e[2, 2]
            c0, c1, c2 = a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0
            area2 = np.sqrt(c0 * c0 + c1 * c1 + c2 * c2)
            bad[0, m, j] = 0.5 * area2 <= min_area
            if area2 > 0:
                n[m, j, 0], n[m, j, 1], n[m, j, 2] = c0 / area2, c1 / area2, c2 / area2
            for k in range(4):
                p0, p1, p2 = e[k, 0], e[k, 1], e[k, 2]
                q0, q1, q2 = e[(k + 1) % 4, 0], e[(k + 1) % 4, 1], e[(k + 1) % 4, 2]
                turn = ((p1 * q2 - p2 * q1) * n[m, j, 0] + (p2 * q0 - p0 * q2) * n[m, j, 1]
                        + (p0 * q1 - p1 * q0) * n[m, j, 2])
                bad[1, m, j] |= turn <= 0.0
    for m in range(M):
        for j in range(N):
            chordwise = spanwise = 1.0
            if m < M - 1:
                chordwise = n[m + 1, j, 0] * n[m, j, 0] + n[m + 1, j, 1] * n[m, j, 1] + n[m + 1, j, 2] * n[m, j, 2]
            if j < N - 1:
                spanwise = n[m, j + 1, 0] * n[m, j, 0] + n[m, j + 1, 1] * n[m, j, 1] + n[m, j + 1, 2] * n[m, j, 2]
            bad[2, m, j] = chordwise <= 0.0 or spanwise <= 0.0


def _refuse(surface, what, bad):
    """ValueError listing the first (chordwise, spanwise) panels flagged in ``bad``."""
    where = np.argwhere(bad)
    if where.size:
        raise ValueError(f"surface {surface.name!r}: panel(s) with {what} at (chordwise, spanwise) "
                         f"{where[:5].tolist()}; the lattice crosses itself or degenerates")


def interpolate_geometry(g0, g1, epsilon):
    """Geometry at n + epsilon between two instants (corners interpolated linearly)."""
    if epsilon == 1.0:
        return g1
    lerp = lambda a, b: (1 - epsilon) * a + epsilon * b  # noqa: E731
    return SurfaceGeometry(*(lerp(getattr(g0, f), getattr(g1, f))
                             for f in ("X_a", "X_G", "X_dot_G", "ring_a", "ring_G")))
