"""Global residual and exact tangent matrices of the beam (Eqs. 31-32).

Degrees of freedom: node i owns ``[R_a, Psi]`` at ``6 i .. 6 i + 5``; for a free-flying
structure the frame-a velocities ``[v_a, omega_a]`` follow at ``6 n .. 6 n + 5``. Nodes
listed in ``BeamModel.clamped`` are removed; in a half model (``BeamModel.symmetry``) the
antisymmetric DOFs too: u_y, Psi_x, Psi_z of the nodes on the plane y_a = 0 and v_y, omega_x,
omega_z of frame a (symmetric boundary conditions).

Tangent matrices come from complex-step differentiation of the element residual: the
perturbation of one local DOF is applied to all elements at once (each element owns a
copy of its nodal values), so one vectorised evaluation per local DOF gives the whole
sparse Jacobian, exact to round-off. Only the columns of free DOFs are evaluated. The
pattern is fixed for the model: the Jacobian is summed straight into its compressed-column
arrays (``jacobian``) or into the band + border storage of its LU (``factorised_jacobian``,
sharpfmu.beam.banded), laid out once.
"""
import numpy as np
import scipy.sparse as sp

from sharpfmu.common.rotations import quat_to_rotation
from sharpfmu.beam.banded import BorderedBand
from sharpfmu.beam.element import IntegrationPoints
from sharpfmu.beam.state import FrameState
from sharpfmu.beam.kernels import element_blocks, node_blocks

