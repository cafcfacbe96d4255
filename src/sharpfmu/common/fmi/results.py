"""The FMU's own results file: time and every Real output after each doStep, at full precision.

Set the String parameter ``results_csv`` to a path and the FMU writes it as it goes (a row per
communication point, appended and flushed, so a failure or an interrupt keeps the rows before):
for hosts whose recorders round (the ecos command line writes 6 decimals) or record nothing.
A rollback (fmi2SetFMUstate) does not remove rows: a time written twice means a repeated step.
"""
import csv
from pathlib import Path


class ResultsFile:
    """CSV at ``path``: header ``time,<output names>`` (quoted: R_a[1,2]), then rows of floats
    written with repr (17 significant digits, read back bit for bit)."""

    def __init__(self, path, names):
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        with self.path.open("w", newline="") as f:
            csv.writer(f).writerow(["time", *names])

    def write(self, t: float, values):
        with self.path.open("a") as f:
            f.write(",".join(map(repr, [float(t), *map(float, values)])) + "\n")
