"""Time response of the coupled linear aeroelastic system (Sec. IV.C, Eq. 41).

``input_history(system, t, controls, gust, thrust)`` builds the inputs u^n at the times t^n
(the end of each step, as the FMUs take them): control deflections from a flightdyn
``Commands`` schedule (src/sharpfmu/flightdyn/schedules.py: step, ramp, the (1-cos) doublet of
Fig. 11a), the gust velocity of a ``Gust`` (src/sharpfmu/uvlm/gust.py, averaged over each panel of the
frozen reference lattice, as the nonlinear UVLM does on its current one), engine thrust
from a second ``Commands``. ``respond(system, u, x0, out)`` propagates x^{n+1} = A x^n +
B u^{n+1} (``AeroelasticSystem.step``) and maps every state to the outputs named as in the
co-simulation's results (src/sharpfmu/master/studies/simulate.py):

* beam: R_a, Psi, R_a_dot, Psi_dot (n x 3) = reference + ``LinearBeam.increments``;
* free flight: v_a, omega_a, theta_a (small rotation of frame a, in a) and, through the
  linearised C^{Ga} = C^{Ga}_0 (I + theta_a~) (Eq. 29), v_G = C^{Ga} v_a, omega_G = C^{Ga} omega_a;
* aerodynamics: the nodal loads F_a, M_a (Eq. 36) = reference + ``AeroelasticSystem.aero_loads``
  (y = C x_A + D u_A of LinearUVLM, u_A from the beam states through T_beam, Eqs. 33-34);

as values (reference + increment), written row by row to ``out``.csv/.h5 (sharpfmu.master.output.results.History).
``envelope_rate(t, y)`` measures the growth rate and frequency of an oscillation from its
successive peaks: for one dominant mode e^{st}, Re s and Im s.
"""
from dataclasses import dataclass

import numpy as np

from scipy.signal import find_peaks

from sharpfmu.common.rotations import quat_to_rotation
from sharpfmu.common.validation import finite_array
from sharpfmu.uvlm.gust import gust_panel_velocity_G
from sharpfmu.master.output.results import History


def gust_velocity(system, gust, t):
    """u_g_G (n_panels, 3) [m/s] of ``gust`` (sharpfmu.uvlm Gust) at time t on the reference lattice."""
    aero = system.aero
    u_inf = aero.params.u_inf_G
    return np.concatenate([gust_panel_velocity_G(gust, g.X_G, t, u_inf).reshape(-1, 3) for g in aero.geometry])


def _schedule(name, commands, size, t, rates=False):
    """Increments (len(t), size) of a Commands schedule about its trim (rates: their time
    derivatives), or zeros (None)."""
    if commands is None:
        return np.zeros((len(t), size))
    if commands.trim.shape != (size,):
        raise ValueError(f"{name}: {commands.trim.size} channels, the system has {size}")
    if rates:
        return np.array([commands.rates(tk) for tk in t])
    return np.array([commands.values(tk) - commands.trim for tk in t])


def input_history(system, t, controls=None, gust=None, thrust=None):
    """Inputs u^n (len(t), n_u) at the times ``t`` [s] (the ends of the steps): ``controls`` and
    ``thrust``: sharpfmu.flightdyn.schedules.Commands (increments about their trim, which must be the
    reference's deflections [rad] / thrust [N]; the controls' rates from ``Commands.rates``); ``gust``: sharpfmu.uvlm Gust (None: no gust)."""
    t = finite_array("t", t, (None,))
    aero, k = system.aero, system.aero.params.n_controls
    n_e = system.n_u - system.n_u_A
    if controls is not None and not np.allclose(controls.trim, aero.inputs_ref.delta, atol=1e-12):
        raise ValueError(f"controls: trim {controls.trim} rad is not the reference deflection {aero.inputs_ref.delta}")
    u_g = (np.zeros((len(t), 3 * aero.n_b)) if gust is None
           else np.array([gust_velocity(system, gust, tk).ravel() for tk in t]))
    return np.hstack([_schedule("controls", controls, k, t), _schedule("controls", controls, k, t, rates=True), u_g,
                      _schedule("thrust", thrust, n_e, t)])


