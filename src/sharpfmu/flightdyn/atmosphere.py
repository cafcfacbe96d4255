"""ISA / U.S. Standard Atmosphere 1976 from -5 km to 51 km geopotential altitude (NOAA-S/T 76-1562).

Layers of constant lapse rate L = dT/dH in geopotential altitude H = r0 z / (r0 + z):
temperature ``T = T_b + L (H - H_b)``; pressure from hydrostatics (Eqs. 33a-b of the
standard): ``p = p_b (T_b/T)^(g0/(R L))`` (L != 0), ``p = p_b exp(-g0 (H - H_b)/(R T_b))``
(L = 0); ``rho = p/(R T)``; speed of sound ``a = sqrt(gamma R T)``. The base pressures
follow from p = 101325 Pa at H = 0. The paper's HALE flies at 20 km (Sec. V.C).
"""
from dataclasses import dataclass

import numpy as np

G0 = 9.80665  # m/s2, standard gravity
R_EARTH = 6356766.0  # m, effective Earth radius of the geopotential altitude
R_AIR = 8.31432e3 / 28.9644  # J/(kg K), R* / M0 of the 1976 standard
GAMMA = 1.4
# (H_b [m], T_b [K], L [K/m]): troposphere, tropopause, stratosphere 1 and 2, stratopause
_LAYERS = ((0.0, 288.15, -0.0065), (11000.0, 216.65, 0.0), (20000.0, 216.65, 0.001),
           (32000.0, 228.65, 0.0028), (47000.0, 270.65, 0.0))
H_MIN, H_MAX = -5000.0, 51000.0  # m, geopotential range covered here


@dataclass(frozen=True)
class AirState:
    """Temperature T [K], pressure p [Pa], density rho [kg/m3], speed of sound a [m/s]."""
    T: float
    p: float
    rho: float
    a: float


def _layer_pressure(p_b, T_b, L, dH):
    """Pressure dH above the base of a layer (hydrostatic, ideal gas)."""
    if L == 0.0:
        return p_b * np.exp(-G0 * dH / (R_AIR * T_b))
    return p_b * (T_b / (T_b + L * dH)) ** (G0 / (R_AIR * L))


def _base_pressures():
    p = [101325.0]
    for (H0, T0, L), (H1, _, _) in zip(_LAYERS[:-1], _LAYERS[1:]):
        p.append(_layer_pressure(p[-1], T0, L, H1 - H0))
    return tuple(p)


_P_BASE = _base_pressures()


def geopotential(z):
    """Geopotential altitude H [m] of the geometric altitude z [m]."""
    return R_EARTH * z / (R_EARTH + z)


def isa(z: float) -> AirState:
    """Standard atmosphere at geometric altitude z [m]; ValueError outside -5 km ... 51 km (H)."""
    H = geopotential(float(z))
    if not H_MIN <= H <= H_MAX:
        raise ValueError(f"altitude {z} m is outside the standard atmosphere modelled here "
                         f"(geopotential {H_MIN:g} to {H_MAX:g} m)")
    k = max(i for i, layer in enumerate(_LAYERS) if layer[0] <= H) if H >= 0 else 0
    H_b, T_b, L = _LAYERS[k]
    T = T_b + L * (H - H_b)
    p = _layer_pressure(_P_BASE[k], T_b, L, H - H_b)
    p = float(p)
    return AirState(T=T, p=p, rho=p / (R_AIR * T), a=float(np.sqrt(GAMMA * R_AIR * T)))


@dataclass(frozen=True)
class Atmosphere:
    """Air density seen by the vehicle: ISA at ``altitude_0 + p_G,z`` (G z up, ``altitude_0``
    the geometric altitude of the origin of G), or the constant ``rho`` when it is given."""
    altitude_0: float = 0.0
    rho: float | None = None

    def density(self, altitude: float) -> float:
        """rho [kg/m3] at geometric altitude [m]."""
        return self.rho if self.rho is not None else isa(altitude).rho
