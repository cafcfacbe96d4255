"""Flutter study (Sec. IV.C, V.B-C): ``[study.flutter]`` speeds, the linear aeroelastic system
at each speed (dt = c / (M V): a wake panel per chordwise panel), the least-damped modes, the
flutter speed and frequency refined at the damping crossing.

Clamped case (Figure 7): about the undeformed or static aeroelastic reference; writes
flutter_modes.csv (one row per speed and mode, as the sweep goes), flutter.csv (the result),
flutter.png (V-g and V-f) and, with ``mode_shape``, paraview/flutter_mode.pvd (the flutter
mode over one period).

Free-flying case (Figure 10): each (sigma, variant) of sharpfmu.master.linear.aircraft is a
sharpfmu.master.sweep point (the run's workers or scheduler) searching over the speeds with
``Aircraft`` (re-trimmed at every speed) up to its first flutter point (the paper's procedure,
Sec. V.C); a TrimError ends the point and is recorded with the speed it failed at. Writes flutter.csv (one row per point, as the points finish),
flutter_modes.csv (every point's modes at every speed), flutter.png (V_f and omega_f vs
sigma), with ``mode_shape`` paraview/flutter_mode_<point>.pvd (the flutter mode at V_f) and,
with ``flight_mode_speed``, paraview/flight_mode_<point>_<k>.pvd (the oscillatory rigid-body
modes there, listed in flight_modes.csv). The ParaView files of a free aircraft move with
frame a (``write_mode_shape``).
"""
import json
import os
import sys
import time
from contextlib import ExitStack
from functools import partial

import matplotlib.pyplot as plt
import numpy as np
from tqdm import tqdm

from sharpfmu.beam.state import BeamState
from sharpfmu.common.rotations import quat_to_rotation
from sharpfmu.common.vtk import Series
from sharpfmu.master.linear.aircraft import VARIANTS, Aircraft, aircraft_model, flight_modes
from sharpfmu.master.linear.build import clamped_reference, flight_params, linearise, undeformed_model_at
from sharpfmu.master.linear.flutter import StabilityError, flutter_search, modes
from sharpfmu.master.plots import _save
from sharpfmu.master.results import History, read_table
from sharpfmu.master.studies.common import RunError
from sharpfmu.master.sweep import Grid, make_executor, run_sweep
from sharpfmu.master.trim import TrimError

MODE_COLUMNS = [("V", "m/s", 1), ("mode", "1", 1), ("Re_s", "1/s", 1), ("omega", "rad/s", 1), ("zeta", "1", 1)]
POINT_COLUMNS = [("sigma", "1", 1), ("variant", None, 1)]
FREE_COLUMNS = POINT_COLUMNS + [
    ("V_f", "m/s", 1), ("omega_f", "rad/s", 1), ("omega_unstable", "rad/s", 1), ("growth_unstable", "1/s", 1),
    ("z_tip_B", "1", 1), ("alpha", "rad", 1), ("V_trim_fail", "m/s", 1), ("evaluations", "1", 1),
    ("wall_time", "s", 1), ("error", None, 1)]
FLIGHT_MODE_COLUMNS = POINT_COLUMNS + MODE_COLUMNS + [("rigid", "1", 1), ("file", None, 1)]
RESULTS = [name for name, unit, _ in FREE_COLUMNS[2:] if unit is not None]  # numbers of a point
OMEGA_FLIGHT_MIN = 1e-2  # rad/s: an oscillatory flight mode (ARPACK gives the heading/spiral pairs Im s ~ 1e-5)
RIGID_MIN = 0.5          # rigid-body share of the kinetic energy of a flight mode


def model_at(case, settings, sigma=None):
    """V -> AeroelasticSystem of a clamped ``case`` at speed V under FlutterSettings ``settings``
    (about the undeformed wing: one linear UVLM moved from speed to speed)."""
    if settings.reference == "undeformed":
        return undeformed_model_at(case, settings.rho, settings.alpha, sigma, settings.newmark_alpha)

    def at(V):
        params, dt = flight_params(case, V, settings.rho, settings.alpha)
        state, loads = clamped_reference(case, params, dt, sigma, deformed=True)
        return linearise(case, state, loads, params, np.zeros(params.n_controls), dt, sigma,
                         settings.newmark_alpha)
    return at


