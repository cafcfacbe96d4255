"""Newton-Raphson for the beam's nonlinear equations (statics and each Newmark step)."""
from dataclasses import dataclass

import numpy as np


class ConvergenceError(RuntimeError):
    """A Newton iteration did not converge; the message says where and how far it got."""


@dataclass(frozen=True)
class NewtonSettings:
    """``tol``: relative residual and increment tolerance; ``max_iter`` per solve.

    ``contraction``: in modified Newton, an iteration with a reused tangent must shrink
    the residual at least by this factor, else it is redone with the tangent rebuilt at
    the current iterate.
    """
    tol: float = 1e-9
    max_iter: int = 40
    contraction: float = 0.5

    def __post_init__(self):
        if not (self.tol > 0 and np.isfinite(self.tol)):
            raise ValueError(f"tol: must be > 0, got {self.tol}")
        if self.max_iter < 1:
            raise ValueError(f"max_iter: must be >= 1, got {self.max_iter}")
        if not (0 < self.contraction < 1):
            raise ValueError(f"contraction: must be in (0, 1), got {self.contraction}")


def newton(residual, linearise, x0, settings, scale, what, modified=False, lu=None):
    """Solve ``residual(x) = 0`` from ``x0``; returns (x, iterations, |r|/scale, lu), ``lu`` the
    factorised tangent of the last iteration.

    ``linearise(x)``: the residual at x and the LU factors of the tangent there (an object with
    ``solve``; None where the residual is not finite), from one evaluation of the kernels.
    Full Newton, or ``modified``: the factorised tangent of an earlier iterate is reused
    while each iteration shrinks the residual by ``settings.contraction``; otherwise
    that iteration is redone with the tangent rebuilt at the current iterate; ``lu``: a factorised
    tangent to start from (modified Newton, e.g. the previous time step's). Converged when
    ``|r| <= tol * scale`` or, with a fresh tangent, ``|dx| <= tol * (1 + |x|)`` (the round-off
    floor of stiff sections). Raises
    ConvergenceError on NaN, growth by 1e8 or ``max_iter`` iterations; the callers then
    cut the load increment (statics) or the time step (dynamics).
    """
    x = x0.copy()
    if lu is None:
        (r, lu), fresh = linearise(x), True
    else:
        r, fresh = residual(x), False
    rel, it = np.linalg.norm(r) / scale, 0
    while it < settings.max_iter:
        if not np.all(np.isfinite(r)):
            raise ConvergenceError(f"{what}: residual is not finite at iteration {it + 1}")
        if lu is None:
            lu, fresh = linearise(x)[1], True
        dx = lu.solve(-r)
        x_new = x + dx
        r_new = residual(x_new)
        rel_new = np.linalg.norm(r_new) / scale
        if not fresh and not rel_new <= settings.contraction * rel and rel_new > settings.tol:
            lu = None   # stale tangent too far off: redo this iteration with the tangent at x
            continue
        it += 1
        x, r, rel = x_new, r_new, rel_new
        if not np.isfinite(rel) or rel > 1e8:
            raise ConvergenceError(f"{what}: Newton iteration diverged (|r|/|f| = {rel:.3e} at iteration {it})")
        if rel <= settings.tol or (fresh and np.linalg.norm(dx) <= settings.tol * (1 + np.linalg.norm(x))):
            return x, it, rel, lu
        if not modified:
            lu = None
        fresh = False
    raise ConvergenceError(f"{what}: no convergence in {settings.max_iter} iterations (|r|/|f| = {rel:.3e})")
