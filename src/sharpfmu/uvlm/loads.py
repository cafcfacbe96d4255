"""Loads of the vortex-ring lattice in two forms (``UVLMParams.load_form``).

'kutta_joukowski' (default; Simpson, Palacios & Murua, "Induced-drag calculations in the
unsteady vortex lattice method", J. Aircraft 50(4), 2013): the steady force on every bound
vortex segment, F = rho Gamma_s (V x dl), with V the local velocity at the segment midpoint
(free stream + gust - lattice motion + the velocity induced by all bound and wake segments,
the segment's own excluded: kernels.py gives zero on a segment's line) and Gamma_s the net
circulation of the segment (the difference of the two rings it separates); plus the
unsteady term rho dPhi/dt dS n on every panel. The trailing-edge segment of the last ring
lies a quarter panel behind the trailing edge, in the wake: like the wake, it carries no
force (in steady flow its net circulation, Gamma_(M-1) minus the shed ring's, is zero).
Because the induced velocity is taken on the bound vortices themselves, the near-field
induced drag matches the far-field (Trefftz-plane) value already on one chordwise panel.

'pressure' (Eqs. 7-9 in Katz & Plotkin Sec. 13.12 form): for ring k = (i, j) with unit
normal n, chordwise and spanwise unit tangents tau_i, tau_j, leading-segment length db,
panel chord dc and area dS:

    P_k = rho [ (Q . tau_i) (G_ij - G_i-1,j) db + (Q . tau_j) dG_j dc + dPhi/dt dS ]
    L_k = P_k cos(alpha_k)                                    (Eq. 7)
    D_k = rho [ -(q* . e_L) (G_ij - G_i-1,j) db + dPhi/dt dS sin(alpha_k) ]   (Eq. 8)

Q is the kinematic (free stream + gust - surface motion) plus wake-induced velocity at
the collocation point, q* the velocity induced there by the wake, the streamwise bound
segments and the trailing-edge segment (Eq. 9). dG_j weights the two side segments of
the ring (the full net circulation on a tip side, half on a side shared with a
neighbour), so the lateral term is symmetric in the span direction. D acts along the
local kinematic velocity e_D, L along e_L, the part of n normal to e_D; alpha_k is the
angle between the panel and e_D. The downwash at the 3/4-chord collocation point instead
of the bound vortex over-predicts the induced drag on coarse chordwise lattices (+40 % at
one chordwise panel, docs/uvlm.md).

Both forms: dPhi/dt = 0.75 dG_ij/dt + 0.25 dG_i-1,j/dt is the potential jump of the
lattice averaged over the panel (the ring's leading segment lies at the panel quarter
chord, so a quarter of the panel carries the upstream ring's strength); using dG_ij/dt
alone integrates the jump over the rings, which reach a quarter panel past the trailing
edge, and over-predicts the non-circulatory lift by O(1/M). Positive Gamma gives force
along n. Every function is analytic in its arguments, so the linear model (linear.py)
differentiates them by complex step.
"""
import numpy as np

from sharpfmu.uvlm.lattice import cross, vector_norm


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


def _upstream(values):
    """values of the ring ahead (M, N, ...): row i-1, zero ahead of the leading edge."""
    return np.concatenate([np.zeros_like(values[:1]), values[:-1]], axis=0)


def unsteady_forces(rho, n, area, Gamma_dot):
    """rho dPhi/dt dS n (M, N, 3) [N]: the potential-jump rate over each panel (module docstring)."""
    return rho * ((0.75 * Gamma_dot + 0.25 * _upstream(Gamma_dot)) * area)[..., None] * n


def bound_segments(ring):
    """Midpoints and vectors dl of the bound segments that carry force, (M, N, 3) spanwise (the
    ring leading segments, along +j; midpoint = the panel's force point) and (M, N+1, 3) chordwise
    (along +i, on spanwise line j), from ring corners (M+1, N+1, 3)."""
    return (0.5 * (ring[:-1, 1:] + ring[:-1, :-1]), ring[:-1, 1:] - ring[:-1, :-1],
            0.5 * (ring[1:] + ring[:-1]), ring[1:] - ring[:-1])


