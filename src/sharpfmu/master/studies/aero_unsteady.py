"""Unsteady aero-only study (``[study.aero_unsteady]``): the case's uvlm FMU alone under the
master, on the rigid lattice, with frame a moved by a prescribed pitch and plunge and a control
deflected harmonically (sharpfmu.master.analyses.prescribed_motion) from an impulsive or a steady
start; the vehicle's CL, CD, CY, Cl, Cm, Cn histories (sharpfmu.master.analyses.aero_coefficients) written as the run
goes (aero_unsteady.csv; a few columns, so no HDF5 file).

The FMU is what a user ships, so the study drives it (built into ``<out>/fmus/uvlm.fmu``) and
not the library: each step sets the frame inputs quat, p_G, v_a, omega_a (and a moving control's
delta_NAME, delta_dot_NAME) at t + dt (the uvlm's inputs describe the end of the step), the nodal
inputs stay at their start (the undeformed lattice at rest), and reads F_total_G, M_total_G (about the origin of a).
"""
from dataclasses import dataclass, replace
import logging
import sys

import numpy as np
from tqdm import tqdm

from sharpfmu.common import ports
from sharpfmu.common.rotations import quat_to_rotation
from sharpfmu.master import interrupt
from sharpfmu.master.analyses.aero_coefficients import COEFFICIENTS, CoefficientReference
from sharpfmu.master.analyses.prescribed_motion import FrameMotion
from sharpfmu.master.build import build_unit
from sharpfmu.master.cosim import UnitFailed
from sharpfmu.master.cosim.unit import Unit
from sharpfmu.master.output import plots
from sharpfmu.master.output.results import History
from sharpfmu.master.output.run_log import run_log
from sharpfmu.master.studies.aero_steady import aero_case, print_reference
from sharpfmu.master.studies.context import RunError

LOG = logging.getLogger(__name__)
FRAME = (ports.quat, ports.p_G, ports.v_a, ports.omega_a)  # the inputs the motion drives
RESULTANTS = (ports.structured_names("F_total_G", (3,)) + ports.structured_names("M_total_G", (3,))
              + ["Gamma_w_total"])
COLUMNS = ([("t", "s", 1), ("theta", "rad", 1), ("h", "m", 1), ("delta", "rad", 1)]
           + [(c, "1", 1) for c in COEFFICIENTS] + [("F_G", "N", 3), ("M_G", "N m", 3), ("Gamma_w_total", "m2/s", 1)])


@dataclass(frozen=True)
class AeroUnsteadyResult:
    """Steps done, final time [s], the ``reference`` (CoefficientReference), the ``motion``
    (FrameMotion), the first ``harmonics`` {(motion, coefficient): complex amplitude} over the
    last period (first_harmonic) and the ``files`` written {label: Path}."""
    n_steps: int
    t: float
    reference: CoefficientReference
    motion: FrameMotion
    harmonics: dict
    files: dict


def first_harmonic(t, y, omega, phase=0.0):
    """Complex amplitude Y of y(t) ~ c + Im(Y exp(i (omega t + phase))) over the last period of the
    samples t (least squares on t >= t[-1] - 2 pi / omega): |Y| the amplitude, arg Y the phase lead
    over sin(omega t + phase)."""
    t, y = np.asarray(t), np.asarray(y)
    last = t >= t[-1] - 2 * np.pi / omega - 1e-12
    arg = omega * t[last] + phase
    (a, b, _), *_ = np.linalg.lstsq(np.c_[np.sin(arg), np.cos(arg), np.ones(arg.size)], y[last], rcond=None)
    return complex(a, b)


def _input_values(motion, state):
    """{FMI input name: value} of the frame inputs (and the moving control's) from a FrameMotion state."""
    values = {k: v for port in FRAME for k, v in port.values(state[port.name]).items()}
    if motion.control is not None:
        name = motion.control.name
        values.update({ports.control(name).name: state["delta"], ports.control_rate(name).name: state["delta_dot"]})
    return values


