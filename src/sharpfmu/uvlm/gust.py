"""Gust fields as functions of inertial position and time: discrete gusts (params.Gust) and
continuous turbulence (params.Turbulence, uvlm.turbulence). Each function takes one of them,
None, or a tuple of them (UVLMParams.gusts: their sum).

The gust is frozen in the air, which moves with u_inf_G: a point x_G is at penetration
depth d = x0 - (x_G,x - u_inf_x t) [m] behind the gust front, so a surface further
downstream (the tail) meets it later than the wing. The gust velocity is w(d) direction_G
with the profile w(d) of params.Gust. Point values serve the wake corners; the
non-penetration condition uses the average of w over each panel's chord line
(``gust_panel_velocity_G``), exact for any front position inside the panel.
"""
import numpy as np

from sharpfmu.uvlm.params import Turbulence


def _turbulence_velocity_G(turbulence, x_G, t, u_inf_G):
    """uvlm.turbulence.turbulence_velocity_G, imported on first use (scipy.fft, threadpoolctl)."""
    from sharpfmu.uvlm.turbulence import turbulence_velocity_G
    return turbulence_velocity_G(turbulence, x_G, t, u_inf_G)


def _penetration(gust, x_G, t, u_inf_G):
    """Penetration depth d [m] (...,) of points x_G (..., 3) [m, G] at time t [s]."""
    return gust.x0 - (x_G[..., 0] - u_inf_G[0] * t)


def _profile(gust, d):
    """w(d) [m/s]: sharp A H(d); 1-cos A/2 (1 - cos(2 pi d/L)) on 0 <= d <= L, else 0."""
    if gust.kind == "sharp":
        return np.where(d >= 0.0, gust.amplitude, 0.0)
    inside = (d >= 0.0) & (d <= gust.length)
    return np.where(inside, 0.5 * gust.amplitude * (1.0 - np.cos(2 * np.pi * d / gust.length)), 0.0)


def _profile_integral(gust, d):
    """W(d) = integral of w from -inf to d [m^2/s]: sharp A max(d, 0);
    1-cos A/2 (d' - L/(2 pi) sin(2 pi d'/L)) with d' = clip(d, 0, L)."""
    if gust.kind == "sharp":
        return gust.amplitude * np.maximum(d, 0.0)
    L = gust.length
    dc = np.clip(d, 0.0, L)
    return 0.5 * gust.amplitude * (dc - L / (2 * np.pi) * np.sin(2 * np.pi * dc / L))


def gust_velocity_G(gust, x_G, t, u_inf_G):
    """Gust velocity (..., 3) [m/s, G] at points x_G (..., 3) [m, G] and time t [s]."""
    x_G = np.asarray(x_G, dtype=float)
    if isinstance(gust, tuple):
        return sum((gust_velocity_G(g, x_G, t, u_inf_G) for g in gust), np.zeros_like(x_G))
    if gust is None:
        return np.zeros_like(x_G)
    if isinstance(gust, Turbulence):
        return _turbulence_velocity_G(gust, x_G, t, u_inf_G)
    w = _profile(gust, _penetration(gust, x_G, t, u_inf_G))
    return w[..., None] * np.asarray(gust.direction_G, dtype=float)


def gust_panel_velocity_G(gust, X_G, t, u_inf_G):
    """Gust velocity averaged over each panel (M, N, 3) [m/s, G] of a corner grid X_G
    (M+1, N+1, 3) [m, G] at time t [s].

    The average is taken along the panel's mid-span chord line, from the leading-edge
    midpoint (depth d_le) to the trailing-edge midpoint (d_te); d is linear along it, so
    w_bar = (W(d_le) - W(d_te)) / (d_le - d_te) with W the integral of the profile.
    For a sharp front this is A times the covered fraction of the chord line. Where
    d_le = d_te (a panel along the front) the midpoint value is used. Turbulence is taken
    at the panel centre (the mean of its corners): its grid resolves no scale below a panel.
    """
    X_G = np.asarray(X_G, dtype=float)
    if isinstance(gust, tuple):
        return sum((gust_panel_velocity_G(g, X_G, t, u_inf_G) for g in gust), np.zeros_like(X_G[1:, 1:]))
    if gust is None:
        return np.zeros_like(X_G[1:, 1:])
    if isinstance(gust, Turbulence):
        centres = 0.25 * (X_G[:-1, :-1] + X_G[:-1, 1:] + X_G[1:, :-1] + X_G[1:, 1:])
        return _turbulence_velocity_G(gust, centres, t, u_inf_G)
    d_le = _penetration(gust, 0.5 * (X_G[:-1, :-1] + X_G[:-1, 1:]), t, u_inf_G)
    d_te = _penetration(gust, 0.5 * (X_G[1:, :-1] + X_G[1:, 1:]), t, u_inf_G)
    extent = d_le - d_te
    along_front = np.abs(extent) <= 1e-12 * np.maximum(1.0, np.abs(d_le))
    safe = np.where(along_front, 1.0, extent)
    w = np.where(along_front, _profile(gust, 0.5 * (d_le + d_te)),
                 (_profile_integral(gust, d_le) - _profile_integral(gust, d_te)) / safe)
    return w[..., None] * np.asarray(gust.direction_G, dtype=float)
