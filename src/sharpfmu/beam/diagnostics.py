"""Integral quantities of a beam state: total momenta (Eq. 26), kinetic and strain energy."""
import numpy as np

from sharpfmu.beam.element import strains_B
from sharpfmu.common.rotations import crv_equivalent_near, quat_to_rotation, section_velocities


def unwrap_element_crv(Psi):
    """Element CRVs (p, e, nn, 3) made continuous across |Psi| = pi (as the kernels do)."""
    return np.concatenate([Psi[..., :1, :], crv_equivalent_near(Psi[..., 1:, :], Psi[..., :1, :])], axis=-2)


def element_strains(stiff, q):
    """Strains ``[gamma; kappa]`` (Eqs. 10-12, ``element.strains_B``) at the reduced points, (p, e, g, 6)."""
    R, Psi = q[..., :3], unwrap_element_crv(q[..., 3:])
    Psi_g = np.einsum("gn,penk->pegk", stiff.N, Psi)
    Psi_p = np.einsum("egn,penk->pegk", stiff.dN_ds, Psi)
    R_p = np.einsum("egn,penk->pegk", stiff.dN_ds, R)
    return np.concatenate(strains_B(Psi_g, Psi_p, R_p, stiff.R0p_a), axis=-1)


def _points(system, state):
    """Velocities (Eq. 14) and 6x6 mass at every inertia point and lumped mass, with weights."""
    s, conn = system, system.model.connectivity
    q, qd = state.q[None, conn], state.qd[None, conn]
    R, Psi = q[..., :3], unwrap_element_crv(q[..., 3:])
    interp = lambda X: np.einsum("gn,penk->pegk", s.inert.N, X)[0].reshape(-1, 3)  # noqa: E731
    w = np.concatenate([s.inert.wJ.ravel(), np.ones(system.model.n_nodes)])
    M = np.concatenate([s.M_B.reshape(-1, 6, 6), s.M_lumped])
    R_pts = np.concatenate([interp(R), state.q[:, :3]])
    Psi_pts = np.concatenate([interp(Psi), state.q[:, 3:]])
    Rd = np.concatenate([interp(qd[..., :3]), state.qd[:, :3]])
    Psid = np.concatenate([interp(qd[..., 3:]), state.qd[:, 3:]])
    C_aB, _, V_B, Omega_B = section_velocities(Psi_pts, R_pts, Rd, Psid, state.frame.v_a, state.frame.omega_a)
    return w, M, R_pts, C_aB, V_B, Omega_B


def momenta_a(system, state):
    """Total linear momentum ``P_a`` and angular momentum ``H_a`` about the origin of a (Eq. 26)."""
    w, M, R, C_aB, V, Omega = _points(system, state)
    PH = np.einsum("kij,kj->ki", M, np.concatenate([V, Omega], axis=1))
    P_a = np.einsum("kij,kj->ki", C_aB, PH[:, :3])
    H_a = np.cross(R, P_a) + np.einsum("kij,kj->ki", C_aB, PH[:, 3:])
    return (w[:, None] * P_a).sum(0), (w[:, None] * H_a).sum(0)


def momenta_G(system, state):
    """Linear momentum and angular momentum about the origin of G, in G components."""
    P_a, H_a = momenta_a(system, state)
    C_Ga = quat_to_rotation(state.frame.quat)
    P_G = C_Ga @ P_a
    return P_G, C_Ga @ H_a + np.cross(state.p_G, P_G)


def kinetic_energy(system, state):
    """``1/2 sum w [V; Omega]^T M [V; Omega]`` over the sections and lumped masses [J]."""
    w, M, _, _, V, Omega = _points(system, state)
    x = np.concatenate([V, Omega], axis=1)
    return 0.5 * float(np.sum(w * np.einsum("ki,kij,kj->k", x, M, x)))


def strain_energy(system, state):
    """``1/2 int [gamma; kappa]^T S [gamma; kappa] ds`` (Eqs. 10-12, 18) [J]."""
    strain = element_strains(system.stiff, state.q[None, system.model.connectivity])[0]
    return 0.5 * float(np.sum(system.stiff.wJ * np.einsum("egi,egij,egj->eg", strain, system.S_B, strain)))
