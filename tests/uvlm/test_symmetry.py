"""Half models (UVLMParams.symmetry): the half wing with its mirror image against the full wing.

Reference: the full model of the same symmetric wing, whose flow is symmetric about y = 0: the
half model must reproduce its circulation on y >= 0, its nodal loads (the root node's are the
sum of both sides'), resultants and coefficients to round-off. Every check compares numbers of
two independent lattices (the full one has no images, twice the unknowns and its own wake).
"""
import numpy as np
import pytest

from sharpfmu.uvlm import UVLM, Gust, UVLMInputs, UVLMParams, rectangular_surface
from sharpfmu.uvlm.symmetry import reflect

RTOL = 1e-10
M, N_HALF, AR, V = 4, 4, 8.0, 10.0
DT = 1.0 / (M * V)


def wing(half, **settings):
    """AR 8 flat plate, chord 1, M = 4; the full wing has 2 N_HALF spanwise panels, its lines at the
    mirror images of the half's (bit-exact), the half the N_HALF lines at y >= 0."""
    y = np.linspace(0.0, AR / 2, N_HALF + 1)
    y = y if half else np.concatenate([-y[:0:-1], y])
    R0_a = np.zeros((y.size, 3))
    R0_a[:, 1] = y
    surface = rectangular_surface("wing", np.arange(y.size), 1.0, M, elastic_axis=0.25)
    settings.setdefault("alpha", np.radians(5.0))
    return UVLMParams(surfaces=(surface,), R0_a=R0_a, V_inf=V, symmetry=half, **settings)


def assert_same(full, half):
    """Half-model outputs equal the full model's: circulation of the right half, nodal loads of its
    nodes (root: the half's plus its image), resultants, coefficients."""
    scale = lambda x: np.abs(x).max()  # noqa: E731
    G_full = full.Gamma_b.reshape(M, 2 * N_HALF)[:, N_HALF:].ravel()
    assert np.abs(half.Gamma_b - G_full).max() <= RTOL * scale(G_full)
    F, Mn = full.F_a[N_HALF:].copy(), full.M_a[N_HALF:].copy()
    F_root, M_root = half.F_a[0] + reflect(half.F_a[0]), half.M_a[0] - reflect(half.M_a[0])
    assert np.abs(F[0] - F_root).max() <= RTOL * scale(full.F_a)
    assert np.abs(Mn[0] - M_root).max() <= RTOL * scale(full.M_a)
    assert np.abs(F[1:] - half.F_a[1:]).max() <= RTOL * scale(full.F_a)
    assert np.abs(Mn[1:] - half.M_a[1:]).max() <= RTOL * scale(full.M_a)
    for name in ("F_total_a", "M_total_a", "F_total_G", "M_total_G"):
        f, h = getattr(full, name), getattr(half, name)
        assert np.abs(f - h).max() <= RTOL * scale(f), name
    for name in ("CL", "CDi", "CM"):
        f, h = getattr(full, name), getattr(half, name)
        assert abs(h[0] - f[0]) <= RTOL * abs(f[0]), name
    assert half.CY[0] == 0.0 and abs(full.CY[0]) <= RTOL * abs(full.CL[0])
    assert abs(half.Gamma_w_total - full.Gamma_w_total) <= RTOL * max(1.0, abs(full.Gamma_w_total))


@pytest.mark.parametrize("settings", [dict(wake_rows=20), dict(wake_rows=20, steady_wake="semi_infinite"),
                                      dict(wake_rows=8, free_wake=True)],
                         ids=["finite", "semi_infinite", "free_wake"])
def test_steady_half_equals_full(settings):
    """Steady solution (A_b + A_w E, images of bound and wake rings; the free wake relaxed with the
    images' velocities) and its Kutta-Joukowski loads, CL, CDi."""
    out = []
    for half in (False, True):
        p = wing(half, **settings)
        inputs = UVLMInputs.at_rest(p)
        out.append(UVLM(p, inputs).solve_steady(inputs, DT))
    assert_same(*out)
    assert out[1].CL[0] > 0.3 and out[1].CDi[0] > 0  # a lifting wing, not a trivial zero


