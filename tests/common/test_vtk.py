"""sharpfmu.common.vtk: PolyData files and .pvd series (what ParaView reads)."""
from xml.etree import ElementTree as ET

import numpy as np

from sharpfmu.common.vtk import Series, grid_quads, write_vtp


def test_grid_quads_cover_a_structured_grid_once():
    quads = grid_quads((2, 3))                     # 3 x 4 points
    assert quads.shape == (6, 4)
    assert np.array_equal(quads[0], [0, 1, 5, 4]) and np.array_equal(quads[-1], [6, 7, 11, 10])
    edges = {tuple(sorted((q[i], q[(i + 1) % 4]))) for q in quads for i in range(4)}
    assert len(edges) == 3 * 3 + 2 * 4             # shared edges once: (m + 1) n + m (n + 1)


def test_vtp_holds_points_lines_polys_and_data(tmp_path):
    X = np.arange(12.0).reshape(4, 3)
    path = write_vtp(tmp_path / "a.vtp", X, lines=[[0, 1]], polys=[[0, 1, 2, 3]],
                     point_data={"u": X}, cell_data={"g": [1.0, 2.0]})
    piece = ET.parse(path).getroot().find("PolyData/Piece")
    assert (piece.get("NumberOfPoints"), piece.get("NumberOfLines"), piece.get("NumberOfPolys")) == ("4", "1", "1")
    assert [float(v) for v in piece.find("Points/DataArray").text.split()] == list(X.ravel())
    assert piece.find("Polys/DataArray[@Name='offsets']").text == "4"
    assert piece.find("CellData/DataArray").text == "1.0 2.0"


def test_series_replaces_a_repeated_step_and_drops_later_ones(tmp_path):
    """A rolled-back co-simulation step writes its time again: the .pvd lists it once and
    forgets the steps after it."""
    s = Series(tmp_path / "w")
    for k, t in enumerate((0.0, 0.1, 0.2)):
        s.add(k, t, np.zeros((1, 3)))
    s.add(1, 0.1, np.ones((1, 3)))
    listed = [(d.get("timestep"), d.get("file")) for d in ET.parse(s.path).getroot().iter("DataSet")]
    assert listed == [("0.0", "w_00000.vtp"), ("0.1", "w_00001.vtp")]
