"""Natural frequencies of uniform beams against Euler-Bernoulli theory, converging with refinement."""
import numpy as np
import pytest

from sharpfmu.beam.assembly import BeamSystem
from sharpfmu.beam.modal import modal_analysis
from sharpfmu.beam.state import BeamState

# Euler-Bernoulli eigenvalues beta_n L (e.g. Blevins, Formulas for Natural Frequency and Mode Shape, Table 8-1)
CANTILEVER = np.array([1.87510407, 4.69409113, 7.85475744])
FREE_FREE = np.array([4.73004074, 7.85320462, 10.99560784])


def _bending_z(modes, k):
    """First k circular frequencies of modes that bend in the x-z plane (w and Psi_y only)."""
    out = []
    for w, sh in zip(modes.omega, modes.shapes):
        amp = np.abs(sh).max(axis=0)
        if amp[2] + amp[4] > 10 * (amp[0] + amp[1] + amp[3] + amp[5]) and w > 1e-3:
            out.append(w)
    return np.array(out[:k])


@pytest.mark.parametrize("nn", [2, 3])
@pytest.mark.parametrize("clamped, beta_L", [((0,), CANTILEVER), ((), FREE_FREE)], ids=["cantilever", "free-free"])
def test_bending_frequencies_converge_to_euler_bernoulli(make_beam, nn, clamped, beta_L):
    L, EI, m = 16.0, 2e4, 0.75
    ref = beta_L ** 2 * np.sqrt(EI / (m * L ** 4))
    errors = []
    for n_elem in (8, 16, 32):
        model = make_beam(L=L, n_elem=n_elem, nn=nn, EI_y=EI, EI_z=4e6, GA=1e8, EA=1e8, m=m,
                          J=(0.1, 1e-5, 1e-5), clamped=clamped)
        modes = modal_analysis(BeamSystem(model), BeamState.reference(model), n_modes=30)
        errors.append(np.abs(_bending_z(modes, 3) / ref - 1))
    errors = np.array(errors)
    assert errors[-1].max() < (2e-2 if nn == 2 else 1e-4), errors
    # converges under refinement down to the shear/rotary-inertia difference between this
    # Timoshenko-type beam and Euler-Bernoulli theory (~1e-5 here)
    assert np.all(errors[-1] < np.maximum(errors[0] / 3, 3e-5)), errors


def test_free_free_has_six_rigid_body_modes(make_beam):
    model = make_beam(n_elem=8, clamped=(), EA=1e8, GA=1e8)
    modes = modal_analysis(BeamSystem(model), BeamState.reference(model), n_modes=8)
    assert np.sum(modes.omega < 1e-3 * modes.omega[-1]) == 6


def test_rotating_cantilever_flap_frequency_southwell(make_beam):
    """A uniform cantilever spinning at Omega about z_a (rotor in the x-y plane, no hub)
    stiffens in flap: omega_1^2 = omega_0^2 + K_s Omega^2 with Southwell coefficient
    K_s = 1.1933 for the first flap mode (Wright, Smith, Thresher & Wang, J. Appl. Mech. 1982).
    Measured: 1.1929 at Omega = 0.28 omega_0, 1.1888 at 0.57 omega_0 (Southwell's form is
    exact only for slow rotation)."""
    from sharpfmu.beam.loads import BeamLoads
    from sharpfmu.beam.state import FrameState
    from sharpfmu.beam.static import solve_static
    L, EI, m = 10.0, 1e4, 1.0
    # thin section (rotary inertia ~ 0): the reference is a string-like Euler-Bernoulli blade
    model = make_beam(L=L, n_elem=24, nn=3, EI_y=EI, EI_z=1e8, EA=1e9, GA=1e9, m=m, J=(1e-5, 1e-5, 1e-5))
    system = BeamSystem(model)
    omega0 = _bending_z(modal_analysis(system, BeamState.reference(model), n_modes=12), 1)[0]
    assert omega0 == pytest.approx(CANTILEVER[0] ** 2 * np.sqrt(EI / (m * L ** 4)), rel=1e-4)
    for Omega in (1.0, 2.0):
        frame = FrameState(omega_a=np.array([0.0, 0.0, Omega]))
        st, _ = solve_static(system, BeamLoads(), BeamState.reference(model, frame))
        modes = modal_analysis(system, st, n_modes=12)
        flap = _bending_z(modes, 1)[0]
        K_s = (flap ** 2 - omega0 ** 2) / Omega ** 2
        assert K_s == pytest.approx(1.1933, rel=5e-3), (Omega, K_s)
