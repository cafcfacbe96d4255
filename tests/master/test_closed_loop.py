"""Closed loop (issue 11, item 6): the uvlm's density follows flightdyn's altitude, linked port by
port by the master and in the SSP file."""
from pathlib import Path
import sys
import zipfile

import numpy as np
import pytest

from sharpfmu.flightdyn.atmosphere import isa
from sharpfmu.master.build import build_case
from sharpfmu.master.cosim.ssp import SSD
from sharpfmu.master.cosim.system import CoupledSystem

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tests" / "flightdyn"))
from cases import write_case  # noqa: E402


@pytest.fixture(scope="module")
def rigid(tmp_path_factory):
    """uvlm + rigid flightdyn of wing_tail at the ISA of 20 km, climbing (tests/flightdyn/cases.py)."""
    out = tmp_path_factory.mktemp("rigid")
    return build_case(write_case(out, "rigid", gravity=False), out)


def test_the_uvlm_density_follows_the_altitude(rigid):
    """flightdyn's rho (ISA 1976 at altitude_0 + p_G[3]) is the uvlm's rho input at every step,
    linked by the master and connected in the SSP file; the document's 0.0889 is only its start."""
    with zipfile.ZipFile(rigid["ssp"]) as z:
        text = z.read(SSD).decode()
    assert ('startElement="flightdyn" startConnector="rho" endElement="uvlm" endConnector="rho"') in text
    with CoupledSystem({u: rigid[u] for u in ("uvlm", "flightdyn")}, "gauss-seidel") as system:
        uvlm = system.units["uvlm"]
        for k in range(6):
            system.step(k * 0.005, 0.005)
            out = system.outputs()["flightdyn"]
            rho_in = uvlm.get(uvlm.refs(["rho"]))[0]
            assert rho_in == out["rho"][0] == pytest.approx(isa(out["altitude"][0]).rho, rel=1e-12)
        assert out["altitude"][0] > 20000.0 and rho_in < isa(20000.0).rho
