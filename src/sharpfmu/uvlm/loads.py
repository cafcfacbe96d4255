"""Panel loads of the vortex-ring lattice, Eqs. (7)-(9) (Katz & Plotkin Sec. 13.12).

For ring k = (i, j) with unit normal n, chordwise and spanwise unit tangents tau_i,
tau_j, leading-segment length db, panel chord dc and area dS:

    P_k = rho [ (Q . tau_i) (G_ij - G_i-1,j) db + (Q . tau_j) dG_j dc + dPhi/dt dS ]
    L_k = P_k cos(alpha_k)                                    (Eq. 7)
    D_k = rho [ -(q* . e_L) (G_ij - G_i-1,j) db + dPhi/dt dS sin(alpha_k) ]   (Eq. 8)

dPhi/dt = 0.75 dG_ij/dt + 0.25 dG_i-1,j/dt is the potential jump of the lattice
averaged over the panel (the ring's leading segment lies at the panel quarter chord,
so a quarter of the panel carries the upstream ring's strength); using dG_ij/dt alone
integrates the jump over the rings, which reach a quarter panel past the trailing edge,
and over-predicts the non-circulatory lift by O(1/M).

Q is the kinematic (free stream + gust - surface motion) plus wake-induced velocity at
the collocation point, q* the velocity induced there by the wake, the streamwise bound
segments and the trailing-edge segment (Eq. 9). dG_j weights the two side segments of
the ring (the full net circulation on a tip side, half on a side shared with a
neighbour), so the lateral term is symmetric in the span direction. D acts along the
local kinematic velocity e_D, L along e_L, the part of n normal to e_D; alpha_k is the
angle between the panel and e_D. Positive Gamma gives force along n.
"""
import numpy as np

from sharpfmu.uvlm.lattice import vector_norm


def panel_frames(X, ring):
    """Tangents tau_i, tau_j (M, N, 3), db, dc (M, N), force points (M, N, 3) of a surface.

    X: geometric corners, ring: ring corners (M+1, N+1, 3), same frame. The force point
    is the middle of the ring's leading segment (Sec. IV.B).
    """
    le = 0.5 * (X[:-1, :-1] + X[:-1, 1:])
    te = 0.5 * (X[1:, :-1] + X[1:, 1:])
    chord = te - le
    dc = np.linalg.norm(chord, axis=-1)
    seg = ring[:-1, 1:] - ring[:-1, :-1]
    db = np.linalg.norm(seg, axis=-1)
    return chord / dc[..., None], seg / db[..., None], db, dc, 0.5 * (ring[:-1, 1:] + ring[:-1, :-1])


def _side_circulation(Gamma):
    """Net circulation dG_j of the side segments weighted onto each ring (M, N)."""
    M, N = Gamma.shape
    padded = np.concatenate([np.zeros((M, 1)), Gamma, np.zeros((M, 1))], axis=1)
    jump = padded[:, 1:] - padded[:, :-1]          # (M, N+1), side j: G_j - G_j-1
    w = np.full(N + 1, 0.5)
    w[0] = w[-1] = 1.0
    return w[:-1] * jump[:, :-1] + w[1:] * jump[:, 1:]


def panel_forces(rho, n, area, tau_i, tau_j, db, dc, Gamma, Gamma_dot, Q, q_star, V_kin):
    """Force (M, N, 3) [N] on every ring, in the frame of the vector inputs (Eqs. 7-9, 35).

    Gamma, Gamma_dot (M, N) [m^2/s, m^2/s^2]; Q, q_star, V_kin (M, N, 3) [m/s]. Analytic in
    its arguments, so the linear model (linear.py) differentiates it by complex step.
    """
    dG_i = Gamma - np.concatenate([np.zeros((1, Gamma.shape[1])), Gamma[:-1]], axis=0)
    dG_j = _side_circulation(Gamma)
    speed = vector_norm(V_kin)
    moving = np.real(speed) > 0
    e_D = np.where(moving[..., None], V_kin / np.where(moving, speed, 1.0)[..., None], 0.0)
    sin_a = np.sum(n * e_D, axis=-1)
    normal_part = n - sin_a[..., None] * e_D
    cos_a = vector_norm(normal_part)
    e_L = normal_part / np.where(np.real(cos_a) > 0, cos_a, 1.0)[..., None]
    Gamma_dot_up = np.concatenate([np.zeros((1, Gamma.shape[1])), Gamma_dot[:-1]], axis=0)
    unsteady = (0.75 * Gamma_dot + 0.25 * Gamma_dot_up) * area
    P = rho * (np.sum(Q * tau_i, axis=-1) * dG_i * db + np.sum(Q * tau_j, axis=-1) * dG_j * dc + unsteady)
    L = P * cos_a
    D = rho * (-np.sum(q_star * e_L, axis=-1) * dG_i * db + unsteady * sin_a)
    return L[..., None] * e_L + D[..., None] * e_D
