"""Prescribed rigid motion of frame a (the unsteady aero-only study): harmonic pitch about an
axis through a point and harmonic plunge, as the uvlm's frame inputs quat, p_G, v_a, omega_a
(Eqs. 28-29: X_G = p_G + C^{Ga} X_a).

A lattice point X_a moves to X_G(t) = r_p + C(theta) (X_a - r_p) + h d with C(theta) the
rotation by theta(t) about the unit axis e through r_p (both in a, which coincides with G at
rest) and h(t) along the unit direction d (G). So p_G = r_p - C r_p + h d,
v_G = h_dot d - theta_dot e x (C r_p), v_a = C^T v_G and omega_a = theta_dot e (C^T e = e).
A harmonic control deflection delta(t) about its trim rides along (the uvlm's inputs delta_NAME and
delta_dot_NAME: the control's surface velocity is the uvlm's, sharpfmu.uvlm.lattice).
"""
from dataclasses import dataclass

import numpy as np

from sharpfmu.common.rotations import crv_to_rotation


@dataclass(frozen=True)
class FrameMotion:
    """``pitch`` (Pitch), ``plunge`` (Plunge) and ``control`` (ControlMotion) of
    sharpfmu.master.case.aero_studies (None: none) at circular frequencies ``omega_pitch``,
    ``omega_plunge``, ``omega_control`` [rad/s]; ``delta_trim`` [rad] the control's trim."""
    pitch: object = None
    plunge: object = None
    omega_pitch: float = 0.0
    omega_plunge: float = 0.0
    control: object = None
    omega_control: float = 0.0
    delta_trim: float = 0.0

    @classmethod
    def of(cls, settings, V_inf, c_ref, delta_trim=0.0):
        """The motion of AeroUnsteadySettings at the free-stream speed V_inf [m/s], chord c_ref [m], the
        moving control's trim ``delta_trim`` [rad]."""
        motions = (settings.pitch, settings.plunge, settings.control)
        omega_pitch, omega_plunge, omega_control = (h.omega(V_inf, c_ref) if h else 0.0 for h in motions)
        return cls(settings.pitch, settings.plunge, omega_pitch, omega_plunge, settings.control, omega_control,
                   delta_trim)

    @staticmethod
    def _harmonic(h, omega, t):
        """(value, rate) of amplitude sin(omega t + phase); (0, 0) without a motion."""
        if h is None:
            return 0.0, 0.0
        arg = omega * t + h.phase
        return h.amplitude * np.sin(arg), h.amplitude * omega * np.cos(arg)

    def at(self, t):
        """Frame state at t [s]: {theta [rad], h [m], quat (4,), p_G (3,) [m], v_a (3,) [m/s], omega_a (3,)
        [rad/s], delta [rad], delta_dot [rad/s] (of the control; trim and 0 without one)}."""
        theta, theta_dot = self._harmonic(self.pitch, self.omega_pitch, t)
        h, h_dot = self._harmonic(self.plunge, self.omega_plunge, t)
        delta, delta_dot = self._harmonic(self.control, self.omega_control, t)
        e = np.array(self.pitch.axis if self.pitch else (0.0, 1.0, 0.0))
        r_p = np.array(self.pitch.point if self.pitch else (0.0, 0.0, 0.0))
        d = np.array(self.plunge.direction if self.plunge else (0.0, 0.0, 1.0))
        C = crv_to_rotation(theta * e)
        v_G = h_dot * d - theta_dot * np.cross(e, C @ r_p)
        return {"theta": theta, "h": h, "quat": np.r_[np.cos(theta / 2), np.sin(theta / 2) * e],
                "p_G": r_p - C @ r_p + h * d, "v_a": C.T @ v_G, "omega_a": theta_dot * e,
                "delta": self.delta_trim + delta, "delta_dot": delta_dot}