class BeamSystem:
    """Residual and tangent matrices of one BeamModel, with its DOF bookkeeping.

    ``free_flight``: frame-a velocities are unknowns (Eq. 31); otherwise they are given.
    """

    def __init__(self, model, free_flight=False):
        if free_flight and not model.clamped:
            raise ValueError("free flight needs a reference node in 'clamped' to attach frame a to")
        self.model = model
        self.free_flight = free_flight
        nn = model.nodes_per_element
        self.stiff = IntegrationPoints.gauss(model, nn - 1)
        self.inert = IntegrationPoints.gauss(model, nn)
        self.S_B = self.stiff.rotate_section(model.S)
        self.M_B = self.inert.rotate_section(model.M_cs)
        n = model.n_nodes
        self.M_lumped = np.zeros((n, 6, 6))
        for lm in model.lumped:
            self.M_lumped[lm.node] += lm.mass_matrix()
        self.n_full = 6 * n + 6
        free = np.ones(self.n_full, bool)
        for node in model.clamped:
            free[6 * node:6 * node + 6] = False
        free[6 * n:] = free_flight
        for i in (1, 3, 5):  # antisymmetric: u_y, Psi_x, Psi_z on the plane; v_y, omega_x, omega_z
            free[6 * model.plane_nodes + i] = False
            free[6 * n + i] &= not model.symmetry
        self.free = free
        self._free_nodal = np.flatnonzero(free[:6 * n])
        self.n_dof = int(free.sum())
        self._reduced = np.full(self.n_full, -1)
        self._reduced[free] = np.arange(self.n_dof)
        self._build_sparsity()

    def _build_sparsity(self):
        """Row/column indices of the element and node Jacobian blocks (COO, full numbering)."""
        m, n = self.model, self.model.n_nodes
        conn = m.connectivity
        nl = conn.shape[1] * 6
        local = (conn[:, :, None] * 6 + np.arange(6)).reshape(len(conn), nl)
        rigid = np.broadcast_to(6 * n + np.arange(6), (len(conn), 6))
        dofs_e = np.concatenate([local, rigid], axis=1)                     # (e, nl + 6)
        dofs_n = np.concatenate([np.arange(6 * n).reshape(n, 6), np.broadcast_to(6 * n + np.arange(6), (n, 6))], axis=1)
        self._dofs_e, self._dofs_n = dofs_e, dofs_n
        self._active_e, self._active_n = self.free[dofs_e], self.free[dofs_n]
        rows = np.concatenate([np.repeat(dofs_e[:, :, None], dofs_e.shape[1], 2).ravel(),
                               np.repeat(dofs_n[:, :, None], 12, 2).ravel()])
        cols = np.concatenate([np.repeat(dofs_e[:, None, :], dofs_e.shape[1], 1).ravel(),
                               np.repeat(dofs_n[:, None, :], 12, 1).ravel()])
        keep = self.free[rows] & self.free[cols]
        self._keep = keep
        # compressed-column pattern of the reduced matrix, fixed for the model: each kept block
        # entry is summed into its slot, so no sort or duplicate search at every Jacobian
        r, c = self._reduced[rows[keep]], self._reduced[cols[keep]]
        slots, self._slot = np.unique(c * self.n_dof + r, return_inverse=True)
        self._csc_indices = (slots % self.n_dof).astype(np.int32)
        self._csc_indptr = np.searchsorted(slots // self.n_dof, np.arange(self.n_dof + 1)).astype(np.int32)
        self._band = BorderedBand(r, c, self.n_dof, int(self.free[6 * self.model.n_nodes:].sum()))  # free v_a, omega_a last

    # ---- state vectors -------------------------------------------------------------
    def gravity_and_dead_loads(self, loads, quat):
        """Gravity and dead loads in a for orientation ``quat`` (a -> G): g_a (3,), F_a (n, 6)."""
        n = self.model.n_nodes
        C_aG = quat_to_rotation(quat).T
        F_a = loads.nodal("dead_a", n)
        if loads.dead_G.shape[0]:
            F_a = F_a.copy()
            F_a[:, :3] += loads.dead_G[:, :3] @ C_aG.T
            F_a[:, 3:] += loads.dead_G[:, 3:] @ C_aG.T
        return C_aG @ loads.gravity_G, F_a

    def _blocks(self, q, qd, qdd, frame, loads, coef, with_jacobian, stiffness=True):
        """Element and node residual (and Jacobian) blocks from the numba kernels (``stiffness``:
        with the internal forces)."""
        g_a, F_a = self.gravity_and_dead_loads(loads, frame.quat)
        rb = np.concatenate([frame.v_a, frame.omega_a, frame.v_a_dot, frame.omega_a_dot]).astype(float)
        st, it = self.stiff, self.inert
        coef = np.asarray(coef, dtype=float)
        res_e, jac_e = element_blocks(self.model.connectivity, st.N, st.dN_ds, st.wJ, self.S_B, st.R0p_a,
                                      it.N, it.wJ, self.M_B, q, qd, qdd, rb, g_a, coef, with_jacobian,
                                      self._active_e, stiffness)
        res_n, jac_n = node_blocks(self.M_lumped, q, qd, qdd, rb, g_a, F_a,
                                   loads.nodal("follower_B", self.model.n_nodes), coef, with_jacobian,
                                   self._active_n)
        return res_e, jac_e, res_n, jac_n

    def residual(self, q, qd, qdd, frame, loads, stiffness=True):
        """Full residual vector (n_full,) at nodal arrays (n, 6) and FrameState ``frame``
        (``stiffness``: with the internal forces)."""
        res_e, _, res_n, _ = self._blocks(q, qd, qdd, frame, loads, (0.0, 0.0, 0.0), False, stiffness)
        return self._assemble(res_e, res_n)

    def _assemble(self, res_e, res_n):
        """Full residual vector from element and node blocks."""
        out = np.bincount(self._dofs_e.ravel(), res_e.ravel(), minlength=self.n_full)
        out += np.bincount(self._dofs_n.ravel(), res_n.ravel(), minlength=self.n_full)
        return out

    def reduced_residual(self, q, qd, qdd, frame, loads):
        """Residual restricted to the free DOFs (n_dof,)."""
        return self.residual(q, qd, qdd, frame, loads)[self.free]

    def load_residuals(self, q, quat, patterns):
        """Part of the reduced residual linear in each applied load of ``patterns`` (BeamLoads),
        i.e. ``-dQ_ext`` of Eq. (31) at configuration ``q`` at rest and orientation ``quat``: the
        residual at rest without the internal forces (the inertia forces vanish at rest, what is
        left is the loads'). (n_dof, len(patterns))."""
        zero, frame = np.zeros_like(q), FrameState(quat=np.asarray(quat, float))
        cols = [self.residual(q, zero, zero, frame, p, stiffness=False)[self.free] for p in patterns]
        return np.stack(cols, axis=1) if cols else np.zeros((self.n_dof, 0))

    def jacobian(self, q, qd, qdd, frame, loads, c_q, c_qd, c_qdd):
        """Sparse d r / d x on the free DOFs for the combined perturbation
        ``(dq, dqd, dqdd) = (c_q, c_qd, c_qdd) dx`` (rigid DOFs: ``(dv, dv_dot) = (c_qd, c_qdd) dx``).

        K = jacobian(..., 1, 0, 0), C = (0, 1, 0), M = (0, 0, 1) (Eq. 32); the Newmark
        iteration matrix is (beta dt^2, gamma dt, 1).
        """
        values = self._jacobian_values(q, qd, qdd, frame, loads, c_q, c_qd, c_qdd)[1]
        data = np.bincount(self._slot, weights=values, minlength=len(self._csc_indices))
        return sp.csc_matrix((data, self._csc_indices, self._csc_indptr), shape=(self.n_dof, self.n_dof))

    def linearise(self, q, qd, qdd, frame, loads, c_q, c_qd, c_qdd):
        """``reduced_residual(...)`` and the LU factors of ``jacobian(...)`` (an object with
        ``solve(b)``; None if the residual is not finite), from one kernel evaluation; the
        Jacobian summed straight into the band + border storage of sharpfmu.beam.banded."""
        res_e, values, res_n = self._jacobian_values(q, qd, qdd, frame, loads, c_q, c_qd, c_qdd)
        r = self._assemble(res_e, res_n)[self.free]
        return r, self._band.factorise(values) if np.all(np.isfinite(r)) else None

    def _jacobian_values(self, q, qd, qdd, frame, loads, c_q, c_qd, c_qdd):
        """Element and node residual blocks and the kept Jacobian block entries (in the order of
        the fixed pattern)."""
        res_e, jac_e, res_n, jac_n = self._blocks(q, qd, qdd, frame, loads, (c_q, c_qd, c_qdd), True)
        return res_e, np.concatenate([jac_e.ravel(), jac_n.ravel()])[self._keep], res_n

    def tangent_matrices(self, q, qd, qdd, frame, loads):
        """Tangent mass, damping (gyroscopic) and stiffness matrices M, C, K of Eq. (32)."""
        args = (q, qd, qdd, frame, loads)
        return (self.jacobian(*args, 0.0, 0.0, 1.0), self.jacobian(*args, 0.0, 1.0, 0.0),
                self.jacobian(*args, 1.0, 0.0, 0.0))

    # ---- packing of the free DOFs ----------------------------------------------------
    def unpack(self, q, x):
        """Nodal array ``q`` (n, 6) with its free DOFs replaced by reduced vector ``x``, and the
        rigid part of ``x`` (zeros for a clamped structure)."""
        n_el = self._free_nodal.size
        out = q.copy()
        out.reshape(-1)[self._free_nodal] = x[:n_el]
        rigid = np.zeros(6, dtype=np.result_type(x))
        if self.free_flight:
            rigid[self.free[6 * self.model.n_nodes:]] = x[n_el:]
        return out, rigid

    def pack(self, q, rigid=np.zeros(6)):
        """Reduced vector of free DOFs from nodal (n, 6) and rigid (6,) arrays."""
        return np.concatenate([q.ravel(), rigid])[self.free]
