"""ISA 1976 against the U.S. Standard Atmosphere 1976 (NOAA-S/T 76-1562), Table I
(geometric altitude), values as printed there (5 significant digits)."""
import numpy as np
import pytest

from sharpfmu.flightdyn import Atmosphere, isa
from sharpfmu.flightdyn.atmosphere import geopotential

# z [m]: T [K], p [Pa], rho [kg/m3], a [m/s]
TABLE = {
    0: (288.150, 1.01325e5, 1.2250, 340.29),
    1000: (281.651, 8.9876e4, 1.1117, 336.43),
    5000: (255.676, 5.4048e4, 7.3643e-1, 320.55),
    10000: (223.252, 2.6500e4, 4.1351e-1, 299.53),
    11000: (216.774, 2.2699e4, 3.6480e-1, 295.15),
    15000: (216.650, 1.2111e4, 1.9476e-1, 295.07),
    20000: (216.650, 5.5293e3, 8.8910e-2, 295.07),
    30000: (226.509, 1.1970e3, 1.8410e-2, 301.71),
}


@pytest.mark.parametrize("z", TABLE)
def test_matches_the_1976_table(z):
    air = isa(z)
    T, p, rho, a = TABLE[z]
    assert air.T == pytest.approx(T, abs=1e-3)
    np.testing.assert_allclose([air.p, air.rho, air.a], [p, rho, a], rtol=1e-4)


def test_hale_altitude_density():
    """20 km: 0.08891 kg/m3; the paper's 0.0899 (Sec. V.C) is 1.1 % above the standard."""
    assert isa(20000.0).rho == pytest.approx(0.088910, rel=1e-4)
    assert 0.0899 / isa(20000.0).rho - 1 == pytest.approx(0.011, abs=1e-3)


def test_continuous_at_the_layer_bases():
    for H in (11000.0, 20000.0, 32000.0, 47000.0):
        z = H * 6356766.0 / (6356766.0 - H)  # geometric altitude of geopotential H
        assert geopotential(z) == pytest.approx(H, abs=1e-6)
        below, above = isa(z - 1e-6), isa(z + 1e-6)
        assert above.p == pytest.approx(below.p, rel=1e-9) and above.T == pytest.approx(below.T, abs=1e-7)


def test_outside_the_range_is_refused_and_constant_density_is_held():
    with pytest.raises(ValueError, match="outside the standard atmosphere"):
        isa(60000.0)
    assert Atmosphere(rho=0.0899).density(5000.0) == 0.0899
    assert Atmosphere(altitude_0=20000.0).density(20000.0) == isa(20000.0).rho
