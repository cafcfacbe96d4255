"""Linearised discrete-time UVLM about a steady reference (Sec. IV.C; Eqs. 2-9, 33-36, 41).

Assumptions of Sec. IV.C: the non-penetration condition is enforced on the frozen
(possibly deformed) reference lattice, whose A_b, A_w do not change; the wake is the
prescribed wake of ``UVLM.step`` (wake_rows rows shed from the reference trailing edge,
convected with the relative free stream, truncated after the last row); forces act at the
reference configuration (dead loads: they depend on circulations and velocities, not on
positions). The angle-of-attack dependence of W_b (Eq. 3) is kept: a rotation of a panel
changes its normal-wash by delta(n) . V_kin,ref.

Discrete time, constant ``dt``, perturbations about the reference (all inputs and outputs
are differences from it), with the inputs at the END of the step like ``UVLM.step``:

    x = [Gamma_b, Gamma_w, Gamma_b_dot, Gamma_b_old]      (Eq. 41; Gamma_b_old = Gamma_b^(n-1),
                                                           only with BDF2 Gamma_b_dot)
    Gamma_w^(n+1) = B_b Gamma_b^n + B_w Gamma_w^n                      (Eq. 6: shift, truncation)
    A_b Gamma_b^(n+1) = -A_w Gamma_w^(n+1) + W u^(n+1)                  (Eqs. 2-3)
    Gamma_b_dot^(n+1) = c1 Gamma_b^(n+1) + c0 Gamma_b^n + cm1 Gamma_b_old^n (solver._circulation_rate)
    Gamma_b_old^(n+1) = Gamma_b^n
    y^(n+1) = C x^(n+1) + D u^(n+1)                                     (Eqs. 7-9, 35-36)

u = [zeta_G, zeta_dot_G, u_g_G]: geometric lattice corners (surfaces concatenated, each
(M+1, N+1, 3) C-order) and their inertial velocities, G components [m, m/s], and the
gust velocity at the collocation points (n_panels, 3), G [m/s]. y = [F_a, M_a]: nodal
forces and moments about the nodes, a components, (n_nodes, 3) each, flattened [N, N m]
(the beam FMU's F_a, M_a inputs). Beam-level inputs map onto u by ``T_beam`` (Eqs. 33-34).
"""
import copy
from functools import cached_property
from dataclasses import replace

import numpy as np
import scipy.linalg
import scipy.sparse as sp
from scipy.sparse.linalg import LinearOperator

from sharpfmu.common.rotations import quat_to_rotation
from sharpfmu.common.validation import finite_array
from sharpfmu.uvlm import kernels
from sharpfmu.uvlm.lattice import collocation_points, panel_normals_and_areas, ring_corners, surface_geometry
from sharpfmu.uvlm.loads import bound_segments, kutta_joukowski_forces, panel_forces, panel_frames
from sharpfmu.uvlm.mapping import line_loads_to_nodes, panel_loads_to_nodes
from sharpfmu.uvlm.solver import _BLAS, UVLM, _circulation_rate

_H = 1e-30  # complex step
NODAL_FIELDS = ("R_a", "Psi", "R_a_dot", "Psi_dot")  # beam-level inputs per node, in this order


# -- sparse Jacobians of the library functions -----------------------------------------------
def _sparse_jacobian(f, color, rows, cols):
    """Jacobian (csr) of the linear map f from one evaluation per colour of the input columns.

    rows, cols: its structurally non-zero entries; columns of one colour share no row.
    """
    values = np.zeros(rows.size)
    for c in np.unique(color):
        y = f((color == c).astype(float))
        chosen = color[cols] == c
        values[chosen] = y[rows[chosen]]
    return sp.csr_matrix((values, (rows, cols)), shape=(y.size, color.size))


def _complex_step(f, x_ref):
    """v -> d f(x_ref + s v)/ds at s = 0 (flattened), exact to round-off for analytic f."""
    return lambda v: np.imag(f(x_ref + 1j * _H * v.reshape(x_ref.shape))).ravel() / _H


def _components(point_rows, point_cols, n_in, n_out, diagonal=False):
    """Entry pattern of a point-to-point map with n_in / n_out components per point
    (diagonal: component k feeds component k only)."""
    if diagonal:
        k_out = k_in = np.arange(n_in)
    else:
        k_out, k_in = (k.ravel() for k in np.meshgrid(np.arange(n_out), np.arange(n_in), indexing="ij"))
    return (point_rows[:, None] * n_out + k_out).ravel(), (point_cols[:, None] * n_in + k_in).ravel()


def _grid_pattern(in_shape, out_shape, offsets, n_in, n_out, diagonal=False):
    """Entry pattern of a grid stencil: input point (a, b) feeds output point (a + di, b + dj)."""
    a, b = np.indices(in_shape).reshape(2, -1)
    rows, cols = [], []
    for di, dj in offsets:
        i, j = a + di, b + dj
        ok = (i >= 0) & (i < out_shape[0]) & (j >= 0) & (j < out_shape[1])
        rows.append(i[ok] * out_shape[1] + j[ok])
        cols.append(a[ok] * in_shape[1] + b[ok])
    return _components(np.concatenate(rows), np.concatenate(cols), n_in, n_out, diagonal)


