"""Shared builders for the beam tests."""
import numpy as np
import pytest

from sharpfmu.beam.model import BeamModel, section_mass_matrix, section_stiffness_matrix, straight_beam


def uniform_beam(L=16.0, n_elem=16, nn=2, EA=1e10, GA=1e10, GJ=1e4, EI_y=2e4, EI_z=4e6, m=0.75,
                 J=(0.1, 1e-5, 1e-5), clamped=(0,), lumped=()):
    """Straight uniform beam along x_a from the origin, section y along y_a."""
    S = section_stiffness_matrix(EA, GA, GA, GJ, EI_y, EI_z)
    M = section_mass_matrix(m, [0.0, 0.0, 0.0], np.diag(J))
    R0, conn, y, S_e, M_e = straight_beam([0, 0, 0], [L, 0, 0], n_elem, nn, S, M)
    return BeamModel(R0, conn, y, S_e, M_e, clamped=clamped, lumped=lumped)


@pytest.fixture
def make_beam():
    return uniform_beam
