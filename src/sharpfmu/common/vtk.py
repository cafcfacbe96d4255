"""ParaView output: VTK XML PolyData (.vtp) files and a .pvd time series of them.

Plain numpy + xml (ASCII data arrays), no VTK dependency. A PolyData piece holds points,
polylines (beam elements) and polygons (vortex rings), with point and cell data arrays.
"""
from pathlib import Path
from xml.etree import ElementTree as ET

import numpy as np


def _array(parent, name, values, dtype="Float64"):
    a = np.asarray(values, dtype=float if dtype == "Float64" else np.int64)
    a = a.reshape(a.shape[0] if a.ndim else 1, -1)
    el = ET.SubElement(parent, "DataArray", type=dtype, Name=name, NumberOfComponents=str(a.shape[1]),
                       format="ascii")
    el.text = " ".join(repr(float(x)) if dtype == "Float64" else str(int(x)) for x in a.ravel())


def _cells(piece, tag, cells):
    """Connectivity and offsets of ``cells`` (k, nodes per cell) under ``tag`` (Lines, Polys)."""
    cells = np.asarray(cells, dtype=int).reshape(len(cells), -1)
    el = ET.SubElement(piece, tag)
    _array(el, "connectivity", cells.ravel(), "Int64")
    _array(el, "offsets", cells.shape[1] * np.arange(1, len(cells) + 1), "Int64")


def write_vtp(path, X_G, lines=(), polys=(), point_data=None, cell_data=None):
    """One .vtp file: points ``X_G`` (n, 3); ``lines`` (k, nodes) polylines and ``polys``
    (m, corners) polygons, indices into X_G; ``point_data`` {name: (n, c)}; ``cell_data``
    {name: (k + m, c)}, lines first then polygons (VTK's cell order)."""
    X_G = np.asarray(X_G, dtype=float).reshape(-1, 3)
    root = ET.Element("VTKFile", type="PolyData", version="1.0", byte_order="LittleEndian")
    piece = ET.SubElement(ET.SubElement(root, "PolyData"), "Piece", NumberOfPoints=str(len(X_G)),
                          NumberOfLines=str(len(lines)), NumberOfPolys=str(len(polys)), NumberOfVerts="0",
                          NumberOfStrips="0")
    _array(ET.SubElement(piece, "Points"), "X_G", X_G)
    for tag, cells in (("Lines", lines), ("Polys", polys)):
        if len(cells):
            _cells(piece, tag, cells)
    for tag, data in (("PointData", point_data), ("CellData", cell_data)):
        el = ET.SubElement(piece, tag)
        for name, values in (data or {}).items():
            _array(el, name, values)
    ET.ElementTree(root).write(path, xml_declaration=True, encoding="utf-8")
    return Path(path)


def grid_quads(shape):
    """Polygons (m * n, 4) of a structured grid of (m + 1, n + 1) points, row-major point order."""
    m, n = shape
    i, j = np.meshgrid(np.arange(m), np.arange(n), indexing="ij")
    p = i * (n + 1) + j
    return np.stack([p, p + 1, p + n + 2, p + n + 1], axis=-1).reshape(-1, 4)


class Series:
    """``stem``_NNNNN.vtp files and ``stem``.pvd listing them with their times, rewritten on
    each add so that an interrupted run leaves a valid series. Adding at a time already
    listed replaces that entry and drops later ones (a rolled-back co-simulation step)."""

    def __init__(self, stem):
        self.stem, self.entries = Path(stem), {}

    @property
    def path(self):
        return self.stem.with_suffix(".pvd")

    def add(self, step, t, X_G, **pieces):
        """Write step ``step`` at time ``t`` (write_vtp arguments in ``pieces``) and the .pvd."""
        vtp = write_vtp(self.stem.parent / f"{self.stem.name}_{step:05d}.vtp", X_G, **pieces)
        self.entries = {time: name for time, name in self.entries.items() if time < t}
        self.entries[float(t)] = vtp.name
        root = ET.Element("VTKFile", type="Collection", version="1.0")
        coll = ET.SubElement(root, "Collection")
        for time, name in sorted(self.entries.items()):
            ET.SubElement(coll, "DataSet", timestep=repr(time), part="0", file=name)
        ET.ElementTree(root).write(self.path, xml_declaration=True, encoding="utf-8")
        return vtp
