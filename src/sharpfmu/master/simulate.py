"""Coupled time-domain simulation of a case's FMUs (Sec. IV.C, V.D): ``simulate(case, out)``.

One communication step of ``dt`` is one Newmark step of the beam. The units step in the
order flightdyn, uvlm, beam under a scheme of ``sharpfmu.master.cosim.SCHEMES`` (flightdyn first: its
commands do not depend on the structure and reach the uvlm and beam in the same step); the
beam -> uvlm link sends the structural predictor ``x + dt x_dot`` of R_a and Psi. A trim
(``TrimResult`` or dict) starts the vehicle in trimmed level flight: the beam in the trimmed
deformed state with frame a pitched by alpha, the uvlm from its steady solution, flightdyn
with the trim commands. A rigid case (``[flight] dynamics = "rigid"``) is uvlm + flightdyn. Every
Real output of every unit is recorded, one column per FMU variable with its
modelDescription unit (``simulation.csv``, ``simulation.h5`` with h5py), written as the
run goes, with the passes and interface residual of each step. A rejected step stops the
run with a ``RunError`` naming the unit and time; the rows written are kept.
"""
from dataclasses import dataclass, field
from pathlib import Path
import re
import sys
import time

import numpy as np
from tqdm import tqdm

from sharpfmu.common.rotations import quat_to_rotation
from sharpfmu.common.vtk import Series
from sharpfmu.master import plots
from sharpfmu.master.build import NEEDS, build_case, communication_step
from sharpfmu.master.case import load_case
from sharpfmu.master.cosim import SCHEMES, LinearPredictor, StepRejected, Unit, links_by_name
from sharpfmu.master.cosim.schemes import StepReport
from sharpfmu.master.results import History
from sharpfmu.master.studies.common import RunError

UNIT_ORDER = ("flightdyn", "uvlm", "beam")  # stepping order: commands first, then predictor -> uvlm -> beam
INIT_ORDER = ("flightdyn", "beam", "uvlm")  # initial outputs passed on in initialization mode
PREDICTED = (("R_a", "R_a_dot"), ("Psi", "Psi_dot"))  # beam -> uvlm: value + dt rate
VTK_DATA = {"beam": ("R_a", "Psi", "R_a_dot", "Psi_dot"), "uvlm": ("F_a", "M_a")}  # nodal point data
_INDEX = re.compile(r"^(?P<base>[^\[]+)(\[(?P<index>[\d,]+)\])?$")


def fmu_paths(case_path, fmu_dir, rebuild=False) -> dict:
    """{unit: path} of the case's FMUs in ``fmu_dir``: reused when every one is there and newer
    than the case file, else (or with ``rebuild``) built there by ``sharpfmu.master.build``."""
    fmu_dir, case_path = Path(fmu_dir), Path(case_path)
    found = {u: fmu_dir / f"{u}.fmu" for u in UNIT_ORDER if (fmu_dir / f"{u}.fmu").exists()}
    case = load_case(case_path)
    needed = {u for u in UNIT_ORDER if NEEDS.get(u, lambda _: True)(case)}
    fresh = found and all(p.stat().st_mtime >= case_path.stat().st_mtime for p in found.values())
    if rebuild or not fresh or set(found) != needed:
        built = build_case(case_path, fmu_dir)
        return {u: built[u] for u in UNIT_ORDER if u in built}
    return found


def trim_start(result) -> dict:
    """A TrimResult as simulate's ``trim`` dict: {alpha, delta_NAME, thrust} and its deformed
    state ``R_a``, ``Psi`` (n, 3). The beam must run at the trim's sigma (``start``)."""
    values = result.start_values()
    values.update(R_a=np.array(result.state.R_a), Psi=np.array(result.state.Psi))
    return values


def structured(name, value) -> dict:
    """{name[i,j]: x} of an array ``value`` (1-based structured names); a scalar stays {name: value}."""
    a = np.asarray(value)
    if a.ndim == 0:
        return {name: value.item() if hasattr(value, "item") else value}
    return {f"{name}[{','.join(str(i + 1) for i in idx)}]": float(a[idx]) for idx in np.ndindex(*a.shape)}


