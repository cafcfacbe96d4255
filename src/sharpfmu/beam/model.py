"""Structural model data of the geometrically-exact beam (Sec. III): geometry, sections, masses.

Frames and the rotation parameter
---------------------------------
All nodal quantities are in the body-fixed frame a. Each node carries a displacement
``R_a`` (position of the reference line) and a CRV ``Psi`` that is the rotation of the
node's triad *from its reference orientation*; in the reference configuration the node
triads are the a axes, so ``Psi = 0`` everywhere at t = 0. The cross-section frame B at
an element point is ``C^{aB} = C(Psi(s)) C_sec(s)``, with ``C_sec`` the fixed reference
section orientation (x along the reference line, y towards ``y_ref``). This is the
paper's CRV description (Eqs. 10-14) with the constant ``C_sec`` absorbed into the
section matrices (``S_B = Q S Q^T``, ``Q = diag(C_sec, C_sec)``); it lets beams of any
orientation share nodes at joints and keeps ``|Psi|`` small for wings pointing along -y.
"""
from dataclasses import dataclass, field

import numpy as np

from sharpfmu.beam.geometry import StraightLine, spaced_fractions
from sharpfmu.common.rotations import skew
from sharpfmu.common.validation import finite_array

PLANE_TOLERANCE = 1e-9  # m: a node this close to y_a = 0 lies on the symmetry plane of a half model


@dataclass(frozen=True)
class LumpedMass:
    """Point mass rigidly attached to a node (payload, engine, fuselage mass).

    ``mass`` [kg]; ``xi`` [m] offset of its centre of gravity from the node, in the node
    triad (= a axes in the reference configuration); ``J_cg`` [kg m^2] inertia tensor
    about its own cg in the same axes.
    """
    node: int
    mass: float
    xi: np.ndarray = field(default_factory=lambda: np.zeros(3))
    J_cg: np.ndarray = field(default_factory=lambda: np.zeros((3, 3)))

    def mass_matrix(self):
        """6x6 mass matrix about the node, same structure as Eq. (20)."""
        m, xi = self.mass, np.asarray(self.xi, float)
        xt = skew(xi)
        return np.block([[m * np.eye(3), -m * xt], [m * xt, np.asarray(self.J_cg, float) - m * xt @ xt]])


def section_mass_matrix(m, xi_cg, J):
    """Cross-sectional mass matrix of Eq. (20) in the section frame.

    ``m`` [kg/m], ``xi_cg`` (3,) [m] cg offset from the reference line in the section frame (x = 0),
    ``J`` [kg m] 3x3 inertia per unit length about the reference line.
    """
    xt = skew(np.asarray(xi_cg, float))
    return np.block([[m * np.eye(3), -m * xt], [m * xt, np.asarray(J, float)]])


def section_stiffness_matrix(EA, GAy, GAz, GJ, EIy, EIz):
    """Diagonal 6x6 section stiffness of Eq. (18) (strain order gamma_x,y,z, kappa_x,y,z)."""
    return np.diag([EA, GAy, GAz, GJ, EIy, EIz]).astype(float)


