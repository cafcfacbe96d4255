"""UVLM time stepping (Eqs. 2-6) and steady solution, with all state in one UVLMState.

Per step n -> n+1 (``UVLM.step``):
1. wake convection velocities at the wake corners of step n: free stream u_G (prescribed
   wake) or u_G + gust + velocity induced by all bound and wake rings with Gamma^n (free
   wake, Eq. 5); u_G = u_inf + v_gust_G, the free stream plus the uniform gust input of the
   step (UVLMInputs.v_gust_G: the whole air mass, lattice and wake, moves with it);
2. lattice X_b^(n+1) and its velocities from the beam inputs (Eqs. 33-34); each wake
   moves one line downstream, line 0 attaches to the trailing edge and row 0 takes the
   trailing-edge circulation Gamma_b^n (Kutta, Eqs. 4 and 6);
3. non-penetration (Eqs. 2-3) at the collocation points of X_b^(n+eps):
   A_b Gamma_b^(n+1) = -n . (V_kin + u_wake), V_kin = u_G + u_gust - X_dot_b, u_gust (the
   prescribed field, frozen in the air moving with u_inf) averaged over each panel's chord line;
4. dGamma_b/dt by second-order backward difference (BDF2; first order with
   ``second_order_Gamma_dot=False`` and for the first two steps after the impulsive start from rest
   or the first after a steady solution: UVLMState.impulsive), loads (params.load_form: Kutta-Joukowski
   on the bound segments or the pressure form, Eqs. 7-9; loads.py), nodal loads (Eqs. 35-36).
A_b depends only on the lattice in the a frame; its LU factors are reused while that
lattice is unchanged (rigid motion of a does not change A_b).
"""
from dataclasses import dataclass, replace

import numpy as np
import scipy.linalg
from threadpoolctl import ThreadpoolController

from sharpfmu.common.rotations import quat_to_rotation
from sharpfmu.common.validation import finite_array
from sharpfmu.uvlm import kernels, treecode
from sharpfmu.uvlm.gust import gust_panel_velocity_G, gust_velocity_G
from sharpfmu.uvlm.lattice import (check_geometry, collocation_points, cross, deflected_xi, interpolate_geometry,
                                   surface_geometry)
from sharpfmu.uvlm.loads import bound_segments, kutta_joukowski_forces, panel_forces, panel_frames, panel_share
from sharpfmu.uvlm.mapping import line_loads_to_nodes, panel_loads_to_nodes
from sharpfmu.uvlm.params import UVLMOutputs
from sharpfmu.uvlm.symmetry import mirror_of
from sharpfmu.uvlm.wake import Wake

# The panel systems are small (10^2..10^3 unknowns): one BLAS thread is fastest, and BLAS
# threads competing with numba's on 2 cores made a 0.3 ms solve take 100 ms (measured).
_BLAS = ThreadpoolController()


@dataclass
class UVLMState:
    """Everything that evolves: x_A of Eq. (1) plus the lattice of the last step.

    t : s;  Gamma_b, Gamma_b_dot : (n_panels,);  wakes : one Wake per surface (X_w in G,
    Gamma_w);  geometry : one lattice.SurfaceGeometry per surface at time t;
    Gamma_b_old, dt_old : Gamma_b one step earlier and that step's dt (for the
    second-order dGamma/dt), None / 0 while no solved state lies one step back;
    impulsive : True for the state of rest that ``UVLM()`` starts from: its Gamma_b = 0 does
    not satisfy Eq. 2 in the free stream (the impulsive start), so Gamma_b jumps on the first
    step. That jump is the start's impulse (first-order rate on the first step, the
    potential jump rho Phi_1 dS delivered in one step) and no rate stencil reaches back across it.
    """
    t: float
    Gamma_b: np.ndarray
    Gamma_b_dot: np.ndarray
    wakes: list
    geometry: list
    Gamma_b_old: np.ndarray = None
    dt_old: float = 0.0
    impulsive: bool = False

    def copy(self):
        """An independent copy: the circulations and wakes copied, the lattices (SurfaceGeometry,
        which nothing writes into once built) shared."""
        return replace(self, Gamma_b=self.Gamma_b.copy(), Gamma_b_dot=self.Gamma_b_dot.copy(),
                       wakes=[w.copy() for w in self.wakes], geometry=list(self.geometry),
                       Gamma_b_old=None if self.Gamma_b_old is None else self.Gamma_b_old.copy())