def _grid_colors(shape, period, n_comp):
    """Colour (a mod p_a, b mod p_b, component) of every input of a grid."""
    a, b = np.indices(shape).reshape(2, -1)
    point = (a % period[0]) * period[1] + b % period[1]
    return (point[:, None] * n_comp + np.arange(n_comp)).ravel()


def _grid_jacobian(f, in_shape, out_shape, offsets, period, n_in, n_out, diagonal=False):
    """Sparse Jacobian of a grid stencil map f (inputs (in_shape, n_in) flattened)."""
    rows, cols = _grid_pattern(in_shape, out_shape, offsets, n_in, n_out, diagonal)
    return _sparse_jacobian(f, _grid_colors(in_shape, period, n_in), rows, cols)


CORNERS_TO_PANELS = ((0, 0), (-1, 0), (0, -1), (-1, -1))  # a corner touches up to four panels
RING_TO_FORCES = ((0, 0), (1, 0), (0, -1), (0, 1))        # dG_i (aft ring) and dG_j (side rings), Eq. 7
RATE_TO_FORCES = ((0, 0), (1, 0))                          # 0.75 dG_ij/dt + 0.25 dG_(i-1)j/dt
LOCAL = ((0, 0),)
RING_TO_SPAN = ((0, 0), (1, 0))           # Kutta-Joukowski: spanwise segment i carries G_ij - G_(i-1)j
RING_TO_CHORD = ((0, 0), (0, 1))          # chordwise segment on line j carries G_i(j-1) - G_ij
CORNERS_TO_CHORD = ((0, 0), (-1, 0), (-2, 0))  # a chordwise midpoint spans ring rows i, i+1


# -- reference lattice quantities ------------------------------------------------------------
def _velocity_influence(P, A, B, column, n_columns, core_radius):
    """(n_P * 3, n_columns) velocity at P [m/s] per unit circulation of each column's segments, G."""
    return kernels.velocity_influence_matrix(P, A, B, column, n_columns, core_radius).reshape(-1, n_columns)


def _streamwise_segments(geometry, offsets):
    """Unit-ring segments of q* (Eq. 9): the streamwise sides of every ring and the trailing-edge
    segment of the last row, with the global ring index as column (kernels.ring_segments order)."""
    A, B, col = [], [], []
    for g, off in zip(geometry, offsets):
        a, b, ring = kernels.ring_segments(g.ring_G)
        side = np.arange(a.shape[0]) % 4
        last_row = ring >= (g.ring_G.shape[0] - 2) * (g.ring_G.shape[1] - 1)
        keep = (side == 1) | (side == 3) | ((side == 2) & last_row)
        A.append(a[keep]), B.append(b[keep]), col.append(ring[keep] + off)
    return np.concatenate(A), np.concatenate(B), np.concatenate(col)


def _bound_ring_segments(geometry, offsets):
    """Unit-ring segments of all bound rings, column = global ring index."""
    parts = [kernels.ring_segments(g.ring_G) for g in geometry]
    return (np.concatenate([a for a, _, _ in parts]), np.concatenate([b for _, b, _ in parts]),
            np.concatenate([ring + off for (_, _, ring), off in zip(parts, offsets)]))


def _wake_segments(wakes):
    """Unit-ring segments of all wake rings, column = global wake ring index (Gamma_w order)."""
    A, B, col, off = [], [], [], 0
    for w in wakes:
        a, b, ring = kernels.ring_segments(w.X_G)
        A.append(a), B.append(b), col.append(ring + off)
        off += w.Gamma_w.size
    return np.concatenate(A), np.concatenate(B), np.concatenate(col)


def _wake_shift(surfaces, rows):
    """B_b (n_w, n_b), B_w (n_w, n_w) of Eq. 6: row 0 takes the trailing-edge Gamma_b, row r the
    previous row r-1, the last row is dropped (truncation, as wake.Wake.shed)."""
    rb, cb, rw, cw = [], [], [], []
    ob = ow = 0
    for s in surfaces:
        span = np.arange(s.N)
        rb.append(ow + span), cb.append(ob + (s.M - 1) * s.N + span)
        r = np.arange(1, rows)[:, None] * s.N + span
        rw.append((ow + r).ravel()), cw.append((ow + r - s.N).ravel())
        ob += s.M * s.N
        ow += rows * s.N
    rb, cb, rw, cw = (np.concatenate(v) for v in (rb, cb, rw, cw))
    return (sp.csr_matrix((np.ones(rb.size), (rb, cb)), shape=(ow, ob)),
            sp.csr_matrix((np.ones(rw.size), (rw, cw)), shape=(ow, ow)))


def _rate_coefficients(dt, second_order):
    """(c1, c0, cm1): Gamma_b_dot^(n+1) = c1 Gamma^(n+1) + c0 Gamma^n + cm1 Gamma^(n-1), from the
    nonlinear solver's rate at constant dt."""
    return tuple(_circulation_rate(g1, g0, gm1 if second_order else None, dt, dt, second_order)
                 for g1, g0, gm1 in np.eye(3))


