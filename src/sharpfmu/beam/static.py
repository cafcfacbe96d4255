"""Nonlinear static solution: Newton-Raphson with load stepping (Eq. 31 without inertia)."""

import numpy as np

from sharpfmu.beam.newton import ConvergenceError, NewtonSettings, newton
from sharpfmu.common.rotations import crv_rescale


def solve_static(system, loads, state, load_steps=1, settings=NewtonSettings(), max_halvings=8):
    """Static equilibrium of ``system`` (a BeamSystem, clamped) under ``loads``.

    The load factor goes from 0 to 1 in ``load_steps`` equal increments, halved when an
    increment fails. ``state`` gives the initial guess and the orientation of frame a
    (for gravity and loads fixed in G). Returns a new BeamState and the list of
    Newton iterations per increment.
    """
    if system.free_flight:
        raise ValueError("static solution needs a clamped structure (free_flight=False)")
    loads.check_nodes(system.model.n_nodes)
    out = state.copy()
    zero = np.zeros_like(out.q)
    frame = out.frame
    q_ref = np.concatenate([system.model.R0_a, np.zeros_like(system.model.R0_a)], axis=1)

    lam, dlam, halvings, iterations = 0.0, 1.0 / load_steps, 0, []
    while lam < 1.0 - 1e-14:
        target = min(1.0, lam + dlam)
        step_loads = loads.scaled(target)
        # |external load| measured as the residual of the undeformed structure
        scale = max(np.linalg.norm(system.reduced_residual(q_ref, zero, zero, frame, step_loads)), 1e-12)

        def residual(x):
            return system.reduced_residual(system.unpack(out.q, x)[0], zero, zero, frame, step_loads)

        def linearise(x):
            return system.linearise(system.unpack(out.q, x)[0], zero, zero, frame, step_loads, 1.0, 0.0, 0.0)

        try:
            x, it, _, _ = newton(residual, linearise, system.pack(out.q), settings, scale,
                              f"static load factor {target:.4g}")
        except ConvergenceError:
            halvings += 1
            if halvings > max_halvings:
                raise
            dlam /= 2
            continue
        q = system.unpack(out.q, x)[0]
        q[:, 3:] = crv_rescale(q[:, 3:])
        out.q = q
        lam = target
        iterations.append(it)
    return out, iterations