def _circulation_rate(G1, G0, Gm1, h1, h0, second_order):
    """dGamma/dt at n+1: backward difference, or variable-step BDF2 when Gamma^(n-1) is known."""
    if not second_order or Gm1 is None:
        return (G1 - G0) / h1
    return ((2 * h1 + h0) / (h1 * (h1 + h0)) * G1 - (h1 + h0) / (h1 * h0) * G0
            + h1 / (h0 * (h1 + h0)) * Gm1)


FAR_FACTOR = 1000.0  # the semi-infinite steady wake's last line: this many lattice sizes downstream
RELAX_TOLERANCE = 1e-12  # free-wake steady wake converged: no corner moves by more than this x lattice size
MAX_RELAX = 100  # relaxations of the free-wake steady wake at most


def _push_far_line(wakes, distance):
    """Move the last corner line of every wake ``distance`` [m] behind the one before it (semi-infinite wake)."""
    for w in wakes:
        tail = w.X_G[-2] - w.X_G[-3] if w.X_G.shape[0] > 2 else w.X_G[-1] - w.X_G[0]
        w.X_G[-1] = w.X_G[-2] + distance * tail / np.linalg.norm(tail, axis=-1, keepdims=True)


class UVLM:
    """Unsteady vortex-lattice model of several lifting surfaces.

    ``UVLM(params, inputs0, t0)`` starts from rest (no wake, Gamma = 0) at the lattice of
    inputs0; ``step(t, dt, inputs)`` advances to t + dt with inputs at t + dt;
    ``solve_steady(inputs, dt)`` replaces the state by the steady solution; ``save()`` and
    ``restore(saved)`` return to an earlier point bit for bit.
    """

    def __init__(self, params, inputs0, t0=0.0):
        params.validate()
        self.params = params
        self._mirror = mirror_of(params)
        sizes = [s.M * s.N for s in params.surfaces]
        self._offsets = np.concatenate([[0], np.cumsum(sizes)])
        self._lu_key = None
        self._lu = None
        self._xi = {}
        inputs0 = self._validated(inputs0)
        geometry = self._geometry(inputs0)
        wakes = [Wake.empty(int(params.wake_rows), g.ring_G[-1]) for g in geometry]
        n = self._offsets[-1]
        self.state = UVLMState(t=float(t0), Gamma_b=np.zeros(n), Gamma_b_dot=np.zeros(n),
                               wakes=wakes, geometry=geometry, impulsive=True)

    def save(self):
        """Everything that evolves (picklable; for ``restore``): a copy of the UVLMState, and the
        cached LU of A_b with the lattice it belongs to, shared (``_lu_factors`` replaces them, never
        writes into them)."""
        return self.state.copy(), self._lu_key, self._lu

    def restore(self, saved):
        """Return to the point of ``saved`` (from ``save``; copied, so it can be restored again):
        the following steps are bit-identical to those after the save."""
        state, self._lu_key, self._lu = saved
        self.state = state.copy()

    def _validated(self, inputs):
        """UVLMInputs.validated, and in a half model the symmetric motion (symmetry.Mirror.check_inputs)."""
        inputs = inputs.validated(self.params)
        self._mirror.check_inputs(inputs)
        return inputs

    # -- geometry -----------------------------------------------------------------
    def _geometry(self, inputs):
        C_Ga = quat_to_rotation(inputs.quat)
        geometry = [surface_geometry(s, inputs, self.params.R0_a, self._section_points(k, s, inputs), C_Ga)
                    for k, s in enumerate(self.params.surfaces)]
        for s, g in zip(self.params.surfaces, geometry):
            check_geometry(s, g)
        return geometry

    def _section_points(self, k, surface, inputs):
        """xi_a of surface k at the inputs' control deflection (lattice.deflected_xi), kept while it is unchanged."""
        delta = inputs.delta[surface.control_index] if surface.control_index >= 0 else 0.0
        if self._xi.get(k, (None,))[0] != delta:
            self._xi[k] = (delta, deflected_xi(surface, delta, self.params.R0_a))
        return self._xi[k][1]

    def _split(self, values):
        """Per-surface (M, N, ...) views of a concatenated panel array."""
        return [values[a:b].reshape((s.M, s.N) + values.shape[1:])
                for s, a, b in zip(self.params.surfaces, self._offsets[:-1], self._offsets[1:])]

    def _bound_segments(self, geometry, Gamma_b):
        """Bound segments (A, B, Gamma) in G, with their images in a half model."""
        parts = []
        for g, G in zip(geometry, self._split(Gamma_b)):
            parts.extend(kernels.grid_segments(g.ring_G, G))
        return self._mirror.with_images(*kernels.concat_segments(parts))

    def _wake_segments(self, wakes):
        """Wake segments (A, B, Gamma) in G, with their images in a half model."""
        parts = []
        for w in wakes:
            if w.n_rows:
                parts.extend(kernels.grid_segments(*w.inducing))
        return self._mirror.with_images(*kernels.concat_segments(parts))

    def _lu_factors(self, geometry):
        """LU of A_b (Eq. 2) from the a-frame lattice, cached while it is unchanged."""
        key = [g.ring_a for g in geometry]
        if self._lu_key is not None and all(np.array_equal(a, b) for a, b in zip(key, self._lu_key)):
            return self._lu
        A_b = self.bound_influence_matrix(geometry)
        with _BLAS.limit(limits=1, user_api="blas"):
            self._lu = scipy.linalg.lu_factor(A_b, check_finite=False)
        self._lu_key = [k.copy() for k in key]
        return self._lu

    def bound_influence_matrix(self, geometry):
        """A_b of Eq. (2), (n_panels, n_panels), from the a-frame lattice of one SurfaceGeometry per surface
        (with the rings' images in a half model)."""
        P, n, lines = [], [], []
        for s, g, off in zip(self.params.surfaces, geometry, self._offsets[:-1]):
            P.append(collocation_points(g.X_a).reshape(-1, 3))
            n.append(g.normal_area_a[0].reshape(-1, 3))
            lines.append(kernels.ring_lines(g.ring_a, off + np.arange(s.M * s.N).reshape(s.M, s.N)))
        return self._influence(np.concatenate(P), np.concatenate(n), lines)

    def _influence(self, P, n, lines):
        """n . velocity at P per unit circulation of each panel (n_panels columns) from ``ring_lines``
        parts, with the lines' images in a half model."""
        A, B, plus, minus = (np.concatenate(part) for part in zip(*lines))
        A, B, columns = self._mirror.with_images(A, B, np.stack([plus, minus], axis=1))
        return kernels.normal_influence_matrix(P, n, A, B, np.ascontiguousarray(columns[:, 0]), self._offsets[-1],
                                               self.params.core_radius,
                                               column_minus=np.ascontiguousarray(columns[:, 1]))

    # -- velocities ---------------------------------------------------------------
    def _wake_corner_velocity(self, state, u_G):
        """Velocity (per wake, (n_rows+1, N+1, 3)) of the wake corners at the state's time (Eqs. 4-5)
        in the free stream u_G (3,) m/s, G (u_inf + the uniform gust)."""
        if not self.params.free_wake:
            return [np.broadcast_to(u_G, w.active_corners.shape) for w in state.wakes]
        return self._wake_corner_velocity_free(state, u_G)

    def _wake_corner_velocity_free(self, state, u_G):
        """u_G + u_gust + velocity induced by all bound and wake rings at the wake corners, summed
        directly or by the treecode (params.wake_summation, uvlm.treecode)."""
        p = self.params
        corners = [w.active_corners for w in state.wakes]
        P = np.concatenate([c.reshape(-1, 3) for c in corners])
        A, B, G = kernels.concat_segments([self._bound_segments(state.geometry, state.Gamma_b),
                                           self._wake_segments(state.wakes)])
        u = (treecode.induced_velocity(P, A, B, G, p.core_radius, p.wake_summation, p.tree_summation_pairs)
             + u_G + gust_velocity_G(p.gusts, P, state.t, p.u_inf_G))
        sizes = np.cumsum([c.shape[0] * c.shape[1] for c in corners])[:-1]
        return [v.reshape(c.shape) for v, c in zip(np.split(u, sizes), corners)]

    def _kinematic_velocity(self, geometry_solve, geometry_new, t, u_G):
        """Collocation points and V_kin = u_G + u_gust - X_dot there (n_panels, 3), G (Eq. 3), u_G
        the free stream plus the uniform gust (3,).

        u_gust is the gust velocity averaged over each panel of geometry_solve
        (gust.gust_panel_velocity_G), so a sharp front inside a panel counts with the
        covered fraction of its chord instead of switching on at the collocation point.
        """
        P = np.concatenate([g.collocation_G.reshape(-1, 3) for g in geometry_solve])
        X_dot = np.concatenate([g.collocation_velocity_G.reshape(-1, 3) for g in geometry_new])
        u_inf = self.params.u_inf_G
        u_gust = np.concatenate([gust_panel_velocity_G(self.params.gusts, g.X_G, t, u_inf).reshape(-1, 3)
                                 for g in geometry_solve])
        return P, u_G + u_gust - X_dot

    # -- stepping -----------------------------------------------------------------
    def step(self, t, dt, inputs):
        """Advance the state from t to t + dt; inputs describe the structure at t + dt."""
        if not (np.isfinite(dt) and dt > 0):
            raise ValueError(f"dt must be positive and finite, got {dt}")
        inputs = self._validated(inputs)
        u_G = self.params.u_inf_G + inputs.v_gust_G
        old = self.state
        geometry_new = self._geometry(inputs)
        V_w = self._wake_corner_velocity(old, u_G)
        Gamma_te = [G[-1].copy() for G in self._split(old.Gamma_b)]
        new = UVLMState(t=float(t + dt), Gamma_b=old.Gamma_b.copy(), Gamma_b_dot=old.Gamma_b_dot.copy(),
                        wakes=[w.copy() for w in old.wakes], geometry=geometry_new)
        for w, v, g, G in zip(new.wakes, V_w, geometry_new, Gamma_te):
            w.shed(v * dt, g.ring_G[-1], G)
        geometry_solve = [interpolate_geometry(g0, g1, self.params.epsilon)
                          for g0, g1 in zip(old.geometry, geometry_new)]
        midpoints = self._segment_midpoints(geometry_solve) if self.params.load_form == "kutta_joukowski" else None
        velocities = self.collocation_velocities(new, geometry_solve, u_G, midpoints)
        P, n, V_kin, u_w = velocities[:4]
        rhs = -np.sum(n * (V_kin + u_w), axis=-1)
        lu = self._lu_factors(geometry_solve)
        with _BLAS.limit(limits=1, user_api="blas"):
            new.Gamma_b = scipy.linalg.lu_solve(lu, rhs, check_finite=False)
        if not np.all(np.isfinite(new.Gamma_b)):
            raise ValueError("non-finite bound circulation: degenerate lattice or wake; state not advanced")
        new.Gamma_b_dot = _circulation_rate(new.Gamma_b, old.Gamma_b, old.Gamma_b_old, dt, old.dt_old,
                                            self.params.second_order_Gamma_dot)
        new.Gamma_b_old, new.dt_old = (None, 0.0) if old.impulsive else (old.Gamma_b, float(dt))
        outputs = self._outputs(new, geometry_solve, inputs, velocities)
        self.state = new
        return outputs

    def collocation_velocities(self, state, geometry, u_G, midpoints=None):
        """Collocation points, normals, V_kin and wake-induced velocity (n_panels, 3), G, of the
        solve lattice ``geometry`` with the kinematic velocities of ``state.geometry`` in the
        free stream ``u_G`` (3,) m/s, G (u_inf_G + the uniform gust). With ``midpoints`` (n, 3) also
        the wake-induced velocity there, from the same kernel call, as a fifth item."""
        P, V_kin = self._kinematic_velocity(geometry, state.geometry, state.t, u_G)
        n = np.concatenate([g.normal_area_G[0].reshape(-1, 3) for g in geometry])
        targets = P if midpoints is None else np.concatenate([P, midpoints])
        u_w = kernels.induced_velocity(targets, *self._wake_segments(state.wakes), self.params.core_radius)
        return (P, n, V_kin, u_w) if midpoints is None else (P, n, V_kin, u_w[:len(P)], u_w[len(P):])

    @staticmethod
    def _segment_midpoints(geometry):
        """Midpoints (n_segments, 3), G, of the bound segments that carry a Kutta-Joukowski force on the
        lattice ``geometry`` (loads.bound_segments, per surface spanwise then chordwise)."""
        return np.concatenate([x.reshape(-1, 3) for g in geometry for x in bound_segments(g.ring_G)[::2]])

    def solve_steady(self, inputs, dt, relax_iterations=None, relaxation=1.0):
        """Steady solution: wake of wake_rows rows (length |V| dt each) along the relative flow.

        Every wake strip carries the trailing-edge circulation. params.steady_wake 'finite': the
        wake ends after wake_rows rows as in ``step``, and the solution is the fixed point of ``step``
        (rigid lattice at rest); 'semi_infinite': the last wake line is pushed FAR_FACTOR x
        (lattice size) downstream so the wake acts as semi-infinite.
        Relaxing the wake: each line marched from the trailing edge with the local velocities
        (Eq. 5, as ``step`` convects it), under-relaxed by ``relaxation``, and Gamma_b solved
        again. A free wake (params.free_wake) with the finite steady wake is relaxed until no
        corner moves by more than RELAX_TOLERANCE x (lattice size): the fixed point of the
        free-wake ``step`` (ValueError if not within MAX_RELAX iterations); ``relax_iterations``
        fixes the number of relaxations instead (0: the straight wake). Replaces the state
        (Gamma_b_dot = 0) and returns the outputs.
        """
        inputs = self._validated(inputs)
        p = self.params
        u_G = p.u_inf_G + inputs.v_gust_G
        geometry = self._geometry(inputs)
        size = max(np.ptp(self._mirror.with_image_points(g.X_G.reshape(-1, 3)), axis=0).max() for g in geometry)
        te = [g.ring_G[-1] for g in geometry]
        V_te = [u_G + gust_velocity_G(p.gusts, x, 0.0, p.u_inf_G) - g.X_dot_G[-1]
                for x, g in zip(te, geometry)]
        wakes = [Wake.empty(int(p.wake_rows), x) for x in te]
        for w, x, v in zip(wakes, te, V_te):
            k = np.arange(w.X_G.shape[0])[:, None, None]
            w.X_G[:] = x + k * dt * v
            w.n_rows = w.Gamma_w.shape[0]
        state = UVLMState(t=self.state.t, Gamma_b=np.zeros(self._offsets[-1]),
                          Gamma_b_dot=np.zeros(self._offsets[-1]), wakes=wakes, geometry=geometry)
        fixed_point = relax_iterations is None and p.free_wake and p.steady_wake == "finite"
        iterations = MAX_RELAX if fixed_point else relax_iterations or 0
        moved = 0.0
        for iteration in range(iterations + 1):
            if p.steady_wake == "semi_infinite":
                _push_far_line(wakes, FAR_FACTOR * size)
            self._solve_steady_circulation(state, geometry, u_G)
            if fixed_point and iteration and moved <= RELAX_TOLERANCE * size:
                break
            if iteration < iterations:
                moved = self._relax_wake(state, u_G, dt, relaxation)
        else:
            if fixed_point:
                raise ValueError(f"free-wake steady solution: the wake corners still move by {moved:.3e} m after "
                                 f"{MAX_RELAX} relaxations (no steady free wake at this dt and wake_rows)")
        return self._steady_outputs(state, inputs, u_G)

    def _relax_wake(self, state, u_G, dt, relaxation):
        """March every wake line from the trailing edge with the free-wake velocities of ``state``
        (under-relaxed); the largest corner move [m]."""
        moved = 0.0
        for w, v in zip(state.wakes, self._wake_corner_velocity_free(state, u_G)):
            marched = w.X_G[0] + dt * np.concatenate([np.zeros_like(v[:1]), np.cumsum(v[:-1], axis=0)])
            relaxed = (1 - relaxation) * w.X_G + relaxation * marched
            moved = max(moved, float(np.abs(relaxed - w.X_G).max()))
            w.X_G[:] = relaxed
        return moved

    def start_steady(self, inputs, Gamma_b, X_w_G):
        """Replace the state by a given steady solution (e.g. a trim's, kept by ``wake_corners``) on
        the lattice of ``inputs`` and return its outputs: bound circulation Gamma_b (n_panels,)
        m^2/s, wake corners X_w_G (n_wake_corners, 3) m, G (every wake's wake_rows + 1 lines of
        N + 1 corners, surfaces concatenated); every wake strip carries its trailing-edge
        circulation. The state and outputs of ``solve_steady`` on the same inputs come back bit for bit."""
        inputs = self._validated(inputs)
        geometry = self._geometry(inputs)
        Gamma_b = finite_array("Gamma_b", Gamma_b, (self._offsets[-1],))
        wakes = [Wake.empty(int(self.params.wake_rows), g.ring_G[-1]) for g in geometry]
        X_w_G = finite_array("X_w_G", X_w_G, (sum(w.X_G.size // 3 for w in wakes), 3))
        sizes = np.cumsum([w.X_G.size // 3 for w in wakes])[:-1]
        for w, X, G in zip(wakes, np.split(X_w_G, sizes), self._split(Gamma_b)):
            w.X_G[:] = X.reshape(w.X_G.shape)
            w.Gamma_w[:] = G[-1]
            w.n_rows = w.Gamma_w.shape[0]
        state = UVLMState(t=self.state.t, Gamma_b=Gamma_b.copy(), Gamma_b_dot=np.zeros_like(Gamma_b),
                          wakes=wakes, geometry=geometry)
        return self._steady_outputs(state, inputs, self.params.u_inf_G + inputs.v_gust_G)

    def wake_corners(self):
        """The wake corners of the state (n_wake_corners, 3) m, G, as ``start_steady`` takes them."""
        return np.concatenate([w.X_G.reshape(-1, 3) for w in self.state.wakes])

    def _steady_outputs(self, state, inputs, u_G):
        """Make the steady ``state`` (on its own lattice) the current one; its outputs (the collocation
        velocities only for the pressure form: the Kutta-Joukowski loads take theirs on the segments)."""
        velocities = (self.collocation_velocities(state, state.geometry, u_G) if self.params.load_form == "pressure"
                      else None)
        self.state = state
        return self._outputs(state, state.geometry, inputs, velocities)

    def _solve_steady_circulation(self, state, geometry, u_G):
        """(A_b + A_w E) Gamma_b = -n . V_kin (free stream u_G) with every wake strip at its
        trailing-edge Gamma (a strip of straight sides as one ring: Wake.straight_strips)."""
        P, V_kin = self._kinematic_velocity(geometry, geometry, state.t, u_G)
        n = np.concatenate([g.normal_area_G[0].reshape(-1, 3) for g in geometry])
        lines = []
        for s, g, w, off in zip(self.params.surfaces, geometry, state.wakes, self._offsets[:-1]):
            panels = off + np.arange(s.M * s.N).reshape(s.M, s.N)
            X_w = w.straight_strips()
            lines += [kernels.ring_lines(g.ring_G, panels),
                      kernels.ring_lines(X_w, np.broadcast_to(panels[-1], (X_w.shape[0] - 1, s.N)))]
        matrix = self._influence(P, n, lines)
        with _BLAS.limit(limits=1, user_api="blas"):
            state.Gamma_b = np.linalg.solve(matrix, -np.sum(n * V_kin, axis=-1))
        for w, G in zip(state.wakes, self._split(state.Gamma_b)):
            w.Gamma_w[:] = G[-1]

    def _outputs(self, state, geometry, inputs, velocities):
        """Loads (params.load_form; Eqs. 7-9 or Kutta-Joukowski, 35-36) at the density inputs.rho and
        coefficients from the solved state (wind axes and dynamic pressure of the undisturbed
        relative flow u_inf_G - C^{Ga} v_a: the gusts, prescribed and uniform, are disturbances of it)."""
        p, mirror = self.params, self._mirror
        C_Ga = quat_to_rotation(inputs.quat)
        F_nodes = np.zeros((p.n_nodes, 3))
        M_nodes = np.zeros((p.n_nodes, 3))
        F_panels, coeffs = [], []
        V_ref = p.u_inf_G - C_Ga @ inputs.v_a
        speed = np.linalg.norm(V_ref)
        e_D = V_ref / speed if speed > 0 else C_Ga[:, 0]
        e_L = cross(e_D, C_Ga[:, 1])
        e_L /= np.linalg.norm(e_L)
        e_Y = cross(e_L, e_D)
        loads = (self._kutta_joukowski_loads if p.load_form == "kutta_joukowski" else self._pressure_loads)(
            state, geometry, inputs, velocities)
        for s, g_new, parts in zip(p.surfaces, state.geometry, loads):
            F_s, M_s = np.zeros(3), np.zeros(3)
            for F_G, x_a, to_nodes in parts:
                F_a = F_G @ C_Ga
                to_nodes(s.node_indices, x_a, F_a, inputs.R_a, F_nodes, M_nodes)
                F_s += F_G.reshape(-1, 3).sum(axis=0)
                M_s += cross(x_a - p.ref_point_a, F_a).reshape(-1, 3).sum(axis=0)
            F_panels.append(panel_share(*(part[0] for part in parts)).reshape(-1, 3))
            F_s_a, M_s_a = mirror.whole(F_s @ C_Ga, M_s)
            F_s, M_s = C_Ga @ F_s_a, C_Ga @ M_s_a
            S_ref = s.ref_area or mirror.sides * g_new.normal_area_a[1].sum()
            span = mirror.sides * np.linalg.norm(g_new.X_a[0, -1] - g_new.X_a[0, 0])
            c_ref = s.ref_chord or S_ref / span
            qS = 0.5 * inputs.rho * speed ** 2 * S_ref if speed > 0 else np.inf
            coeffs.append((F_s @ e_L / qS, F_s @ e_D / qS, F_s @ e_Y / qS, M_s @ C_Ga[:, 1] / (qS * c_ref)))
        F_total_a, M_total_a = mirror.whole(F_nodes.sum(axis=0),
                                            M_nodes.sum(axis=0) + cross(inputs.R_a, F_nodes).sum(axis=0))
        CL, CDi, CY, CM = (np.array(c) for c in zip(*coeffs))
        return UVLMOutputs(F_a=F_nodes, M_a=M_nodes, F_total_a=F_total_a, M_total_a=M_total_a,
                           F_total_G=C_Ga @ F_total_a, M_total_G=C_Ga @ M_total_a,
                           CL=CL, CDi=CDi, CY=CY, CM=CM, F_panel_G=np.concatenate(F_panels),
                           Gamma_b=state.Gamma_b.copy(),
                           Gamma_w_total=mirror.sides * float(sum(w.active_Gamma.sum() for w in state.wakes)))

    def _pressure_loads(self, state, geometry, inputs, velocities):
        """Per surface [(F_G (M, N, 3), x_a, panel_loads_to_nodes)]: Eqs. 7-9 on the lattice ``geometry``,
        forces at the leading ring segments of the state's lattice."""
        P, _, V_kin, u_w = velocities[:4]
        # q*: wake + streamwise bound segments + trailing-edge segment (Eq. 9)
        parts = []
        for g, G in zip(geometry, self._split(state.Gamma_b)):
            span, chord = kernels.grid_segments(g.ring_G, G)
            parts.append(chord)
            parts.append(tuple(x[-(g.ring_G.shape[1] - 1):] for x in span))
        q_star = u_w + kernels.induced_velocity(P, *kernels.concat_segments(parts), self.params.core_radius)
        out = []
        for g, g_new, G, Gd, Vk, uw, qs in zip(geometry, state.geometry, self._split(state.Gamma_b),
                                               self._split(state.Gamma_b_dot), self._split(V_kin),
                                               self._split(u_w), self._split(q_star)):
            n, area = g.normal_area_G
            tau_i, tau_j, db, dc, _ = panel_frames(g.X_G, g.ring_G)
            F_G = panel_forces(inputs.rho, n, area, tau_i, tau_j, db, dc, G, Gd, Vk + uw, qs, Vk)
            out.append([(F_G, panel_frames(g_new.X_a, g_new.ring_a)[4], panel_loads_to_nodes)])
        return out

    def segment_velocities(self, state, geometry, u_G, u_wake=None):
        """Local velocity (n_segments, 3) [m/s, G] at the midpoints of the bound segments that carry a
        Kutta-Joukowski force (``_segment_midpoints``) on the lattice ``geometry``: u_G + prescribed gust -
        lattice velocity (of state.geometry) + the velocity induced by every bound and wake segment of
        ``state`` (the wake's given as ``u_wake`` if known)."""
        P = self._segment_midpoints(geometry)
        V_kin = np.concatenate([v.reshape(-1, 3) for g in state.geometry
                                for v in bound_segments(g.ring_velocity_G)[::2]])
        parts = [self._bound_segments(geometry, state.Gamma_b)]
        if u_wake is None:
            parts.append(self._wake_segments(state.wakes))
            u_wake = 0.0
        u = kernels.induced_velocity(P, *kernels.concat_segments(parts), self.params.core_radius) + u_wake
        return u + u_G + gust_velocity_G(self.params.gusts, P, state.t, self.params.u_inf_G) - V_kin

    def _kutta_joukowski_loads(self, state, geometry, inputs, velocities):
        """Per surface [(F_span, x_a, panel_loads_to_nodes), (F_chord, x_a, line_loads_to_nodes)]: the
        Kutta-Joukowski form (loads.py) on the lattice ``geometry``, points of the state's lattice."""
        V = self.segment_velocities(state, geometry, self.params.u_inf_G + inputs.v_gust_G,
                                    None if velocities is None else velocities[4])
        out, k = [], 0
        for s, g, g_new, G, Gd in zip(self.params.surfaces, geometry, state.geometry, self._split(state.Gamma_b),
                                      self._split(state.Gamma_b_dot)):
            _, dl_span, _, dl_chord = bound_segments(g.ring_G)
            V_span = V[k:k + s.M * s.N].reshape(s.M, s.N, 3)
            V_chord = V[k + s.M * s.N:k + s.M * (2 * s.N + 1)].reshape(s.M, s.N + 1, 3)
            k += s.M * (2 * s.N + 1)
            F_span, F_chord = kutta_joukowski_forces(inputs.rho, *g.normal_area_G, dl_span, dl_chord, G, Gd,
                                                     V_span, V_chord)
            self._mirror.clear_plane_segments(g_new.ring_a, F_chord)
            x_span, _, x_chord, _ = bound_segments(g_new.ring_a)
            out.append([(F_span, x_span, panel_loads_to_nodes), (F_chord, x_chord, line_loads_to_nodes)])
        return out
