"""A controller FMU of another tool in the loop of the HALE (docs/fmi.md, "A controller in the loop").

The HALE of cases/hale_doublet.toml is trimmed as ``sharpfmu run`` does (nonlinear trim at the
case's sigma), its FMUs are built and joined by the altitude hold of altitude_hold.py (a plain
pythonfmu slave, built here) through explicit connections; one SSP file holds all four FMUs with
the trimmed start values, and our master runs the same system (CoupledSystem with a further FMU).

    python examples/controller/closed_loop.py build/loop --steps 10     # build, SSP, our master (Jacobi)
    python examples/controller/run_ssp.py build/loop/closed_loop.ssp --steps 10   # the SSP in libcosim
    python examples/controller/closed_loop.py build/loop --figure       # Figure 11's doublet, with and without

Both runs end with the line of ``final_line`` (the same outputs, repr floats) for comparison;
libcosim's fixed-step master is Jacobi without predictor, the scheme of the master run here.
"""
import argparse
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from altitude_hold import AltitudeHold
from sharpfmu.common.fmi import build_fmu
from sharpfmu.master.analyses.trim import TrimProblem, trim
from sharpfmu.master.build import build_case, communication_step
from sharpfmu.master.case import load_case
from sharpfmu.master.cosim import Connection
from sharpfmu.master.cosim.ssp import write_ssp
from sharpfmu.master.cosim.start import start_values
from sharpfmu.master.cosim.system import CoupledSystem

HERE = Path(__file__).resolve().parent
CASE = HERE.parents[1] / "cases" / "hale_doublet.toml"
CONTROLLER = "controller"
# flightdyn outputs -> controller inputs (altitude_hold.INPUTS)
SENSORS = (("altitude", "h"), ("euler[2]", "theta"), ("omega_G[2]", "q"), ("v_G[3]", "h_dot"))
# (unit, FMI name) printed by final_line: what the controller sees and commands
OUTPUTS = (("flightdyn", "altitude"), ("flightdyn", "euler[2]"), ("flightdyn", "delta_elevator"),
           (CONTROLLER, "delta"), (CONTROLLER, "I"), ("beam", "R_tip_G[3]"))


def build_controller(out_dir) -> Path:
    """out_dir/controller.fmu of altitude_hold.py, a plain pythonfmu slave, built by sharpfmu's
    builder so that it gets the Linux loader (C/C++ hosts such as ecos) and the work-around of
    pythonfmu 0.7.0's release of the entry namespace (docs/fmi.md); the script rides along in
    resources/ (FMU state by its variables)."""
    return build_fmu(AltitudeHold, CONTROLLER, out_dir, resources=[HERE / "altitude_hold.py"],
                     canGetAndSetFMUstate=True, canSerializeFMUstate=True)


def connections(case, control="elevator") -> tuple:
    """The controller's Connections: flightdyn's sensors to its inputs, its delta to the
    flightdyn input delta_input[k] of ``control`` (k its channel, 1-based)."""
    k = list(case.controls).index(control) + 1
    return tuple(Connection("flightdyn", src, CONTROLLER, dst) for src, dst in SENSORS) + (
        Connection(CONTROLLER, "delta", "flightdyn", f"delta_input[{k}]"),)


@dataclass(frozen=True)
class ClosedLoop:
    """The FMUs {unit: path} (controller first: it steps first), start values {unit: {name: value}},
    the controller's connections, the communication step dt [s], the SSP file and a label
    (case, sigma, trim)."""
    fmus: dict
    start: dict
    connections: tuple
    dt: float
    ssp: Path
    label: str


def closed_loop(out, case_path=CASE, sigma=None) -> ClosedLoop:
    """Trim the case (nonlinear, at ``sigma``, default the case's), build its FMUs and the
    controller into ``out``, write out/closed_loop.ssp with the trimmed start: the controller's
    set points are the trimmed flight (altitude of the start, pitch = trim alpha)."""
    out = Path(out)
    case = load_case(case_path)
    study = case.study
    result = trim(TrimProblem(case, sigma, study.trim, study.static_aeroelastic))
    built = build_case(case_path, out)
    fmus = {CONTROLLER: build_controller(out), **{u: built[u] for u in ("flightdyn", "uvlm", "beam")}}
    start = start_values(case, [u for u in fmus if u != CONTROLLER], result,
                         {"beam": {"sigma": sigma}} if sigma is not None else None)
    start[CONTROLLER] = {"h_ref": case.flight.altitude, "theta_ref": result.alpha}  # frame a starts at G's origin
    dt, wiring = communication_step(case), connections(case)
    ssp = write_ssp(out / "closed_loop.ssp", fmus, dt, start, name=f"{case.name}_closed_loop", connections=wiring)
    label = (f"{case.name}, sigma = {case.structure.stiffness_scale if sigma is None else sigma:g}, trim alpha "
             f"{np.degrees(result.alpha):.2f} deg, elevator {np.degrees(result.delta):.2f} deg")
    return ClosedLoop(fmus, start, wiring, dt, ssp, label)