def pitching(params, t):
    """Symmetric frame motion: pitch 2 deg sin(4 t) about y_a and plunge 0.05 sin(4 t) along z_G."""
    theta, theta_dot = np.radians(2) * np.sin(4 * t), np.radians(2) * 4 * np.cos(4 * t)
    h_dot = 0.05 * 4 * np.cos(4 * t)
    C_aG = np.array([[np.cos(theta), 0, -np.sin(theta)], [0, 1, 0], [np.sin(theta), 0, np.cos(theta)]])
    return UVLMInputs.at_rest(params, quat=np.array([np.cos(theta / 2), 0.0, np.sin(theta / 2), 0.0]),
                              p_G=np.array([0.0, 0.0, 0.05 * np.sin(4 * t)]), v_a=C_aG @ [0.0, 0.0, h_dot],
                              omega_a=np.array([0.0, theta_dot, 0.0]))


@pytest.mark.parametrize("free_wake", [False, True], ids=["prescribed_wake", "free_wake"])
def test_unsteady_half_equals_full(free_wake):
    """Impulsive start of the pitching and plunging wing under a 1-cos gust, 6 steps: wake shedding,
    convection (free: with the images' induced velocities), dGamma/dt, loads."""
    gust = Gust(kind="1-cos", length=2.0, amplitude=0.5, x0=-0.5)
    models, params = [], []
    for half in (False, True):
        p = wing(half, wake_rows=6, free_wake=free_wake, gust=gust)
        params.append(p)
        models.append(UVLM(p, pitching(p, 0.0)))
    for k in range(6):
        full, half = (m.step(k * DT, DT, pitching(p, (k + 1) * DT)) for m, p in zip(models, params))
        assert_same(full, half)
    w_full, w_half = models[0].state.wakes[0], models[1].state.wakes[0]
    X = w_full.X_G[:, N_HALF:]
    assert np.abs(X - w_half.X_G).max() <= RTOL * np.abs(X).max()


def test_asymmetric_input_and_lattice_refused():
    p = wing(True)
    model = UVLM(p, UVLMInputs.at_rest(p))
    for name, value in (("omega_a", [0.1, 0, 0]), ("quat", [np.cos(0.1), 0, 0, np.sin(0.1)]),
                        ("p_G", [0, 0.2, 0]), ("v_gust_G", [0, 1.0, 0])):
        with pytest.raises(ValueError, match=name):
            model.step(0.0, DT, UVLMInputs.at_rest(p, **{name: np.array(value)}))
    R_a = p.R0_a - [0.0, 0.1, 0.0]
    with pytest.raises(ValueError, match="R_a"):
        model.step(0.0, DT, UVLMInputs.at_rest(p, R_a=R_a))


@pytest.mark.parametrize("change, match", [
    (dict(beta=0.01), "beta"), (dict(load_form="pressure"), "load_form"),
    (dict(gust=Gust(direction_G=(0.0, 1.0, 0.0))), "gust direction_G"),
    (dict(ref_point_a=np.array([0.0, 1.0, 0.0])), "ref_point_a"),
    (dict(R0_a="shifted"), "reaches y_a"), (dict(R0_a="fin"), "in the symmetry plane")])
def test_bad_half_model_named(change, match):
    p = wing(True)
    if change.get("R0_a") == "shifted":
        change["R0_a"] = p.R0_a - [0.0, 1.0, 0.0]
    elif change.get("R0_a") == "fin":  # the lines along z on y = 0: a fin in the plane
        change["R0_a"] = p.R0_a[:, [0, 2, 1]]
    with pytest.raises(ValueError, match=match):
        UVLMParams(**{**p.__dict__, **change}).validate()


def test_the_fmu_document_carries_the_half_model(tmp_path):
    """The uvlm FMU reads the key from its document (uvlm.io): a half model's round trip keeps it."""
    from sharpfmu.uvlm import UVLMDocument, io
    doc = UVLMDocument(name="half", params=wing(True), step_size=DT)
    io.write(doc, tmp_path / "uvlm.json")
    assert io.read(tmp_path / "uvlm.json").params.symmetry is True
