"""Modal study: natural frequencies and mode shapes about the reference or the static state."""
from dataclasses import replace

import numpy as np

from sharpfmu.beam.assembly import BeamSystem
from sharpfmu.beam.loads import BeamLoads
from sharpfmu.beam.modal import modal_analysis
from sharpfmu.beam.state import BeamState
from sharpfmu.master import plots
from sharpfmu.master.results import write_table
from sharpfmu.master.studies.common import RunError

COLUMNS = [("mode", "1", 1), ("omega", "rad/s", 1), ("f", "Hz", 1)]


def run(r):
    """Write modal.csv (mode, omega, f) and modal_shapes.npz (omega, frequency_hz, shapes
    (n_modes, n_nodes, 6) [R_a, Psi], R_a of the configuration). A free-flying case is
    analysed free-free (its six rigid-body modes come first, at ~0 Hz)."""
    case, m = r.case, r.case.study.modal
    model = r.model()
    if case.boundary.free_flight:
        model = replace(model, clamped=())
    if m.about == "static":
        if r.static_state is None:
            raise RunError("modal: about = 'static' needs 'static' before 'modal' in study.run")
        state, loads = r.static_state, case.beam_loads()
    else:
        state, loads = BeamState.reference(model), BeamLoads()
    modes = modal_analysis(BeamSystem(model), state, m.n_modes, loads)
    r.modes = modes
    rows = [{"mode": k + 1, "omega": w, "f": f} for k, (w, f) in enumerate(zip(modes.omega, modes.frequency_hz))]
    r.files["modal"] = write_table(r.out / "modal.csv", COLUMNS, rows)
    r.files["modal_shapes"] = r.out / "modal_shapes.npz"
    np.savez(r.files["modal_shapes"], omega=modes.omega, frequency_hz=modes.frequency_hz,
             shapes=modes.shapes, R_a=state.R_a)
    print("modal: f [Hz] = " + ", ".join(f"{f:.5g}" for f in modes.frequency_hz))
    if r.plots:
        r.files["modal_plot"] = plots.frequencies(modes.frequency_hz, r.out / "modal.png",
                                                  title=f"{case.name}: natural frequencies (about {m.about})")