def plot(result, path, title="", band=(0.0, np.inf)):
    """V-g (damping ratio) and V-f (frequency) of every mode in the frequency ``band`` at every speed."""
    fig, (ax_g, ax_f) = plt.subplots(2, 1, figsize=(7, 7), sharex=True)
    for V, m in zip(result.speeds, result.modes):
        idx = m.band(*band)
        ax_g.plot(np.full(idx.size, V), m.zeta[idx], "k.", ms=4)
        ax_f.plot(np.full(idx.size, V), m.omega[idx], "k.", ms=4)
    if result.V_f is not None:
        for ax, y in ((ax_g, 0.0), (ax_f, result.omega_f)):
            ax.plot(result.V_f, y, "ro", label=f"flutter {result.V_f:.1f} m/s, {result.omega_f:.1f} rad/s")
        ax_f.legend(fontsize="small")
    ax_g.axhline(0.0, color="0.6", lw=0.8)
    ax_g.set_ylabel("damping ratio zeta = -Re s / |s|")
    ax_f.set_ylabel("frequency Im s [rad/s]")
    ax_f.set_xlabel("V [m/s]")
    for ax in (ax_g, ax_f):
        ax.grid(alpha=0.3)
    fig.suptitle(title)
    fig.tight_layout()
    return _save(fig, path)


def least_damped(system, band, k=8, which="LR"):
    """(state vector, omega [rad/s]) of the least-damped of the ``k`` modes of ``system`` (ranked
    by ``which``, as sharpfmu.master.linear.flutter.modes) in the frequency ``band``."""
    m = modes(system, k, vectors=True, which=which)
    _, i = m.growth(*band)
    return m.vectors[:, i], float(m.omega[i])


def write_mode_shape(system, vector, omega, reference, lines, path_stem, n_frames=16, amplitude=0.05):
    """ParaView series of the mode ``vector`` (a state vector of ``system``) of frequency ``omega``
    > 0 [rad/s] over one period about the BeamState ``reference``, beam ``lines`` (elements):
    node i at p_G + C^{Ga}_0 (R_a,i + Re(D_i e^{i omega t})), D = dR_a + theta_a x R_a + v_a / (i
    omega) (the elastic displacement, and in free flight the attitude and the displacement of
    frame a), scaled so that max |D| is ``amplitude`` times the span. Point data: the elastic
    dR_a, dPsi (in a) and the whole displacement dX_G."""
    if not omega > 0:
        raise ValueError(f"omega: a mode shape over one period needs a frequency > 0 rad/s, got {omega}")
    phi = np.asarray(vector)[:system.n_S]
    re, im = system.beam.increments(phi.real), system.beam.increments(phi.imag)
    dq = re[0] + 1j * im[0]
    R_a = reference.R_a
    D = dq[:, :3]
    if system.beam.system.free_flight:
        v_a, theta_a = re[2] + 1j * im[2], re[4] + 1j * im[4]
        D = D + np.cross(theta_a, R_a) + v_a / (1j * omega)
    scale = amplitude * np.ptp(R_a, axis=0).max() / max(np.abs(D).max(), 1e-300)
    C_Ga = quat_to_rotation(reference.frame.quat)
    series = Series(path_stem)
    for f, phase in enumerate(np.linspace(0, 2 * np.pi, n_frames, endpoint=False)):
        d, dX = (scale * (z * np.exp(1j * phase)).real for z in (dq, D))
        series.add(f, phase / omega, reference.p_G + (R_a + dX) @ C_Ga.T, lines=lines,
                   point_data={"dR_a": d[:, :3], "dPsi": d[:, 3:], "dX_G": dX @ C_Ga.T})
    return series.path


def run(r):
    """The clamped or the free-flight study of the run's case."""
    if r.case.boundary.free_flight:
        return run_aircraft(r)
    return run_clamped(r)


