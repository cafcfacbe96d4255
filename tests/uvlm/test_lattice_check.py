"""A lattice that crosses itself is refused (sharpfmu.uvlm.lattice.check_geometry); a smooth
deformed lattice (cosine spacing, twist, camber, flap) is accepted."""
from types import SimpleNamespace

import numpy as np
import pytest

from sharpfmu.uvlm import UVLM, UVLMInputs, UVLMParams, rectangular_surface
from sharpfmu.uvlm.lattice import check_geometry, panel_normals_and_areas

from wings import rectangular_wing


def test_spanwise_fold_is_refused():
    params = rectangular_wing(4, 4, 8, wake_rows=4)
    R = params.R0_a.copy()
    R[3, 1] = R[2, 1] - 0.5 * (R[3, 1] - R[2, 1])  # node 3 moved back past node 2
    with pytest.raises(ValueError, match=r"fold .* at \(chordwise, spanwise\) \[\[0, 1\]"):
        UVLM(params, UVLMInputs.at_rest(params, R_a=R))


def test_crossed_panel_is_refused():
    """A planar bow-tie: the edges (0,0)-(0,1) and (1,0)-(1,1) cross, the diagonals do not."""
    X_a = np.array([[[0.0, 0.0, 0.0], [1.5, 1.0, 0.0]], [[1.0, 0.0, 0.0], [0.2, 1.2, 0.0]]])
    assert panel_normals_and_areas(X_a)[1][0, 0] > 0.1  # not caught as zero area
    with pytest.raises(ValueError, match=r"non-convex or self-crossing shape at \(chordwise, spanwise\) \[\[0, 0\]\]"):
        check_geometry(SimpleNamespace(name="w"), SimpleNamespace(X_a=X_a))


def test_smooth_lattice_is_accepted():
    N = 8
    R0 = np.zeros((N + 1, 3))
    R0[:, 1] = np.linspace(-2.0, 2.0, N + 1)
    R0[:, 2] = 0.3 * R0[:, 1] ** 2  # strong dihedral
    wing = rectangular_surface("w", np.arange(N + 1), np.linspace(1.0, 0.4, N + 1), 6, spacing="cosine",
                               camber=lambda x: 0.05 * 4 * x * (1 - x), twist=np.linspace(0.3, -0.3, N + 1),
                               control_index=0, flap_chord_fraction=0.3)
    params = UVLMParams(surfaces=(wing,), R0_a=R0, wake_rows=4)
    Psi = np.zeros((N + 1, 3))
    Psi[:, 0] = np.linspace(-0.6, 0.6, N + 1)  # bent
    UVLM(params, UVLMInputs.at_rest(params, Psi=Psi, delta=np.array([np.radians(40.0)])))