def _march(unit, motion, ref, dt, n_steps, history, quiet):
    """Step the initialised uvlm ``unit`` n_steps of dt under the FrameMotion ``motion``, one row of
    COLUMNS written to ``history`` per communication point (from t = 0); {t, CL, ..., Cn: lists}."""
    inputs, outputs = unit.refs(list(_input_values(motion, motion.at(0.0)))), unit.refs(RESULTANTS)
    rows = {"t": [], **{c: [] for c in COEFFICIENTS}}
    with tqdm(total=n_steps, unit="step", desc=f"{unit.name} alone", file=sys.stderr, disable=quiet) as bar:
        for k in range(n_steps + 1):
            t = k * dt
            state = motion.at(t)
            if k:
                interrupt.check(lambda: f"at t = {t - dt:.6g} s (step {k - 1} of {n_steps})")
                unit.set(inputs, list(_input_values(motion, state).values()))
                unit.step(t - dt, dt)
                bar.update()
            y = unit.get(outputs)
            F_G, M_G = y[:3], ref.moment(y[:3], y[3:6], quat_to_rotation(state["quat"]))
            row = {"t": t, "theta": state["theta"], "h": state["h"], "delta": state["delta"],
                   **ref.coefficients(F_G, M_G),
                   "F_G": F_G, "M_G": M_G, "Gamma_w_total": y[6]}
            history.write(row)
            for c in rows:
                rows[c].append(row[c])
    return rows


def _harmonics(settings, motion, rows):
    """{(motion, coefficient): first_harmonic} of CL and Cm at each motion's frequency over its last
    period (motions shorter than the run only), printed."""
    harmonics = {}
    for name, h, omega in (("pitch", settings.pitch, motion.omega_pitch),
                           ("plunge", settings.plunge, motion.omega_plunge),
                           ("control", settings.control, motion.omega_control)):
        if h is None or rows["t"][-1] < 2 * np.pi / omega:
            continue
        for c in ("CL", "Cm"):
            Y = harmonics[name, c] = first_harmonic(rows["t"], rows[c], omega, h.phase)
            print(f"aero_unsteady: {c} first harmonic over the last {name} period: amplitude {abs(Y):.6g}, "
                  f"phase {np.degrees(np.angle(Y)):+.4f} deg against the {name}")
    return harmonics


def run(context) -> AeroUnsteadyResult:
    """Build the uvlm FMU, step it to t_end (``--t-end`` overrides), write the history (and its plot,
    aero_unsteady.png), print the first harmonics of CL and Cm at each motion's frequency over the
    last period."""
    case = aero_case(context, "aero_unsteady")
    s, out, options = case.study.aero_unsteady, context.out, context.options
    params = case.uvlm_params()
    lengths = s.reference.resolved(case.surfaces, case.structure.R0_a, case.aero.symmetry)
    ref = CoefficientReference.of(params, lengths, s.reference.moment_point)
    trims = {c.name: c.trim for c in case.flight.controls}
    motion = FrameMotion.of(s, params.V_inf, ref.c_ref, trims.get(s.control.name, 0.0) if s.control else 0.0)
    dt = s.dt or case.aero.step_size(case.surfaces)
    t_end = options.t_end or s.t_end
    n_steps = int(np.ceil(t_end / dt - 1e-9))
    # the FMU of this run: its communication step (DefaultExperiment, the steady start's wake panels)
    # and stop time are the study's (sharpfmu.master.build.communication_step, stop_time)
    simulate = replace(case.study.simulate, dt=dt, t_end=t_end)
    fmu = build_unit(replace(case, study=replace(case.study, simulate=simulate)), "uvlm", out / "fmus")
    files = {"aero_unsteady_fmu": fmu}
    start = {"steady_start": s.start == "steady", "threads": s.threads, **_input_values(motion, motion.at(0.0))}
    print_reference("aero_unsteady", case, params, ref)
    with run_log(out), History(out / "aero_unsteady", COLUMNS, hdf5=False) as history:
        files.update({f"aero_unsteady_{p.suffix[1:]}": p for p in history.paths})
        LOG.info(f"{case.name}: uvlm alone, {n_steps} steps of {dt:g} s, {s.start} start")
        unit = Unit(fmu, "uvlm", out / "uvlm.log", options.fmu_log_level)
        try:
            unit.initialize(0.0, start)
            rows = _march(unit, motion, ref, dt, n_steps, history, options.quiet or not sys.stderr.isatty())
        except UnitFailed as e:
            LOG.error(str(e))
            raise RunError(f"aero_unsteady: {e}; the rows written so far are kept in {history.paths[0]}") from None
        finally:
            unit.close()
    if options.plots:
        files["aero_unsteady_plot"] = plots.aero_coefficients(files["aero_unsteady_csv"], out / "aero_unsteady.png",
                                                              "t", case.name)
    harmonics = _harmonics(s, motion, rows)
    print(f"aero_unsteady: {n_steps} steps of {dt:.6g} s to t = {n_steps * dt:.6g} s; CL(t_end) = {rows['CL'][-1]:.6e}, "
          f"Cm(t_end) = {rows['Cm'][-1]:.6e}; history in {files['aero_unsteady_csv']}")
    return AeroUnsteadyResult(n_steps, n_steps * dt, ref, motion, harmonics, files)