def start_values(case, units, trim=None, start=None) -> dict:
    """{unit: {name: start value}} from a trim ``trim`` (TrimResult, or a dict {alpha [rad],
    delta_NAME [rad], thrust [N] per engine, optionally R_a, Psi (n, 3): the trimmed deformed
    state}) and explicit ``start`` {unit: {name: value or array}} (applied last).

    Trimmed level flight as the trim solved it: the free stream horizontal (uvlm ``alpha`` = 0)
    and frame a pitched nose-up by alpha, owned by the free-flying beam (``quat_0``, with
    ``R_a_0``/``Psi_0`` from the trim's state) or by the rigid flightdyn (``attitude_0``);
    without a frame owner (clamped cases) the uvlm's free stream is tilted by alpha instead.
    The uvlm starts from its steady solution. Controls and thrust go to flightdyn's trim
    parameters when it is there, else straight to the uvlm / beam inputs."""
    from sharpfmu.master.trim import pitch_quat
    values = {u: {} for u in units}
    if trim is not None and hasattr(trim, "start_values"):
        trim = trim_start(trim)
    if trim:
        alpha = float(trim["alpha"])
        free_beam = "beam" in units and case.boundary.free_flight
        rigid = "beam" not in units and "flightdyn" in units and case.flight.dynamics == "rigid"
        if free_beam:
            values["beam"].update(structured("quat_0", pitch_quat(alpha)))
            for key in ("R_a", "Psi"):
                if key in trim:
                    values["beam"].update(structured(f"{key}_0", np.asarray(trim[key], float)))
        elif rigid:
            values["flightdyn"]["attitude_0[2]"] = alpha
        if "uvlm" in units:
            values["uvlm"].update(alpha=0.0 if free_beam or rigid else alpha, steady_start=True)
        controls = [c for c in case.controls]
        for key, value in trim.items():
            if key.startswith("delta_"):
                name = key[len("delta_"):]
                if name not in controls:
                    raise KeyError(f"trim: {key!r} is not a control surface of {case.name} ({controls})")
                target = ("flightdyn", f"delta_trim[{controls.index(name) + 1}]") if "flightdyn" in units \
                    else ("uvlm", key)
                values[target[0]][target[1]] = float(value)
        for k, value in enumerate(np.atleast_1d(trim.get("thrust", []))):
            target = ("flightdyn", f"thrust_trim[{k + 1}]") if "flightdyn" in units else ("beam", f"thrust[{k + 1}]")
            values[target[0]][target[1]] = float(value)
    for unit, named in (start or {}).items():
        if unit not in values:
            raise KeyError(f"start: no unit {unit!r} (units: {', '.join(units)})")
        for name, value in named.items():
            values[unit].update(structured(name, value) if np.ndim(value) else {name: value})
    return values


def _groups(unit):
    """Real outputs of a unit grouped by base name: [(base, unit string, shape, slice)] and the refs."""
    groups, names = {}, unit.names("output")
    for n in names:
        m = _INDEX.match(n)
        idx = tuple(int(i) for i in m["index"].split(",")) if m["index"] else ()
        groups.setdefault(m["base"], []).append(idx)
    out, start = [], 0
    for base, indices in groups.items():
        shape = tuple(max(i[d] for i in indices) for d in range(len(indices[0]))) or (1,)
        out.append((base, unit.variables[names[start]].unit or "1", shape, slice(start, start + len(indices))))
        start += len(indices)
    return out, unit.refs(names)