# -- per-surface Jacobians -------------------------------------------------------------------
def _force_jacobians(rho, args):
    """d(panel forces)/d(Gamma, Gamma_dot, Q, q*, V_kin) of loads.panel_forces at its reference
    arguments ``args`` (one surface), by complex step: (3 M N) x (M N) and (3 M N) x (3 M N)."""
    M, N = args["Gamma"].shape

    def along(name):
        def forces(value):
            return panel_forces(rho, **{**args, name: value})
        return _complex_step(forces, args[name])

    scalar = dict(in_shape=(M, N), out_shape=(M, N), n_in=1, n_out=3)
    vector = dict(in_shape=(M, N), out_shape=(M, N), offsets=LOCAL, period=(1, 1), n_in=3, n_out=3)
    return (_grid_jacobian(along("Gamma"), offsets=RING_TO_FORCES, period=(2, 3), **scalar),
            _grid_jacobian(along("Gamma_dot"), offsets=RATE_TO_FORCES, period=(2, 1), **scalar),
            *(_grid_jacobian(along(name), **vector) for name in ("Q", "q_star", "V_kin")))


def _lattice_jacobians(geometry, V_kin, n):
    """One surface: d(-V_kin . n)/d zeta (W_b's rotation term), d(n . X_dot_coll)/d zeta_dot and
    the collocation interpolation d X_dot_coll / d zeta_dot (Eqs. 2-3, lattice functions)."""
    X = geometry.X_G
    M, N = X.shape[0] - 1, X.shape[1] - 1
    grid = dict(in_shape=(M + 1, N + 1), out_shape=(M, N), offsets=CORNERS_TO_PANELS, period=(2, 2), n_in=3)
    normal_wash = _complex_step(lambda Xc: -np.sum(V_kin * panel_normals_and_areas(Xc)[0], axis=-1), X)
    return (_grid_jacobian(normal_wash, n_out=1, **grid),
            _grid_jacobian(lambda v: np.sum(n * collocation_points(v.reshape(X.shape)), axis=-1).ravel(), n_out=1,
                           **grid),
            _grid_jacobian(lambda v: collocation_points(v.reshape(X.shape)).ravel(), n_out=3, diagonal=True, **grid))


def _nodal_map(surface, x_a, R_a, C_Ga, n_nodes, lines=False):
    """(6 n_nodes) x (3 M K): forces in G at the points x_a (M, K, 3) -> [F_a, M_a] at the nodes, of
    panels (K = N, mapping.panel_loads_to_nodes) or of spanwise lines (K = N + 1, line_loads_to_nodes)."""
    M, K = x_a.shape[:2]
    nodes = np.asarray(surface.node_indices)
    i, j = np.indices((M, K)).reshape(2, -1)
    point = i * K + j
    touched = [nodes[j]] if lines else [nodes[j], nodes[j + 1]]
    rows, cols = _components(np.concatenate(touched), np.tile(point, len(touched)), 3, 3)
    rows, cols = np.concatenate([rows, rows + 3 * n_nodes]), np.concatenate([cols, cols])
    color = ((i * 2 + j % 2)[:, None] * 3 + np.arange(3)).ravel()  # points of one colour share no node
    to_nodes = line_loads_to_nodes if lines else panel_loads_to_nodes

    def loads(v):
        F, Mo = np.zeros((n_nodes, 3)), np.zeros((n_nodes, 3))
        to_nodes(nodes, x_a, v.reshape(M, K, 3) @ C_Ga, R_a, F, Mo)
        return np.concatenate([F.ravel(), Mo.ravel()])

    return _sparse_jacobian(loads, color, rows, cols)


def _kutta_joukowski_jacobians(rho, args):
    """One surface, loads.kutta_joukowski_forces at its reference ``args``, forces ordered [spanwise,
    chordwise] (UVLM.segment_velocities): d/dGamma, d/dGamma_dot (3 n_s x M N) and d/d[V_span, V_chord]
    (3 n_s x 3 n_s), by complex step."""
    M, N = args["Gamma"].shape

    def along(name, part):
        return _complex_step(lambda value: kutta_joukowski_forces(rho, **{**args, name: value})[part], args[name])

    span = dict(in_shape=(M, N), out_shape=(M, N), n_in=1, n_out=3)
    chord = dict(in_shape=(M, N), out_shape=(M, N + 1), n_in=1, n_out=3)
    J_G = sp.vstack([_grid_jacobian(along("Gamma", 0), offsets=RING_TO_SPAN, period=(2, 1), **span),
                     _grid_jacobian(along("Gamma", 1), offsets=RING_TO_CHORD, period=(1, 2), **chord)])
    J_Gd = sp.vstack([_grid_jacobian(along("Gamma_dot", 0), offsets=RING_TO_SPAN, period=(2, 1), **span),
                      sp.csr_matrix((3 * M * (N + 1), M * N))])
    local = dict(offsets=LOCAL, period=(1, 1), n_in=3, n_out=3)
    J_V, J_dl = (sp.block_diag([_grid_jacobian(along(a, 0), in_shape=(M, N), out_shape=(M, N), **local),
                                _grid_jacobian(along(b, 1), in_shape=(M, N + 1), out_shape=(M, N + 1), **local)])
                 for a, b in (("V_span", "V_chord"), ("dl_span", "dl_chord")))
    return J_G, J_Gd, J_V, J_dl


