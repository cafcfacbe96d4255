"""Run a case's SSP file (written by ``sharpfmu build``) in libcosim, its own master
(fixed step, every FMU steps in parallel, outputs passed on after the step).

    sharpfmu build cases/hale.toml --out build/hale
    python examples/libcosim_ssp.py build/hale/system.ssp --steps 50
"""
import argparse
import zipfile
from xml.etree import ElementTree as ET

from libcosimpy.CosimExecution import CosimExecution
from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
from libcosimpy.CosimObserver import CosimObserver

p = argparse.ArgumentParser()
p.add_argument("ssp", help="the .ssp file")
p.add_argument("--steps", type=int, default=20)
args = p.parse_args()
log_output_level(CosimLogLevel.WARNING)

with zipfile.ZipFile(args.ssp) as z:  # the communication step, from the OSP annotation
    ssd = ET.fromstring(z.read("SystemStructure.ssd"))
dt = float(ssd.find(".//{http://opensimulationplatform.com/SSP/OSPAnnotations}FixedStepAlgorithm").get("baseStepSize"))

ex = CosimExecution.from_ssp_file(args.ssp, step_size=int(round(dt * 1e9)))
observer = CosimObserver.create_last_value()
ex.add_observer(observer)
assert ex.step(args.steps), "libcosim: a step failed (see the log)"


def real(slave, *names):
    index = ex.slave_index_from_instance_name(slave)
    refs = {v.name.decode(): v.reference for v in ex.slave_variables(index)}
    return observer.last_real_values(index, [refs[n] for n in names])


print(f"t = {args.steps * dt:.6g} s")
print("R_tip_G =", real("beam", "R_tip_G[1]", "R_tip_G[2]", "R_tip_G[3]"))
if "flightdyn" in {s.name.decode() for s in ex.slave_infos()}:
    print("v_G =", real("flightdyn", "v_G[1]", "v_G[2]", "v_G[3]"))