def kutta_joukowski_forces(rho, n, area, dl_span, dl_chord, Gamma, Gamma_dot, V_span, V_chord):
    """Forces [N] on the spanwise segments plus the panels' unsteady term (M, N, 3) and on the
    chordwise segments (M, N+1, 3): rho Gamma_s (V x dl) with the net circulations
    Gamma_ij - Gamma_i-1,j (spanwise, +j) and Gamma_i,j-1 - Gamma_ij (chordwise, +i; zero outside
    the surface). dl (segments, from ``bound_segments``) [m]; V_span, V_chord [m/s] the local
    velocities at their midpoints; Gamma, Gamma_dot (M, N); n, area of the panels."""
    zero = np.zeros_like(Gamma[:, :1])
    G_span = Gamma - _upstream(Gamma)
    G_chord = np.concatenate([zero, Gamma], axis=1) - np.concatenate([Gamma, zero], axis=1)
    return (rho * G_span[..., None] * cross(V_span, dl_span) + unsteady_forces(rho, n, area, Gamma_dot),
            rho * G_chord[..., None] * cross(V_chord, dl_chord))


def _side_weights(N):
    """Share of each of the N+1 spanwise lines in the panels on its two sides: 1/2 each, all at a tip."""
    w = np.full(N + 1, 0.5)
    w[0] = w[-1] = 1.0
    return w


def panel_share(F_panel, F_line=None):
    """Force per panel (M, N, 3): its own, plus half of each chordwise segment on its two sides (all of a
    tip's)."""
    if F_line is None:
        return F_panel
    w = _side_weights(F_panel.shape[1])[:, None]
    return F_panel + w[:-1] * F_line[:, :-1] + w[1:] * F_line[:, 1:]


def _side_circulation(Gamma):
    """Net circulation dG_j of the side segments weighted onto each ring (M, N)."""
    M, N = Gamma.shape
    padded = np.concatenate([np.zeros((M, 1)), Gamma, np.zeros((M, 1))], axis=1)
    jump = padded[:, 1:] - padded[:, :-1]          # (M, N+1), side j: G_j - G_j-1
    w = _side_weights(N)
    return w[:-1] * jump[:, :-1] + w[1:] * jump[:, 1:]


def panel_forces(rho, n, area, tau_i, tau_j, db, dc, Gamma, Gamma_dot, Q, q_star, V_kin):
    """Pressure form: force (M, N, 3) [N] on every ring, in the frame of the vector inputs
    (Eqs. 7-9, 35). Gamma, Gamma_dot (M, N) [m^2/s, m^2/s^2]; Q, q_star, V_kin (M, N, 3) [m/s].
    """
    dG_i = Gamma - _upstream(Gamma)
    dG_j = _side_circulation(Gamma)
    speed = vector_norm(V_kin)
    moving = np.real(speed) > 0
    e_D = np.where(moving[..., None], V_kin / np.where(moving, speed, 1.0)[..., None], 0.0)
    sin_a = np.sum(n * e_D, axis=-1)
    normal_part = n - sin_a[..., None] * e_D
    cos_a = vector_norm(normal_part)
    e_L = normal_part / np.where(np.real(cos_a) > 0, cos_a, 1.0)[..., None]
    P = rho * (np.sum(Q * tau_i, axis=-1) * dG_i * db + np.sum(Q * tau_j, axis=-1) * dG_j * dc)
    L = P * cos_a
    D = -rho * np.sum(q_star * e_L, axis=-1) * dG_i * db
    # the unsteady term rho dPhi/dt dS acts along n = cos_a e_L + sin_a e_D
    return L[..., None] * e_L + D[..., None] * e_D + unsteady_forces(rho, n, area, Gamma_dot)