class OutputMap:
    """Physical outputs of a state x and input u of an AeroelasticSystem (module docstring)."""

    def __init__(self, system):
        beam, aero = system.beam, system.aero
        self.system, self.free = system, beam.system.free_flight
        ref = aero.inputs_ref
        self.C_Ga = quat_to_rotation(ref.quat)
        self.reference = {"R_a": ref.R_a, "Psi": ref.Psi, "R_a_dot": ref.R_a_dot, "Psi_dot": ref.Psi_dot,
                          "F_a": aero.reference.F_a, "M_a": aero.reference.M_a, "delta": ref.delta}
        if self.free:
            self.reference.update(v_a=ref.v_a, omega_a=ref.omega_a, theta_a=np.zeros(3),
                                  v_G=self.C_Ga @ ref.v_a, omega_G=self.C_Ga @ ref.omega_a)

    def columns(self):
        """(name, unit, shape) of the outputs, as History takes them."""
        n, k = self.system.beam.system.model.n_nodes, self.system.aero.params.n_controls
        cols = [("t", "s", 1)] + ([("delta", "rad", k)] if k else [])
        cols += [(name, unit, (n, 3)) for name, unit in (("R_a", "m"), ("Psi", "rad"), ("R_a_dot", "m/s"),
                                                         ("Psi_dot", "rad/s"))]
        if self.free:
            cols += [(name, unit, 3) for name, unit in (("v_a", "m/s"), ("omega_a", "rad/s"), ("theta_a", "rad"),
                                                        ("v_G", "m/s"), ("omega_G", "rad/s"))]
        return cols + [("F_a", "N", (n, 3)), ("M_a", "N.m", (n, 3))]

    def __call__(self, x, u):
        """{name: value} (reference + increment) of state x and inputs u (without t)."""
        s = self.system
        k = s.aero.params.n_controls
        inc = s.beam.increments(x[:s.n_S])
        d = {"R_a": inc[0][:, :3], "Psi": inc[0][:, 3:], "R_a_dot": inc[1][:, :3], "Psi_dot": inc[1][:, 3:],
             "delta": u[:k]}
        y = s.aero_loads(x, u)
        n_y = y.size // 2
        d.update(F_a=y[:n_y].reshape(-1, 3), M_a=y[n_y:].reshape(-1, 3))
        if self.free:
            d.update(v_a=inc[2], omega_a=inc[3], theta_a=inc[4])
        out = {name: self.reference[name] + value for name, value in d.items()}
        if self.free:  # C^{Ga} = C^{Ga}_0 (I + theta_a~) to first order (Eq. 29)
            for name in ("v", "omega"):
                ref = self.reference[f"{name}_a"]
                out[f"{name}_G"] = self.C_Ga @ (out[f"{name}_a"] + np.cross(d["theta_a"], ref))
        return out


@dataclass
class LinearResponse:
    """Times t [s] (n_t,), outputs {name: array (n_t, ...)} (reference + increment, OutputMap),
    the reference values {name: array}, the final state x and the files written {label: Path}."""
    t: np.ndarray
    values: dict
    reference: dict
    x: np.ndarray
    files: dict

    def increment(self, name):
        """values[name] minus its reference (n_t, ...)."""
        return self.values[name] - self.reference[name]


def respond(system, u, x0=None, t0=0.0, out=None):
    """Propagate ``system`` (AeroelasticSystem) from x0 (None: the reference, x = 0) at t0 [s]
    through the inputs ``u`` (n_steps, n_u) (u[n] applied in the step to t0 + (n+1) dt); rows
    t0 ... t0 + n_steps dt written to ``out``.csv (and .h5) when given. Returns a LinearResponse."""
    u = finite_array("u", u, (None, system.n_u))
    x = np.zeros(system.n_states) if x0 is None else finite_array("x0", x0, (system.n_states,))
    outputs = OutputMap(system)
    columns = outputs.columns()
    rows = {name: [] for name, _, _ in columns}
    history = History(out, columns) if out is not None else None
    try:
        for n in range(len(u) + 1):
            if n:
                x = system.step(x, u[n - 1])
            row = dict(outputs(x, u[n - 1] if n else np.zeros(system.n_u)), t=t0 + n * system.dt)
            for name in rows:
                rows[name].append(row[name])
            if history:
                history.write(row)
    finally:
        if history:
            history.close()
    files = {p.suffix[1:]: p for p in history.paths} if history else {}
    values = {name: np.array(v) for name, v in rows.items()}
    return LinearResponse(values.pop("t"), values, outputs.reference, x, files)


def envelope_rate(t, y, t_min=0.0, omega=None):
    """(growth rate [1/s], frequency [rad/s]) of the oscillation y(t) after t_min: a straight
    line through log |y| at its successive maxima and minima (at least 3), frequency pi over
    their mean spacing; ``omega`` [rad/s], if given, keeps peaks 0.7 half-periods apart
    (ignores the ripple of faster modes)."""
    t, y = finite_array("t", t, (None,)), np.asarray(y, float)
    if y.shape != t.shape:
        raise ValueError(f"y: shape {y.shape}, expected that of t {t.shape}")
    spacing = {} if omega is None else {"distance": max(1, int(0.7 * np.pi / omega / np.mean(np.diff(t))))}
    k = np.sort(np.r_[find_peaks(y, **spacing)[0], find_peaks(-y, **spacing)[0]])
    k = k[t[k] >= t_min]
    if k.size < 3:
        raise ValueError(f"y: {k.size} peaks after t = {t_min} s, need at least 3 to fit an envelope")
    slope = np.polyfit(t[k], np.log(np.abs(y[k])), 1)[0]
    return float(slope), float(np.pi / np.mean(np.diff(t[k])))
