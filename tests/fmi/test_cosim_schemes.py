"""The co-simulation master's coupling schemes on two coupled first-order lags (exact ODE
solution by the matrix exponential): the loose schemes converge, the strong scheme iterates
with rollback to the monolithic implicit solution."""
import numpy as np
import pytest
from scipy.linalg import expm

from sharpfmu.master.cosim import GaussSeidel, Jacobi, Link, StrongCoupling, Unit

TAU_A, TAU_B, T_END = 0.3, 0.5, 1.0


def exact_yA(t):
    """tau_A yA' = 1 - yB - yA, tau_B yB' = yA - yB, from rest."""
    A = np.array([[-1 / TAU_A, -1 / TAU_A], [1 / TAU_B, -1 / TAU_B]])
    b = np.array([1 / TAU_A, 0.0])
    x_inf = np.linalg.solve(A, -b)
    return (x_inf + expm(A * t) @ (-x_inf))[0]


def _system(lag, scheme, dt, **kw):
    a, b = Unit(lag, "A"), Unit(lag, "B")
    a.initialize(0.0, {"tau": TAU_A, "u": 1.0})
    b.initialize(0.0, {"tau": TAU_B, "u": 0.0})
    ab = Link(a, b, ("y",), ("u",))
    ba = OneMinus(b, a, ("y",), ("u",))
    cls = {"jacobi": Jacobi, "gauss-seidel": GaussSeidel, "strong": StrongCoupling}[scheme]
    s = cls([a, b], [ab, ba], **({"relaxed": ab, **kw} if scheme == "strong" else {}))
    reports, t = [], 0.0
    for _ in range(int(round(T_END / dt))):
        reports.append(s.step(t, dt))
        t += dt
    y = a.get(a.refs(["y"]))[0]
    a.close()
    b.close()
    return y, reports


class OneMinus(Link):
    """Sends 1 - y (the feedback u_A = 1 - y_B)."""

    def read(self):
        return 1.0 - super().read()


def implicit_yA(dt):
    """The monolithic solution of the two exact lag updates with inputs held at the end-of-step
    values, u_A = 1 - y_B^{n+1}, u_B = y_A^{n+1}: the fixed point strong coupling must reach."""
    eA, eB = np.exp(-dt / TAU_A), np.exp(-dt / TAU_B)
    yA = yB = 0.0
    for _ in range(int(round(T_END / dt))):
        yA = (yA * eA + (1 - eA) * (1 - yB * eB)) / (1 + (1 - eA) * (1 - eB))
        yB = yB * eB + yA * (1 - eB)
    return yA


def test_jacobi_converges_at_first_order(fmus):
    errors = [abs(_system(fmus["lag"], "jacobi", dt)[0] - exact_yA(T_END)) for dt in (0.02, 0.01)]
    assert errors[1] < 2e-3 and 1.8 < errors[0] / errors[1] < 2.2, errors


def test_gauss_seidel_converges(fmus):
    """Staggered with exact lags it happens to be second order here (measured 2.9e-6, 7.3e-7)."""
    errors = [abs(_system(fmus["lag"], "gauss-seidel", dt)[0] - exact_yA(T_END)) for dt in (0.02, 0.01)]
    assert errors[1] < 1e-5 and errors[0] / errors[1] > 1.8, errors


def test_strong_coupling_reaches_the_implicit_solution(fmus):
    y, reports = _system(fmus["lag"], "strong", 0.05, tol=1e-12, max_passes=40)
    assert y == pytest.approx(implicit_yA(0.05), abs=1e-10)
    assert all(r.residual <= 1e-12 for r in reports) and max(r.passes for r in reports) <= 15
    # one pass only is Gauss-Seidel (rollback not used)
    assert _system(fmus["lag"], "strong", 0.05, max_passes=1)[0] == _system(fmus["lag"], "gauss-seidel", 0.05)[0]