@dataclass(frozen=True)
class BeamModel:
    """Finite-element model of one structure made of beams sharing nodes.

    Attributes
    ----------
    R0_a : (n_nodes, 3) reference node positions in a [m].
    connectivity : (n_elem, nn) node indices of each element ordered along s; nn = 2
        (linear) or 3 (quadratic: end, mid, end).
    y_ref_a : (n_elem, nn, 3) reference direction of the section y axis at each element
        node, in a (orthogonalised against the tangent); twist enters here.
    S : (n_elem, 6, 6) section stiffness in the section frame [N, N m^2] (Eq. 18).
    M_cs : (n_elem, 6, 6) section mass matrix in the section frame (Eq. 20).
    lumped : lumped masses.
    clamped : nodes whose six DOFs are fixed to frame a (a cantilever root, or the
        reference node that frame a is attached to in free flight).
    name : label used in outputs.
    sigma_scaled : (n_elem,) bool, the elements whose torsional and bending stiffness the
        stiffness parameter sigma divides (``scaled``); None = all.
    symmetry : a half model, mirrored in the plane y_a = 0: the nodes on the plane move in it
        (u_y = 0, no rotation about x_a or z_a) and frame a moves symmetrically (v_y = 0, no roll
        or yaw rate); BeamSystem removes those DOFs (``plane_nodes``).
    """
    R0_a: np.ndarray
    connectivity: np.ndarray
    y_ref_a: np.ndarray
    S: np.ndarray
    M_cs: np.ndarray
    lumped: tuple = ()
    clamped: tuple = ()
    name: str = "beam"
    sigma_scaled: np.ndarray = None
    symmetry: bool = False

    def __post_init__(self):
        R0 = finite_array("R0_a", self.R0_a, (None, 3))
        conn = np.asarray(self.connectivity)
        if conn.ndim != 2 or conn.shape[1] not in (2, 3) or not np.issubdtype(conn.dtype, np.integer):
            raise ValueError(f"connectivity: expected an integer (n_elem, 2 or 3) array, got {conn.shape} {conn.dtype}")
        n_nodes, (n_elem, nn) = R0.shape[0], conn.shape
        if conn.min() < 0 or conn.max() >= n_nodes:
            raise ValueError(f"connectivity: node index outside 0..{n_nodes - 1}")
        if np.any([len(set(row)) != nn for row in conn]):
            raise ValueError("connectivity: an element uses the same node twice")
        y_ref = finite_array("y_ref_a", self.y_ref_a, (n_elem, nn, 3))
        S = finite_array("S", self.S, (n_elem, 6, 6))
        M_cs = finite_array("M_cs", self.M_cs, (n_elem, 6, 6))
        for e in range(n_elem):
            if not np.allclose(S[e], S[e].T, rtol=1e-10, atol=0):
                raise ValueError(f"S[{e}]: section stiffness matrix is not symmetric")
            if np.linalg.eigvalsh(S[e]).min() <= 0:
                raise ValueError(f"S[{e}]: section stiffness matrix is not positive definite (negative or zero stiffness)")
            if np.linalg.eigvalsh(0.5 * (M_cs[e] + M_cs[e].T)).min() < 0 or M_cs[e, 0, 0] < 0:
                raise ValueError(f"M_cs[{e}]: section mass matrix has negative mass or inertia")
        lengths = np.linalg.norm(R0[conn[:, -1]] - R0[conn[:, 0]], axis=1)
        if np.any(lengths <= 0):
            raise ValueError(f"connectivity: element {int(np.argmin(lengths))} has zero length")
        for lm in self.lumped:
            if not 0 <= lm.node < n_nodes:
                raise ValueError(f"lumped mass at node {lm.node}: no such node")
            if lm.mass < 0 or not np.isfinite(lm.mass):
                raise ValueError(f"lumped mass at node {lm.node}: mass must be finite and >= 0")
            finite_array(f"lumped mass at node {lm.node}: xi", lm.xi, (3,))
            J = finite_array(f"lumped mass at node {lm.node}: J_cg", lm.J_cg, (3, 3))
            if np.linalg.eigvalsh(0.5 * (J + J.T)).min() < -1e-12 * max(1.0, abs(J).max()):
                raise ValueError(f"lumped mass at node {lm.node}: J_cg is not positive semi-definite")
        for n in self.clamped:
            if not 0 <= n < n_nodes:
                raise ValueError(f"clamped node {n}: no such node")
        used = np.zeros(n_nodes, bool)
        used[conn.ravel()] = True
        if not used.all():
            raise ValueError(f"node {int(np.argmin(used))} belongs to no element")
        for name, val in (("R0_a", R0), ("y_ref_a", y_ref), ("S", S), ("M_cs", M_cs)):
            object.__setattr__(self, name, val)
        object.__setattr__(self, "connectivity", conn.astype(np.int64))
        object.__setattr__(self, "clamped", tuple(int(n) for n in self.clamped))
        object.__setattr__(self, "lumped", tuple(self.lumped))
        mask = np.ones(n_elem, bool) if self.sigma_scaled is None else np.asarray(self.sigma_scaled)
        if mask.shape != (n_elem,) or mask.dtype != bool:
            raise ValueError(f"sigma_scaled: expected {n_elem} booleans, got {mask.shape} {mask.dtype}")
        object.__setattr__(self, "sigma_scaled", mask)

    @property
    def n_nodes(self):
        return self.R0_a.shape[0]

    @property
    def plane_nodes(self):
        """Nodes on the symmetry plane y_a = 0 of a half model (``symmetry``), else none."""
        if not self.symmetry:
            return np.zeros(0, dtype=np.int64)
        return np.flatnonzero(np.abs(self.R0_a[:, 1]) <= PLANE_TOLERANCE)

    @property
    def n_elem(self):
        return self.connectivity.shape[0]

    @property
    def nodes_per_element(self):
        return self.connectivity.shape[1]

    def scaled(self, sigma):
        """The same model with the flexibility parameter sigma of Table 4 applied: in the
        ``sigma_scaled`` elements the torsional and bending stiffness (the moment block of S)
        is divided by sigma, ``S -> D S D`` with ``D = diag(1, 1, 1, s, s, s)``,
        ``s = sigma^-1/2`` (axial and shear stiffness unchanged, S stays positive definite)."""
        if not (np.isfinite(sigma) and sigma > 0):
            raise ValueError(f"sigma: stiffness scale must be finite and > 0, got {sigma}")
        from dataclasses import replace
        d = np.r_[np.ones(3), np.full(3, sigma ** -0.5)]
        S = self.S.copy()
        S[self.sigma_scaled] = d[:, None] * S[self.sigma_scaled] * d[None, :]
        return replace(self, S=S)


def straight_beam(start_a, end_a, n_elem, nodes_per_element, S, M_cs, y_ref_a=(0.0, 1.0, 0.0),
                  first_node=0):
    """Nodes and element arrays of a straight uniform beam from ``start_a`` to ``end_a``.

    Returns ``(R0_a, connectivity, y_ref_a, S, M_cs)`` with node numbering starting at
    ``first_node`` (the start node included), ready to concatenate into a BeamModel.
    """
    line = StraightLine(np.asarray(start_a, float), np.asarray(end_a, float))
    return line_beam(line, spaced_fractions(n_elem, nodes_per_element), nodes_per_element, S, M_cs, y_ref_a,
                     first_node)


def line_beam(line, fractions, nodes_per_element, S, M_cs, y_ref_a=(0.0, 1.0, 0.0), first_node=0):
    """Nodes and element arrays of a uniform beam on a reference ``line`` (sharpfmu.beam.geometry:
    straight or circular arc) with its nodes at ``fractions`` of the length.

    Returns ``(R0_a, connectivity, y_ref_a, S, M_cs)`` as straight_beam.
    """
    nn = nodes_per_element
    n_elem = (len(fractions) - 1) // (nn - 1)
    R0 = line.at(fractions)
    conn = np.array([[first_node + e * (nn - 1) + k for k in range(nn)] for e in range(n_elem)], dtype=np.int64)
    y = np.broadcast_to(np.asarray(y_ref_a, float), (n_elem, nn, 3)).copy()
    return R0, conn, y, np.broadcast_to(S, (n_elem, 6, 6)).copy(), np.broadcast_to(M_cs, (n_elem, 6, 6)).copy()