def _segment_maps(M, N):
    """One surface: the corner-velocity interpolation d V_segment / d zeta_dot (ring corners, then the
    segment midpoints, loads.bound_segments) and the map of a gust at the collocation points onto the
    segments (3 n_s x 3 M N): a spanwise segment takes its panel's (half a panel ahead of the
    collocation point), a chordwise one the mean of the two panels it separates (the one at a tip)."""
    def segments(part):
        return lambda v: bound_segments(ring_corners(v.reshape(M + 1, N + 1, 3)))[part].ravel()

    corners = dict(in_shape=(M + 1, N + 1), n_in=3, n_out=3, diagonal=True)
    interpolation, dl = (sp.vstack([
        _grid_jacobian(segments(a), out_shape=(M, N), offsets=CORNERS_TO_PANELS, period=(2, 2), **corners),
        _grid_jacobian(segments(b), out_shape=(M, N + 1), offsets=CORNERS_TO_CHORD, period=(3, 1), **corners)])
        for a, b in ((0, 2), (1, 3)))

    def chordwise(u):
        u = u.reshape(M, N, 3)
        return 0.5 * (np.concatenate([u[:, :1], u], axis=1) + np.concatenate([u, u[:, -1:]], axis=1)).ravel()

    gust = sp.vstack([sp.identity(3 * M * N), _grid_jacobian(chordwise, (M, N), (M, N + 1), RING_TO_CHORD, (1, 2),
                                                             3, 3, diagonal=True)])
    return interpolation, gust, dl


def _kinematic_jacobian(params, inputs):
    """d[zeta_G; zeta_dot_G]/d[R_a, Psi, R_a_dot, Psi_dot, v_a, omega_a, delta, delta_dot] (Eqs. 33-34)
    by complex step through lattice.surface_geometry (delta_dot: the turning control's own velocity,
    lattice.control_rate_velocity)."""
    n, k = params.n_nodes, params.n_controls
    sizes = [3 * n] * 4 + [3, 3, k, k]
    names = NODAL_FIELDS + ("v_a", "omega_a", "delta", "delta_dot")

    def lattice(v):
        parts = np.split(v, np.cumsum(sizes)[:-1])
        fields = {k: getattr(inputs, k) + 1j * _H * p.reshape(np.shape(getattr(inputs, k)))
                  for k, p in zip(names, parts)}
        g = [surface_geometry(s, replace(inputs, **fields), params.R0_a) for s in params.surfaces]
        return np.imag(np.concatenate([x.X_G.ravel() for x in g] + [x.X_dot_G.ravel() for x in g])) / _H

    corner_node = np.concatenate([np.tile(np.asarray(s.node_indices), s.M + 1) for s in params.surfaces])
    n_zeta = 3 * corner_node.size
    rows, cols = _components(np.arange(corner_node.size), corner_node, 3, 3)
    rows_nodal = np.concatenate([rows, rows + n_zeta] * 4)
    cols_nodal = np.concatenate([cols + k * 3 * n for k in range(4) for _ in range(2)])
    n_global = 6 + 2 * k
    rows_global = np.tile(np.arange(2 * n_zeta), n_global)
    cols_global = np.repeat(12 * n + np.arange(n_global), 2 * n_zeta)
    color = np.concatenate([np.tile(np.arange(3), n) + 3 * k for k in range(4)] + [12 + np.arange(n_global)])
    return _sparse_jacobian(lattice, color, np.concatenate([rows_nodal, rows_global]),
                            np.concatenate([cols_nodal, cols_global]))


# -- the model -------------------------------------------------------------------------------
def _check_settings(params, dt):
    if not (np.isfinite(dt) and dt > 0):
        raise ValueError(f"dt must be positive and finite, got {dt}")
    if params.epsilon != 1.0:
        raise ValueError(f"the linear UVLM needs epsilon = 1 (non-penetration at n+1), got {params.epsilon}")
    if params.gusts:
        raise ValueError("params.gust must be None (and params.turbulence): the linear UVLM takes the gust "
                         "as its input u_g_G")
    if params.symmetry:
        raise ValueError("params.symmetry: the linear UVLM has no half model (its wake influences carry no images)")