def value(system, unit, name):
    """The current value of the Real variable ``name`` of ``unit`` in a CoupledSystem."""
    u = system.units[unit]
    return float(u.get(u.refs([name]))[0])


def final_line(t, values) -> str:
    """'final t=... unit.name=value ...' of the OUTPUTS (repr floats), what both runs print."""
    return f"final t={t!r} " + " ".join(f"{u}.{n}={v!r}" for (u, n), v in zip(OUTPUTS, values))


def run_master(loop, steps, scheme="jacobi", predictor=False, controller=True) -> dict:
    """Run the closed loop (``controller`` False: the case's FMUs alone, the same start) for
    ``steps`` steps; histories {"t", "altitude", "delta_elevator", "theta" and with the controller
    its output "delta"} (steps + 1,) and the final OUTPUTS values ("final", None without it)."""
    fmus = loop.fmus if controller else {u: p for u, p in loop.fmus.items() if u != CONTROLLER}
    start = {u: v for u, v in loop.start.items() if u in fmus}
    keys = (("altitude", "flightdyn", "altitude"), ("delta_elevator", "flightdyn", "delta_elevator"),
            ("theta", "flightdyn", "euler[2]")) + ((("delta", CONTROLLER, "delta"),) if controller else ())
    history = {k: [] for k in ("t",) + tuple(key for key, _, _ in keys)}
    with CoupledSystem(fmus, scheme, start, predictor, connections=loop.connections if controller else ()) as system:
        for k in range(steps + 1):
            if k:
                system.step((k - 1) * loop.dt, loop.dt)
            history["t"].append(k * loop.dt)
            for key, unit, name in keys:
                history[key].append(value(system, unit, name))
        final = [value(system, u, n) for u, n in OUTPUTS] if controller else None
    return {**{k: np.array(v) for k, v in history.items()}, "final": final}


def figure(loop, path, t_end=10.0):
    """Altitude and elevator through the case's doublet with and without the controller (the
    case's scheme: Gauss-Seidel + predictor, as ``sharpfmu run``); the figure at ``path``."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    steps = int(round(t_end / loop.dt))
    runs = {"altitude hold": run_master(loop, steps, "gauss-seidel", True),
            "open loop": run_master(loop, steps, "gauss-seidel", True, controller=False)}
    fig, (ax_h, ax_d) = plt.subplots(2, 1, sharex=True, figsize=(7, 5.5))
    for label, h in runs.items():
        ax_h.plot(h["t"], h["altitude"] - h["altitude"][0], label=label)
        ax_d.plot(h["t"], np.degrees(h["delta_elevator"]), label=label)
    ax_h.set_ylabel("altitude change [m]")
    ax_d.set_ylabel("elevator [deg]")
    ax_d.set_xlabel("t [s]")
    ax_h.legend()
    ax_h.set_title(f"Fig. 11 elevator doublet, altitude-hold FMU in the loop\n{loop.label}", fontsize=10)
    for ax in (ax_h, ax_d):
        ax.grid(True, alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return runs


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("out", help="folder for the FMUs and closed_loop.ssp")
    p.add_argument("--steps", type=int, default=10, help="steps of the master run (Jacobi, as libcosim)")
    p.add_argument("--sigma", type=float, help="stiffness scale (default: the case's)")
    p.add_argument("--figure", help="also fly the 10 s doublet with and without the controller, figure here")
    args = p.parse_args()
    loop = closed_loop(args.out, sigma=args.sigma)
    print(f"SSP: {loop.ssp}")
    if args.figure:
        runs = figure(loop, args.figure)
        for label, h in runs.items():
            dh, elevator = h["altitude"] - h["altitude"][0], np.degrees(h["delta_elevator"])
            print(f"{label}: altitude change {dh.min():+.4f} .. {dh.max():+.4f} m, final {dh[-1]:+.4f} m; "
                  f"elevator {elevator.min():.3f} .. {elevator.max():.3f} deg")
    history = run_master(loop, args.steps)
    print(final_line(args.steps * loop.dt, history["final"]))


if __name__ == "__main__":
    main()
