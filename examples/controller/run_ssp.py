"""Run the closed-loop SSP file (closed_loop.py writes it) in libcosim and print the final line
of closed_loop.final_line, to compare with our master's and another host's (e.g. ecos).

    python examples/controller/run_ssp.py build/loop/closed_loop.ssp --steps 10
"""
import argparse

from libcosimpy.CosimExecution import CosimExecution
from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
from libcosimpy.CosimObserver import CosimObserver

from closed_loop import OUTPUTS, final_line
from sharpfmu.master.cosim.ssp import step_size

p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
p.add_argument("ssp", help="the .ssp file")
p.add_argument("--steps", type=int, default=10)
args = p.parse_args()
log_output_level(CosimLogLevel.WARNING)

dt = step_size(args.ssp)
ex = CosimExecution.from_ssp_file(args.ssp, step_size=int(round(dt * 1e9)))
observer = CosimObserver.create_last_value()
ex.add_observer(observer)
assert ex.step(args.steps), "libcosim: a step failed (see the log)"
values = []
for unit, name in OUTPUTS:
    index = ex.slave_index_from_instance_name(unit)
    refs = {v.name.decode(): v.reference for v in ex.slave_variables(index)}
    values.append(float(observer.last_real_values(index, [refs[name]])[0]))
print(final_line(args.steps * dt, values))