def run_clamped(r):
    """Sweep, refine, write tables and plots; the flutter point in the run's files."""
    case, s = r.case, r.case.study.flutter
    at = model_at(case, s, r.sigma)
    mode_path = r.out / "flutter_modes.csv"
    with History(r.out / "flutter_modes", MODE_COLUMNS, hdf5=False) as table:
        def on_speed(V, m, g, k):
            print(f"flutter: V = {V:.4g} m/s: max Re s = {g:+.4g} 1/s at {m.omega[k]:.4g} rad/s")
            for i in m.band(s.omega_min, s.omega_max):
                table.write({"V": V, "mode": i, "Re_s": m.s[i].real, "omega": m.omega[i], "zeta": m.zeta[i]})

        try:
            result = flutter_search(at, s.speeds, s.modes, s.omega_min, s.omega_max, s.tolerance, on_speed, s.which,
                                    method=s.method)
        except StabilityError as e:
            raise RunError(f"flutter: {e}") from None
    r.files["flutter_modes"] = mode_path
    summary = r.out / "flutter.csv"
    with History(r.out / "flutter", [("V_f", "m/s", 1), ("omega_f", "rad/s", 1), ("evaluations", "1", 1)],
                 hdf5=False) as out:
        out.write({"V_f": np.nan if result.V_f is None else result.V_f,
                   "omega_f": np.nan if result.omega_f is None else result.omega_f,
                   "evaluations": len(result.speeds) + len(result.refinement)})
    r.files["flutter"] = summary
    if result.unstable_from_start:
        print(f"flutter: unstable already at {s.speeds[0]:g} m/s (flutter below the speeds)")
    elif result.V_f is None:
        print(f"flutter: no flutter between {s.speeds[0]:g} and {s.speeds[-1]:g} m/s")
    else:
        print(f"flutter: V_f = {result.V_f:.2f} m/s, omega_f = {result.omega_f:.2f} rad/s "
              f"({len(result.speeds) + len(result.refinement)} speeds)")
        if s.mode_shape:
            (r.out / "paraview").mkdir(exist_ok=True)
            system = at(result.V_f)
            vector, omega = least_damped(system, (s.omega_min, s.omega_max), s.modes, s.which)
            r.files["flutter_mode"] = write_mode_shape(system, vector, omega, BeamState.reference(r.model()),
                                                       case.structure.connectivity, r.out / "paraview" / "flutter_mode")
    if r.plots:
        r.files["flutter_plot"] = plot(result, r.out / "flutter.png", f"{case.name}: V-g and V-f",
                                       (s.omega_min, s.omega_max))


def _mode_rows(m, indices):
    return [{"mode": int(i), "Re_s": float(m.s[i].real), "omega": float(m.omega[i]), "zeta": float(m.zeta[i])}
            for i in indices]


def _at_flutter(case, s, model_at, result, paraview, tag):
    """Results of a point at its flutter speed: the unstable mode at the grid speed above V_f, the
    reference's tip deflection and alpha; the flutter mode's ParaView series (``mode_shape``)."""
    above = next(m for V, m in zip(result.speeds, result.modes) if V >= result.V_f)
    g, i = above.growth(s.omega_min, s.omega_max)
    ref = model_at.references[result.V_f]
    t = ref.trim
    if s.mode_shape:
        system = aircraft_model(case, ref, s.newmark_alpha)
        vector, omega = least_damped(system, (s.omega_min, s.omega_max), s.modes, s.which)
        write_mode_shape(system, vector, omega, ref.state, case.structure.connectivity,
                         paraview / f"flutter_mode_{tag}")
    return {"V_f": result.V_f, "omega_f": result.omega_f, "omega_unstable": float(above.omega[i]),
            "growth_unstable": g, "z_tip_B": 0.0 if t is None else t.z_tip / t.B,
            "alpha": ref.params.alpha if t is None else t.alpha}


def _flight_modes(case, s, model_at, paraview, tag):
    """Rows of the oscillatory rigid-body modes at flight_mode_speed, and their ParaView series
    (the real ones, spiral, heading, roll, have no period)."""
    ref = model_at.reference(s.flight_mode_speed)
    system = aircraft_model(case, ref, s.newmark_alpha)
    m, rigid = flight_modes(system)
    rows = _mode_rows(m, np.flatnonzero((rigid > RIGID_MIN) & (m.omega > OMEGA_FLIGHT_MIN)))
    for row in rows:
        path = write_mode_shape(system, m.vectors[:, row["mode"]], row["omega"], ref.state,
                                case.structure.connectivity, paraview / f"flight_mode_{tag}_{row['mode']}")
        row.update(V=ref.V, rigid=float(rigid[row["mode"]]), file=path.name)
    return rows


