"""ParaView files of the UVLM state: the lattice (panel corners, Gamma_b and panel forces
per panel) and the wake (ring corners, Gamma_w per ring), all surfaces in one file each,
positions in G. Written by the UVLM FMU (parameters vtk_dir, vtk_every)."""
from pathlib import Path

import numpy as np

from sharpfmu.common.vtk import Series, grid_quads


def _stacked(grids):
    """Points (sum of grid sizes, 3) and quads (indices) of several structured grids (m+1, n+1, 3)."""
    points, quads, start = [], [], 0
    for X in grids:
        points.append(X.reshape(-1, 3))
        quads.append(grid_quads(X.shape[:2] - np.array([1, 1])) + start)
        start += X.shape[0] * X.shape[1]
    return np.concatenate(points), np.concatenate(quads)


class UVLMSeries:
    """lattice_NNNNN.vtp / wake_NNNNN.vtp under ``folder`` with lattice.pvd and wake.pvd."""

    def __init__(self, folder):
        folder = Path(folder)
        folder.mkdir(parents=True, exist_ok=True)
        self.lattice, self.wake = Series(folder / "lattice"), Series(folder / "wake")

    def add(self, step, state, surface_index):
        """Write ``state`` (a UVLMState) as step ``step``; ``surface_index`` (n_panels,) numbers
        the surface of every bound panel (cell data ``surface``)."""
        X, quads = _stacked([g.X_G for g in state.geometry])
        self.lattice.add(step, state.t, X, polys=quads,
                         cell_data={"Gamma_b": state.Gamma_b, "Gamma_b_dot": state.Gamma_b_dot,
                                    "surface": surface_index})
        wakes = [w for w in state.wakes if w.n_rows]
        if wakes:
            X, quads = _stacked([w.active_corners for w in wakes])
            self.wake.add(step, state.t, X, polys=quads,
                          cell_data={"Gamma_w": np.concatenate([w.active_Gamma.ravel() for w in wakes])})