class CoupledSystem:
    """The case's FMUs as Units, linked by name, initialised together, advanced by a scheme.

    ``fmus`` {unit: path}; ``scheme`` a key of SCHEMES; ``start`` {unit: {name: value}};
    ``predictor``: extrapolate the beam -> uvlm link; ``tol``, ``max_passes``: strong coupling.
    """

    def __init__(self, fmus, scheme="gauss-seidel", start=None, predictor=True, t0=0.0, tol=1e-6, max_passes=20):
        if scheme not in SCHEMES:
            raise ValueError(f"scheme: expected one of {', '.join(SCHEMES)}, got {scheme!r}")
        self.units = {u: Unit(fmus[u], u) for u in UNIT_ORDER if u in fmus}
        try:
            self._initialize(t0, start or {})
        except Exception:
            self.close()
            raise
        units = list(self.units.values())
        self.links = links_by_name(units)
        link = {(ln.src.name, ln.dst.name): ln for ln in self.links}
        predictors = {link["beam", "uvlm"]: LinearPredictor(link["beam", "uvlm"], PREDICTED)} \
            if predictor and ("beam", "uvlm") in link else {}
        options = {"relaxed": link["uvlm", "beam"], "tol": tol, "max_passes": max_passes} if scheme == "strong" else {}
        self.scheme = SCHEMES[scheme](units, self.links, predictors=predictors, **options)
        self.groups = {u: _groups(unit) for u, unit in self.units.items()}
        self.keys = [(u, g[0]) for u, (groups, _) in self.groups.items() for g in groups]  # of columns()

    def _initialize(self, t0, start):
        for name, unit in self.units.items():
            unit.enter_initialization(t0, start.get(name))
        links = links_by_name(list(self.units.values()))
        _check_single_source(links)
        for src in INIT_ORDER:
            for ln in links:
                if ln.src.name == src:
                    ln.transfer()
        for unit in self.units.values():
            unit.fmu.exitInitializationMode()

    def step(self, t, dt) -> StepReport:
        return self.scheme.step(t, dt)

    def columns(self):
        """(name, unit, shape) of every recorded output, (unit, base name) as ``keys``; a name two
        units output is prefixed 'unit.'."""
        count = {}
        for groups, _ in self.groups.values():
            for base, *_ in groups:
                count[base] = count.get(base, 0) + 1
        return [(base if count[base] == 1 else f"{u}.{base}", unit_str, shape)
                for u, (groups, _) in self.groups.items() for base, unit_str, shape, _ in groups]

    def outputs(self):
        """{unit: {base name: array of its shape}} of the current outputs (one getReal per unit)."""
        out = {}
        for u, (groups, refs) in self.groups.items():
            v = self.units[u].get(refs)
            out[u] = {base: v[sl].reshape(shape) for base, _, shape, sl in groups}
        return out

    def close(self):
        for unit in self.units.values():
            unit.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def _check_single_source(links):
    """Refuse an input that two units output (e.g. v_a from a rigid flightdyn and a beam)."""
    seen = {}
    for ln in links:
        for name in ln.dst_names:
            key = (ln.dst.name, name)
            if key in seen:
                raise ValueError(f"{ln.dst.name} input {name!r} is an output of both {seen[key]} and {ln.src.name}: "
                                 "a rigid case ([flight] dynamics = 'rigid') runs uvlm + flightdyn without a beam")
            seen[key] = ln.src.name


@dataclass
class SimulationResult:
    """Files written {label: Path}, steps done, final time [s], passes per step, wall time [s]
    of the stepping, and of each unit's doSteps {unit: s}."""
    files: dict
    n_steps: int
    t: float
    passes: np.ndarray
    wall_time: float
    unit_time: dict = field(default_factory=dict)


def _time_grid(case, dt, t_end):
    """dt (sharpfmu.master.build.communication_step) and number of steps to t_end (else the case's)."""
    d = case.study.dynamic
    dt = communication_step(case, dt)
    t_end = t_end or case.study.simulate.t_end or (d.t_end if d else None)
    if dt is None or t_end is None:
        raise RunError(f"simulate: {case.name} has no [study.dynamic]: give dt and t_end")
    return dt, int(np.ceil(t_end / dt - 1e-9))