def aircraft_point(case, s, paraview, point):
    """One (``sigma``, ``variant``) ``point`` of a free-flying case: the numbers of flutter.csv
    (RESULTS), ``failure`` (the TrimErrors met) and, as JSON rows, its per-speed modes
    (``flutter_modes``) and ``flight_modes``; ParaView files into the folder ``paraview``."""
    sigma, variant = point["sigma"], point["variant"]
    tag = f"sigma{sigma:g}_{variant}".replace(".", "p")  # no dot: Series' .pvd is the stem's with_suffix
    at = Aircraft(case, variant, sigma, s.newmark_alpha)
    t0 = time.perf_counter()
    out = dict.fromkeys(RESULTS, np.nan)
    failures, speeds, flight = [], [], []

    def on_speed(V, m, g, k):
        speeds.extend({"V": V, **row} for row in _mode_rows(m, m.band(s.omega_min, s.omega_max)))

    try:
        result = flutter_search(at, s.speeds, s.modes, s.omega_min, s.omega_max, s.tolerance, on_speed, s.which,
                                method=s.method, stop_at_flutter=True)
        if result.V_f is not None:
            out.update(_at_flutter(case, s, at, result, paraview, tag))
        elif result.unstable_from_start:
            failures.append(f"unstable already at {result.speeds[0]:g} m/s: flutter below the speeds")
    except TrimError as e:
        out["V_trim_fail"] = at.attempted
        failures.append(f"TrimError at {at.attempted:g} m/s: {e}")
    out["evaluations"] = len(at.references)
    if s.flight_mode_speed is not None:
        try:
            flight = _flight_modes(case, s, at, paraview, tag)
        except TrimError as e:
            failures.append(f"flight modes: TrimError at {s.flight_mode_speed:g} m/s: {e}")
    out.update(wall_time=time.perf_counter() - t0, failure="; ".join(failures), flutter_modes=json.dumps(speeds),
               flight_modes=json.dumps(flight))
    return out


def describe(row):
    """One log line for a point's row."""
    head = f"flutter: sigma = {row['sigma']:g} {row['variant']}"
    if row["status"] != "ok":
        return f"{head}: {row['error']}"
    if np.isfinite(row["V_f"]):
        head += f": V_f = {row['V_f']:.2f} m/s, omega_f = {row['omega_f']:.2f} rad/s"
    else:
        head += ": no flutter" + (f" below {row['V_trim_fail']:g} m/s" if np.isfinite(row["V_trim_fail"]) else "")
    return head + (f" ({row['failure']})" if row["failure"] else "")


def run_aircraft(r):
    """The (sigma, variant) sweep of a free-flying case with the run's workers or scheduler: tables
    as the points finish, the sigma plot."""
    case, s = r.case, r.case.study.flutter
    sigmas = s.sigma or (case.structure.stiffness_scale if r.sigma is None else r.sigma,)
    grid = Grid(sigma=list(sigmas), variant=list(s.variants))
    paraview = r.out / "paraview"
    paraview.mkdir(exist_ok=True)
    paths = {"flutter": r.out / "flutter.csv", "flutter_modes": r.out / "flutter_modes.csv"}
    if s.flight_mode_speed is not None:
        paths["flight_modes"] = r.out / "flight_modes.csv"
    columns = {"flutter": FREE_COLUMNS, "flutter_modes": POINT_COLUMNS + MODE_COLUMNS,
               "flight_modes": FLIGHT_MODE_COLUMNS}
    try:
        executor = make_executor(workers=min(r.workers or os.cpu_count() or 1, len(grid)), scheduler=r.scheduler)
        with ExitStack() as stack:
            tables = {k: stack.enter_context(History(p.with_suffix(""), columns[k], hdf5=False))
                      for k, p in paths.items()}

            def on_row(row):
                key = {"sigma": row["sigma"], "variant": row["variant"]}
                tables["flutter"].write({**key, **{n: row.get(n, np.nan) for n in RESULTS},
                                         "error": row["error"] or row.get("failure", "")})
                for name in tables.keys() - {"flutter"}:
                    for mode in json.loads(row.get(name, "[]")):
                        tables[name].write({**key, **mode})
                tqdm.write(describe(row))

            rows = run_sweep(partial(aircraft_point, case, s, paraview), grid, executor,
                             progress=not r.quiet and sys.stderr.isatty(), on_row=on_row)
    except (ImportError, OSError) as e:
        raise RunError(f"flutter: {e}") from None
    r.files.update(paths)
    failed = [row for row in rows if row["status"] != "ok"]
    if len(failed) == len(rows):
        raise RunError(f"flutter: every point failed (first: {failed[0]['error']}); see {paths['flutter']}")
    if r.plots:
        r.files["flutter_plot"] = plot_sigma(paths["flutter"], r.out / "flutter.png",
                                             f"{case.name}: flutter vs sigma")
        r.files["flutter_vg_plot"] = plot_vg_sigma(paths["flutter_modes"], r.out / "flutter_vg.png",
                                                   f"{case.name}: V-g and V-f per sigma")


