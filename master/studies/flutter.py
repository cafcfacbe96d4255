"""Flutter study of a clamped case (Sec. IV.C, V.B): ``[study.flutter]`` speeds, the linear
aeroelastic system about the undeformed or static aeroelastic reference at each speed
(dt = c / (M V): a wake panel per chordwise panel), the least-damped modes, the flutter
speed and frequency refined at the damping crossing. Writes flutter_modes.csv (one row per
speed and mode, as the sweep goes), flutter.csv (the result), flutter.png (V-g and V-f,
Figure 7) and, with ``mode_shape``, paraview/flutter_mode.pvd (the flutter mode over one
period)."""
import matplotlib.pyplot as plt
import numpy as np

from fmus.common.vtk import Series
from master.linear.build import clamped_reference, flight_params, linearise, undeformed_model_at
from master.linear.flutter import StabilityError, flutter_search, modes
from master.plots import _save
from master.results import History
from master.studies.common import RunError

MODE_COLUMNS = [("V", "m/s", 1), ("mode", "1", 1), ("Re_s", "1/s", 1), ("omega", "rad/s", 1), ("zeta", "1", 1)]


def model_at(case, settings, sigma=None):
    """V -> AeroelasticSystem of a clamped ``case`` at speed V under FlutterSettings ``settings``
    (about the undeformed wing: one linear UVLM moved from speed to speed)."""
    if settings.reference == "undeformed":
        return undeformed_model_at(case, settings.rho, settings.alpha, sigma)

    def at(V):
        params, dt = flight_params(case, V, settings.rho, settings.alpha)
        state, loads = clamped_reference(case, params, dt, sigma, deformed=True)
        return linearise(case, state, loads, params, np.zeros(params.n_controls), dt, sigma)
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


def write_mode_shape(system, case, path_stem, band=(0.0, np.inf), n_frames=16):
    """ParaView series of the least-damped mode in the frequency ``band`` of ``system`` over one
    period: the beam nodes displaced by Re(phi e^{i phase}), largest displacement 5 % of the span."""
    m = modes(system, vectors=True)
    _, k = m.growth(*band)
    phi = m.vectors[:system.n_S, k]
    dq, _ = system.beam.increments(phi.real)[:2]
    dq_i, _ = system.beam.increments(phi.imag)[:2]
    R0 = case.structure.R0_a
    span = np.ptp(R0, axis=0).max()
    amp = np.abs(dq[:, :3] + 1j * dq_i[:, :3]).max()
    scale = 0.05 * span / max(amp, 1e-300)
    series = Series(path_stem)
    for f, phase in enumerate(np.linspace(0, 2 * np.pi, n_frames, endpoint=False)):
        d = scale * (np.cos(phase) * dq - np.sin(phase) * dq_i)
        series.add(f, phase / max(m.omega[k], 1e-300), R0 + d[:, :3], lines=case.structure.connectivity,
                   point_data={"dR_a": d[:, :3], "dPsi": d[:, 3:]})
    return series.path


def run(r):
    """Sweep, refine, write tables and plots; the flutter point in the run's files."""
    case, s = r.case, r.case.study.flutter
    if case.boundary.free_flight:
        raise RunError("flutter: the flutter study is for clamped cases; a free-flying vehicle is linearised "
                       "about its trim (master.linear.aircraft)")
    at = model_at(case, s, r.sigma)
    mode_path = r.out / "flutter_modes.csv"
    with History(r.out / "flutter_modes", MODE_COLUMNS, hdf5=False) as table:
        def on_speed(V, m, g, k):
            print(f"flutter: V = {V:.4g} m/s: max Re s = {g:+.4g} 1/s at {m.omega[k]:.4g} rad/s")
            for i in m.band(s.omega_min, s.omega_max):
                table.write({"V": V, "mode": i, "Re_s": m.s[i].real, "omega": m.omega[i], "zeta": m.zeta[i]})

        try:
            result = flutter_search(at, s.speeds, s.modes, s.omega_min, s.omega_max, s.tolerance, on_speed)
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
    if result.V_f is None:
        print(f"flutter: no flutter between {s.speeds[0]:g} and {s.speeds[-1]:g} m/s")
    else:
        print(f"flutter: V_f = {result.V_f:.2f} m/s, omega_f = {result.omega_f:.2f} rad/s "
              f"({len(result.speeds) + len(result.refinement)} speeds)")
        if s.mode_shape:
            (r.out / "paraview").mkdir(exist_ok=True)
            r.files["flutter_mode"] = write_mode_shape(at(result.V_f), case, r.out / "paraview" / "flutter_mode",
                                                          (s.omega_min, s.omega_max))
    if r.plots:
        r.files["flutter_plot"] = plot(result, r.out / "flutter.png", f"{case.name}: V-g and V-f",
                                       (s.omega_min, s.omega_max))