def simulate(case_path, out, fmu_dir=None, scheme="gauss-seidel", dt=None, t_end=None, trim=None, start=None,
             predictor=True, tol=1e-6, max_passes=20, vtk_every=0, plots_on=True, quiet=True):
    """Run the case's FMUs coupled from t = 0 to ``t_end`` in steps of ``dt``; results in ``out``.

    ``fmu_dir``: where the FMUs are (reused) or built (default ``out``/fmus); ``trim``: a trim
    (TrimResult, or a dict {alpha, delta_NAME, thrust[, R_a, Psi]}) to start from (start_values;
    run the beam at the trim's sigma through ``start``); ``start`` {unit: {name: value}};
    ``vtk_every``: ParaView files of the beam (written here) and of the lattice and wake
    (written by the uvlm FMU, parameters vtk_dir and vtk_every) every that many steps
    (0: none), in ``out``/paraview. Returns a
    SimulationResult; raises RunError when a unit rejects a step (rows so far kept).
    """
    case = load_case(case_path)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    dt, n_steps = _time_grid(case, dt, t_end)
    fmus = fmu_paths(case_path, fmu_dir or out / "fmus")
    files, passes, t = {}, [], 0.0
    values = start_values(case, fmus, trim, start)
    if vtk_every:
        (out / "paraview").mkdir(exist_ok=True)
        if "uvlm" in fmus:
            values["uvlm"].update(vtk_dir=str((out / "paraview").resolve()), vtk_every=vtk_every)
    with CoupledSystem(fmus, scheme, values, predictor, 0.0, tol, max_passes) as system:
        columns = [("t", "s", 1), ("passes", "1", 1), ("residual", "1", 1)] + system.columns()
        vtk = Series(out / "paraview" / "beam") if vtk_every and "beam" in fmus else None
        if vtk:
            files["paraview"] = vtk.path
        if vtk_every and "uvlm" in fmus:
            files["paraview_lattice"] = out / "paraview" / "lattice.pvd"
            files["paraview_wake"] = out / "paraview" / "wake.pvd"
        bar = tqdm(total=n_steps, unit="step", desc=f"{case.name} {scheme}", file=sys.stderr,
                   disable=quiet or not sys.stderr.isatty())
        t_wall = time.perf_counter()
        try:
            with History(out / "simulation", columns) as history:
                files.update({p.suffix[1:]: p for p in history.paths})
                _record(history, system, vtk, 0, t, StepReport(passes=0), case.structure.connectivity)
                for k in range(1, n_steps + 1):
                    try:
                        report = system.step(t, dt)
                    except StepRejected as e:
                        raise RunError(f"simulate: step {k} of {n_steps}: {e}. The {k} rows written so far "
                                       f"are kept in {files['csv']}") from None
                    t = k * dt
                    passes.append(report.passes)
                    _record(history, system, vtk if vtk and k % vtk_every == 0 else None, k, t, report,
                            case.structure.connectivity)
                    bar.update()
        finally:
            bar.close()
        wall = time.perf_counter() - t_wall
        unit_time = {u: unit.step_time for u, unit in system.units.items()}
    if plots_on and "flightdyn" in fmus and "beam" in fmus:
        files["velocities_plot"] = plots.history(files["csv"], out / "simulation.png", title=case.name)
    return SimulationResult(files, n_steps, t, np.array(passes, dtype=int), wall, unit_time)


def _record(history, system, vtk, k, t, report, connectivity):
    """One history row (and the beam's ParaView file, elements ``connectivity``, if ``vtk``)."""
    outputs = system.outputs()
    row = {"t": t, "passes": report.passes, "residual": report.residual}
    for (name, _, _), (unit, base) in zip(history.writers[0].columns[3:], system.keys):
        row[name] = outputs[unit][base]
    history.write(row)
    if vtk is not None:
        beam = outputs["beam"]
        X_G = beam["p_G"] + beam["R_a"] @ quat_to_rotation(beam["quat"]).T
        data = {n: outputs[u][n] for u, names in VTK_DATA.items() if u in outputs for n in names}
        vtk.add(k, t, X_G, lines=connectivity, point_data=data)