def plot_vg_sigma(csv_path, path, title=""):
    """V-g (Re s) and V-f (Im s) of every mode of flutter_modes.csv above the study's band's lower
    edge, one column per sigma, the variants in colours (the speeds of the refinement included)."""
    data, _ = read_table(csv_path)
    sigmas = np.unique(data["sigma"])
    fig, axes = plt.subplots(2, sigmas.size, figsize=(3.2 * sigmas.size, 6), sharex="col", squeeze=False)
    for j, sigma in enumerate(sigmas):
        for variant, marker, color in zip(VARIANTS, "o^s", ("C0", "C1", "C2")):
            rows = (data["sigma"] == sigma) & (data["variant"] == variant)
            for ax, y in zip(axes[:, j], (data["Re_s"][rows], data["omega"][rows])):
                ax.plot(data["V"][rows], y, marker, color=color, ms=3, mfc="none", label=variant)
        axes[0, j].axhline(0.0, color="0.5", lw=0.8)
        axes[0, j].set(title=f"sigma = {sigma:g}", ylim=(-4.0, 2.0))
        axes[1, j].set(xlabel="V [m/s]")
    axes[0, 0].set(ylabel="growth Re s [1/s]")
    axes[1, 0].set(ylabel="frequency Im s [rad/s]")
    handles, labels = axes[0, 0].get_legend_handles_labels()
    unique = dict(zip(labels, handles))
    axes[0, 0].legend(unique.values(), unique.keys(), fontsize=7)
    for ax in axes.ravel():
        ax.grid(True, alpha=0.3)
    fig.suptitle(title)
    fig.tight_layout()
    return _save(fig, path)


def plot_sigma(csv_path, path, title=""):
    """Figure 10 from flutter.csv: V_f and omega_f vs sigma per variant; where a trim failed first,
    the speed it failed at (open markers: the trimmed references are stable below it)."""
    data, _ = read_table(csv_path)
    fig, (ax_v, ax_w) = plt.subplots(1, 2, figsize=(10, 4))
    for variant, style, color in zip(VARIANTS, ("o--", "s-", "^-"), ("C0", "C1", "C2")):
        rows = data["variant"] == variant
        order = np.argsort(data["sigma"][rows], kind="stable")
        sigma, V_f, omega_f, V_fail = (data[n][rows][order] for n in ("sigma", "V_f", "omega_f", "V_trim_fail"))
        if np.isfinite(V_f).any():
            ok = np.isfinite(V_f)
            ax_v.plot(sigma[ok], V_f[ok], style, color=color, label=f"{variant}: V_f")
            ax_w.plot(sigma[ok], omega_f[ok], style, color=color, label=variant)
        if np.isfinite(V_fail).any():
            ok = np.isfinite(V_fail)
            ax_v.plot(sigma[ok], V_fail[ok], style[0], mfc="none", color=color,
                      label=f"{variant}: no trim (no flutter below)")
    ax_v.set(xlabel="sigma", ylabel="speed [m/s]")
    ax_w.set(xlabel="sigma", ylabel="flutter frequency omega_f [rad/s]")
    for ax in (ax_v, ax_w):
        ax.grid(True, alpha=0.3)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=8)
    fig.suptitle(title)
    fig.tight_layout()
    return _save(fig, path)