class LinearUVLM:
    """Discrete-time linear UVLM (module docstring) about the steady solution of ``inputs_ref``.

    ``LinearUVLM(params, inputs_ref, dt)``: the reference is ``UVLM.solve_steady(inputs_ref, dt)``
    with the finite steady wake (the fixed point of ``UVLM.step``, prescribed truncated wake: the
    wake of the dynamics linearised, whatever params.steady_wake), kept in ``reference``
    (UVLMOutputs) and ``Gamma_b_ref``, ``Gamma_w_ref``. params.free_wake is ignored
    (prescribed wake, Sec. IV.C); params.epsilon must be 1 and params.gust None.

    Matrices (numpy dense or scipy.sparse): ``A_b`` (dense, LU in ``lu``), ``A_w`` (dense),
    ``B_b``, ``B_w`` (sparse), ``W`` (sparse, n_b x n_u), ``C`` (dense, n_y x n_x), ``D``
    (sparse, n_y x n_u), ``T_beam`` (sparse, n_u x n_beam). ``step(x, u)`` advances one step;
    ``state_matrix``, ``input_matrix``, ``descriptor`` give the assembled system.
    """

    def __init__(self, params, inputs_ref, dt):
        params.validate()
        _check_settings(params, dt)
        self.params = replace(params, free_wake=False, steady_wake="finite")
        self.dt = float(dt)
        inputs_ref = inputs_ref.validated(self.params)
        if inputs_ref.rho != params.rho:
            raise ValueError(f"inputs_ref.rho = {inputs_ref.rho} differs from params.rho = {params.rho}: the linear "
                             "model's loads are at params.rho (give the reference inputs that density)")
        if np.any(inputs_ref.v_gust_G):
            raise ValueError(f"inputs_ref.v_gust_G = {inputs_ref.v_gust_G}: the linear model is about the free "
                             "stream params.u_inf_G (change V_inf, alpha, beta instead)")
        self.inputs_ref = inputs_ref
        self._build_reference(inputs_ref)
        self._build_dynamics()
        build = self._kutta_joukowski_outputs if self.params.load_form == "kutta_joukowski" else self._pressure_outputs
        self.C, self.D = build(inputs_ref)
        self.n_y = self.C.shape[0]
        for name in ("_U_w", "_U_s"):
            self.__dict__.pop(name, None)
        self.T_beam = sp.block_diag([_kinematic_jacobian(self.params, inputs_ref), sp.identity(3 * self.n_b)],
                                    format="csr")

    # -- construction --------------------------------------------------------------------
    def _build_reference(self, inputs_ref):
        """Steady reference (fixed point of UVLM.step) and the velocities of Eqs. 2-9 on it."""
        model = UVLM(self.params, inputs_ref)
        self.reference = model.solve_steady(inputs_ref, self.dt)
        state = model.state
        state.Gamma_b_old, state.dt_old = state.Gamma_b.copy(), self.dt  # at rest for ever: BDF2 history
        self._model = model
        self.geometry = state.geometry
        self.Gamma_b_ref = state.Gamma_b.copy()
        self.Gamma_w_ref = np.concatenate([w.Gamma_w.ravel() for w in state.wakes])
        P, self.n_G, self.V_kin_ref, self.u_w_ref = model.collocation_velocities(state, state.geometry,
                                                                                 self.params.u_inf_G)
        self.n_b, self.n_w = self.Gamma_b_ref.size, self.Gamma_w_ref.size
        rc = self.params.core_radius
        if self.params.load_form == "pressure":
            # velocity influence (3 n_b x n_w, 3 n_b x n_b) of the wake and of the q* segments (Eq. 9);
            # needed only while building (63 MB for the Goland lattice)
            self._U_w = _velocity_influence(P, *_wake_segments(state.wakes), self.n_w, rc)
            self._U_s = _velocity_influence(P, *_streamwise_segments(self.geometry, model._offsets[:-1]), self.n_b, rc)
            self.q_star_ref = (self._U_s @ self.Gamma_b_ref + self._U_w @ self.Gamma_w_ref).reshape(self.n_b, 3)
            self.A_w = np.einsum("kc,kcw->kw", self.n_G, self._U_w.reshape(self.n_b, 3, self.n_w))
        else:  # local velocity at the bound segments' midpoints (UVLM.segment_velocities)
            self.V_segment_ref = model.segment_velocities(state, state.geometry, self.params.u_inf_G)
            self.A_w = kernels.normal_influence_matrix(P, self.n_G, *_wake_segments(state.wakes), self.n_w, rc)

    def _build_dynamics(self):
        """A_b (Eq. 2; A_w is built with the reference), the wake shift (Eq. 6), W (Eq. 3) and the Gamma_b_dot rule."""
        p = self.params
        self.A_b = self._model.bound_influence_matrix(self.geometry)
        self.lu = scipy.linalg.lu_factor(self.A_b, check_finite=False)
        self.B_b, self.B_w = _wake_shift(p.surfaces, int(p.wake_rows))
        self.rate = _rate_coefficients(self.dt, p.second_order_Gamma_dot)
        self.n_x = 2 * self.n_b + self.n_w + (self.n_b if p.second_order_Gamma_dot else 0)
        lattice = [_lattice_jacobians(g, V, n) for g, V, n in
                   zip(self.geometry, self._split(self.V_kin_ref), self._split(self.n_G))]
        W_zeta, W_zeta_dot, self._interpolation = (sp.block_diag(m, format="csr") for m in zip(*lattice))
        k = np.arange(self.n_b)
        W_g = sp.csr_matrix((-self.n_G.ravel(), (np.repeat(k, 3), np.arange(3 * self.n_b))),
                            shape=(self.n_b, 3 * self.n_b))
        self.n_zeta = W_zeta.shape[1]
        self.W = sp.hstack([W_zeta, W_zeta_dot, W_g], format="csr")
        self.n_u = self.W.shape[1]

    def _pressure_outputs(self, inputs_ref):
        """C, D of y = [F_a, M_a], pressure form (Eqs. 7-9 linearised at fixed geometry, mapped by Eqs. 35-36)."""
        p = self.params
        C_Ga = quat_to_rotation(inputs_ref.quat)
        J, X = [], []
        for s, g, G, Q, qs, V in zip(p.surfaces, self.geometry, self._split(self.Gamma_b_ref),
                                     self._split(self.V_kin_ref + self.u_w_ref), self._split(self.q_star_ref),
                                     self._split(self.V_kin_ref)):
            n, area = g.normal_area_G
            tau_i, tau_j, db, dc, _ = panel_frames(g.X_G, g.ring_G)
            args = dict(n=n, area=area, tau_i=tau_i, tau_j=tau_j, db=db, dc=dc, Gamma=G,
                        Gamma_dot=np.zeros_like(G), Q=Q, q_star=qs, V_kin=V)
            J.append(_force_jacobians(p.rho, args))
            X.append(_nodal_map(s, panel_frames(g.X_a, g.ring_a)[4], inputs_ref.R_a, C_Ga, p.n_nodes))
        J_G, J_Gd, J_Q, J_qs, J_V = (sp.block_diag(m, format="csr") for m in zip(*J))
        X = sp.hstack(X, format="csr")
        kinematic = X @ (J_Q + J_V)  # V_kin = u_inf + u_g - X_dot enters Q and the force directions
        return self._assemble(X @ J_G, X @ J_Gd, (X @ J_qs) @ self._U_s, (X @ (J_Q + J_qs)) @ self._U_w,
                              -kinematic @ self._interpolation, kinematic)

    def _kutta_joukowski_outputs(self, inputs_ref):
        """C, D of y = [F_a, M_a], Kutta-Joukowski form (loads.kutta_joukowski_forces linearised at fixed
        geometry: circulations and the local velocities at the segment midpoints, bound- and wake-induced
        and kinematic; mapped by Eqs. 35-36). The gust input u_g_G lives at the collocation points and
        reaches the segments by ``_segment_maps`` (exact for a gust uniform over neighbouring panels)."""
        p, rc = self.params, self.params.core_radius
        C_Ga = quat_to_rotation(inputs_ref.quat)
        J, X, maps, mids, k = [], [], [], [], 0
        for s, g, G in zip(p.surfaces, self.geometry, self._split(self.Gamma_b_ref)):
            x_span, dl_span, x_chord, dl_chord = bound_segments(g.ring_G)
            n_s = s.M * (2 * s.N + 1)
            V = self.V_segment_ref[k:k + n_s]
            k += n_s
            args = dict(n=g.normal_area_G[0], area=g.normal_area_G[1], dl_span=dl_span, dl_chord=dl_chord, Gamma=G,
                        Gamma_dot=np.zeros_like(G), V_span=V[:s.M * s.N].reshape(s.M, s.N, 3),
                        V_chord=V[s.M * s.N:].reshape(s.M, s.N + 1, 3))
            J.append(_kutta_joukowski_jacobians(p.rho, args))
            points_a = bound_segments(g.ring_a)
            X += [sp.hstack([_nodal_map(s, points_a[0], inputs_ref.R_a, C_Ga, p.n_nodes),
                             _nodal_map(s, points_a[2], inputs_ref.R_a, C_Ga, p.n_nodes, lines=True)])]
            maps.append(_segment_maps(s.M, s.N))
            mids += [x_span.reshape(-1, 3), x_chord.reshape(-1, 3)]
        J_G, J_Gd, J_V, J_dl = (sp.block_diag(m, format="csr") for m in zip(*J))
        interpolation, gust, dl = (sp.block_diag(m, format="csr") for m in zip(*maps))
        X = sp.hstack(X, format="csr")
        XJ_V = X @ J_V
        P = np.concatenate(mids)
        U_b = _velocity_influence(P, *_bound_ring_segments(self.geometry, self._model._offsets[:-1]), self.n_b, rc)
        U_w = _velocity_influence(P, *_wake_segments(self._model.state.wakes), self.n_w, rc)
        return self._assemble(X @ J_G, X @ J_Gd, XJ_V @ U_b, XJ_V @ U_w, -XJ_V @ interpolation, XJ_V @ gust,
                              X @ J_dl @ dl)

    def _assemble(self, XJ_G, XJ_Gd, induced_b, induced_w, D_zeta_dot, D_gust, D_zeta=None):
        """C = [d y/d Gamma_b, d y/d Gamma_w, d y/d Gamma_b_dot, 0] and D = [0, D_zeta_dot, D_gust] from
        the load Jacobians mapped to the nodes: X J_G (circulations at fixed velocities), X J_Gd (rates),
        the bound- and wake-induced velocity terms (dense) and the inputs' (lattice velocity, gust)."""
        n_y = XJ_G.shape[0]
        blocks = [XJ_G.toarray() + induced_b, induced_w, XJ_Gd.toarray(),
                  np.zeros((n_y, self.n_x - 2 * self.n_b - self.n_w))]
        C = np.hstack([np.asarray(b) for b in blocks])
        D_zeta = sp.csr_matrix((n_y, self.n_zeta)) if D_zeta is None else D_zeta
        D = sp.hstack([D_zeta, D_zeta_dot, D_gust], format="csr")
        return C, D

    def _split(self, values):
        """Per-surface (M, N, ...) views of a panel array (n_b, ...)."""
        return self._model._split(values)

    # -- time stepping -------------------------------------------------------------------
    def _parts(self, x):
        nb, nw = self.n_b, self.n_w
        Gb, Gw, Gd = x[:nb], x[nb:nb + nw], x[nb + nw:2 * nb + nw]
        return Gb, Gw, Gd, (x[2 * nb + nw:] if self.params.second_order_Gamma_dot else np.zeros(nb))

    def _advance(self, x, rhs):
        """x^(n+1) for the non-penetration right-hand side W u^(n+1) = rhs."""
        Gb, Gw, _, Go = self._parts(x)
        Gw1 = self.B_b @ Gb + self.B_w @ Gw
        with _BLAS.limit(limits=1, user_api="blas"):  # BLAS threads against numba's: 10x slower (solver.py)
            Gb1 = scipy.linalg.lu_solve(self.lu, rhs - self.A_w @ Gw1, check_finite=False)
        c1, c0, cm1 = self.rate
        parts = [Gb1, Gw1, c1 * Gb1 + c0 * Gb + cm1 * Go] + ([Gb] if self.params.second_order_Gamma_dot else [])
        return np.concatenate(parts)

    def step(self, x, u):
        """(x^(n+1), y^(n+1)) from the state x^n and the inputs u^(n+1) at the end of the step."""
        x = finite_array("x", x, (self.n_x,))
        u = finite_array("u", u, (self.n_u,))
        x1 = self._advance(x, self.W @ u)
        with _BLAS.limit(limits=1, user_api="blas"):
            return x1, self.C @ x1 + self.D @ u

    # -- assembled system ----------------------------------------------------------------
    def state_matrix(self, form="operator"):
        """A of x^(n+1) = A x^n + B u^(n+1): a LinearOperator (cheap products) or 'sparse' (csr,
        with the dense rows of Gamma_b and Gamma_b_dot: n_b x (n_b + n_w) twice)."""
        if form == "operator":
            zero = np.zeros(self.n_b)
            return LinearOperator((self.n_x, self.n_x), matvec=lambda x: self._advance(np.ravel(x), zero),
                                  dtype=float)
        if form != "sparse":
            raise ValueError(f"form must be 'operator' or 'sparse', got {form!r}")
        H = scipy.linalg.lu_solve(self.lu, self.A_w, check_finite=False)
        A_bb, A_bw = (-(B.T @ H.T).T for B in (self.B_b, self.B_w))
        c1, c0, cm1 = self.rate
        I_b = sp.identity(self.n_b)
        rows = [[A_bb, A_bw, None], [self.B_b, self.B_w, None],
                [c1 * A_bb + c0 * I_b, c1 * A_bw, sp.csr_matrix((self.n_b, self.n_b))]]
        if self.params.second_order_Gamma_dot:
            rows[2].append(cm1 * I_b)
            rows[0].append(None), rows[1].append(None)
            rows.append([I_b, None, None, None])
        return sp.bmat(rows, format="csr")

    def input_matrix(self, beam=False):
        """B (dense) of x^(n+1) = A x^n + B u^(n+1); beam=True: B T_beam (beam-level inputs)."""
        W = self.W @ self.T_beam if beam else self.W
        B_b = scipy.linalg.lu_solve(self.lu, W.toarray(), check_finite=False)
        rows = [B_b, np.zeros((self.n_w, W.shape[1])), self.rate[0] * B_b]
        if self.params.second_order_Gamma_dot:
            rows.append(np.zeros((self.n_b, W.shape[1])))
        return np.vstack(rows)

    def descriptor(self):
        """(E, F, G), scipy.sparse, of E x^(n+1) = F x^n + G u^(n+1) (A_b and A_w blocks stored dense)."""
        c1, c0, cm1 = self.rate
        nb = self.n_b
        I_b, I_w, Z_b = sp.identity(nb), sp.identity(self.n_w), sp.csr_matrix((nb, nb))
        E = [[sp.csr_matrix(self.A_b), sp.csr_matrix(self.A_w), None], [None, I_w, None], [-c1 * I_b, None, I_b]]
        F = [[Z_b, None, None], [self.B_b, self.B_w, None], [c0 * I_b, None, Z_b]]
        if self.params.second_order_Gamma_dot:
            for M in (E, F):
                for r in M:
                    r.append(None)
            E.append([None, None, None, I_b])
            F[2][3] = cm1 * I_b
            F.append([I_b, None, None, None])
        G = sp.vstack([self.W, sp.csr_matrix((self.n_x - nb, self.n_u))], format="csr")
        return sp.bmat(E, format="csr"), sp.bmat(F, format="csr"), G

    # -- beam-level inputs ---------------------------------------------------------------
    def input_from_beam(self, R_a=None, Psi=None, R_a_dot=None, Psi_dot=None, v_a=None, omega_a=None,
                        delta=None, delta_dot=None, u_g_G=None):
        """u = T_beam [R_a, Psi, R_a_dot, Psi_dot, v_a, omega_a, delta, delta_dot, u_g_G] from
        perturbations (None = 0): nodal (n_nodes, 3) in a [m, rad, m/s, rad/s], v_a, omega_a (3,) in
        a, delta, delta_dot (n_controls,) [rad, rad/s], u_g_G (n_panels, 3) [m/s, G] at the
        collocation points."""
        n, k = self.params.n_nodes, self.params.n_controls
        shapes = dict(R_a=(n, 3), Psi=(n, 3), R_a_dot=(n, 3), Psi_dot=(n, 3), v_a=(3,), omega_a=(3,),
                      delta=(k,), delta_dot=(k,), u_g_G=(self.n_b, 3))
        given = dict(R_a=R_a, Psi=Psi, R_a_dot=R_a_dot, Psi_dot=Psi_dot, v_a=v_a, omega_a=omega_a, delta=delta,
                     delta_dot=delta_dot, u_g_G=u_g_G)
        parts = [np.zeros(int(np.prod(s))) if given[name] is None else finite_array(name, given[name], s).ravel()
                 for name, s in shapes.items()]
        return self.T_beam @ np.concatenate(parts)

    @cached_property
    def H_w(self):
        """A_b^-1 A_w (n_b x n_w, dense): the bound circulation a unit wake ring induces (Eq. 2);
        speed-independent, so at_flight copies share it once computed."""
        with _BLAS.limit(limits=1, user_api="blas"):
            return scipy.linalg.lu_solve(self.lu, self.A_w, check_finite=False)

    def at_flight(self, V_inf, rho=None):
        """This model at free-stream speed ``V_inf`` [m/s] and density ``rho`` (None: this one's)
        with ``dt`` scaled by V_inf_0 / V_inf, about the same (rigid, at rest) lattice and angle of
        attack: the wake rows keep their length, so A_b, A_w, the wake shift and the kinematics do
        not change, and every velocity, circulation and load of the reference scales with V
        (loads with rho V^2). Exact for a reference lattice at rest (no R_a_dot, v_a, omega_a):
        ValueError otherwise. The nonlinear ``reference_model`` is not carried over."""
        moving = [k for k in ("R_a_dot", "Psi_dot", "v_a", "omega_a") if np.any(getattr(self.inputs_ref, k))]
        if moving:
            raise ValueError(f"at_flight: the reference lattice moves ({', '.join(moving)}); build a new model")
        if not (np.isfinite(V_inf) and V_inf > 0):
            raise ValueError(f"V_inf: must be > 0, got {V_inf}")
        rho = self.params.rho if rho is None else float(rho)
        if not (np.isfinite(rho) and rho > 0):
            raise ValueError(f"rho: must be > 0, got {rho}")
        r, q = V_inf / self.params.V_inf, rho / self.params.rho
        out = copy.copy(self)
        out.params = replace(self.params, V_inf=float(V_inf), rho=rho)
        out.inputs_ref = replace(self.inputs_ref, rho=rho)
        out.dt = self.dt / r
        out.rate = tuple(r * c for c in self.rate)
        for name in ("Gamma_b_ref", "Gamma_w_ref", "V_kin_ref", "u_w_ref", "q_star_ref", "V_segment_ref"):
            if hasattr(self, name):
                setattr(out, name, r * getattr(self, name))
        loads = {k: q * r ** 2 * getattr(self.reference, k)
                 for k in ("F_a", "M_a", "F_total_a", "M_total_a", "F_total_G", "M_total_G", "F_panel_G")}
        out.reference = replace(self.reference, Gamma_b=r * self.reference.Gamma_b,
                                Gamma_w_total=r * self.reference.Gamma_w_total, **loads)
        W = self.W.tocsc(copy=True)
        W[:, :self.n_zeta] *= r                                    # -V_kin . delta(n): with V
        out.W = W.tocsr()
        nb, nw = self.n_b, self.n_w
        out.C = self.C * q
        out.C[:, :nb + nw] *= r                                    # Gamma and wake terms: rho V
        D = (self.D * (q * r)).tocsc()
        D[:, :self.n_zeta] *= r                                    # Kutta-Joukowski: rho Gamma V x d(dl)
        out.D = D.tocsr()
        out._scaled = True  # _model (lattice bookkeeping) is shared; its state is at the old speed
        return out

    def reference_model(self):
        """A nonlinear ``UVLM`` (prescribed wake) in the reference equilibrium, with the BDF2
        history of a lattice at rest for ever (its steps from there match this model to first order)."""
        if getattr(self, "_scaled", False):
            raise ValueError("reference_model: not available for a model made by at_flight")
        return copy.deepcopy(self._model)

    def reference_inputs(self):
        """Copy of the reference UVLMInputs."""
        return copy.deepcopy(self.inputs_ref)
