"""A diverging loose step is redone strong (sharpfmu.master.cosim.redo, docs/coupling.md).

The case: cases/light_wing.toml, a light, flexible clamped wing (m = 0.75 kg/m, chord 1 m) in
dense air, rho = 4 kg/m3: the flat-plate added mass rho pi c^2 / 4 = 3.1 kg/m is about 4
times the structural mass, far above the limit of about 1 of the loose schemes (docs/coupling.md,
"Stability limits"). From rest, Gauss-Seidel diverges at once (measured): its loads jump by
2.1 times the largest load so far in step 2 (then steps 3 and 5) and the beam's Newton
iterations diverge in step 6; strong coupling converges."""
import itertools
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from sharpfmu.master.build import build_case
from sharpfmu.master.cli import main
from sharpfmu.master.cosim import StepRejected, UnitFailed
from sharpfmu.master.cosim.redo import Redo
from sharpfmu.master.cosim.schemes import StepReport, StrongCoupling
from sharpfmu.master.cosim.system import CoupledSystem
from sharpfmu.master.output.results import read_table

ROOT = Path(__file__).resolve().parents[2]
LIGHT_WING = ROOT / "cases" / "light_wing.toml"
DT = 0.01  # the case's: c / (M V), one wake panel per chordwise panel
REDONE = re.compile(r"WARNING sharpfmu\.master\.studies\.simulate: step (\d+) of (\d+) \(t = (\S+) s\): the "
                    r"gauss-seidel step diverged: (.+); redone strong from the states at t \((\d+) passes, residual "
                    r"(\S+)\); gauss-seidel again from the next step$")


@pytest.fixture(scope="module")
def light_wing(tmp_path_factory):
    """(the case switched off: redo_strong = false, folder of the case's FMUs), the FMUs built
    after both case files were written (so the runs reuse them)."""
    where = tmp_path_factory.mktemp("light_wing")
    off = where / "light_wing_off.toml"
    off.write_text(f'[case]\nbase = "{LIGHT_WING.as_posix()}"\n[study.simulate]\nredo_strong = false\n')
    build_case(LIGHT_WING, where / "fmus")
    return off, where / "fmus"


def cli(*args):
    return subprocess.run([sys.executable, "-m", "sharpfmu.master.cli", *map(str, args)], capture_output=True,
                          text=True, timeout=900)


def redone_lines(out):
    return [REDONE.search(line) for line in (out / "run.log").read_text().splitlines() if "WARNING" in line]


def test_a_diverging_loose_step_is_redone_strong_and_the_run_completes(light_wing, tmp_path):
    """The real command: step 2's load jump is caught, the step redone strong (one log line
    with the step, t and the reason), exit 0, the count in the summary and in run.log."""
    _, fmus = light_wing
    out = tmp_path / "on"
    p = cli("simulate", LIGHT_WING, "--fmus", fmus, "--out", out, "--t-end", 2 * DT, "--quiet", "--no-plots")
    assert p.returncode == 0, p.stderr
    assert p.stdout.rstrip().endswith("1 step redone strong (step 2)"), p.stdout
    [line] = redone_lines(out)
    assert line is not None, (out / "run.log").read_text()
    step, n, t, reason, passes, residual = line.groups()
    assert (step, n, float(t)) == ("2", "2", DT)
    jump, factor, F_max = map(float, re.fullmatch(r"load jump \|F\(t\+dt\) - F\(t\)\| = (\S+) > load_jump (\S+) x "
                                                  r"(\S+) \(the largest \|F\| so far, uvlm -> beam\)", reason).groups())
    assert factor == 1.5 and jump > factor * F_max
    assert float(residual) <= 1e-6  # the case's strong tolerance (default), met
    h, _ = read_table(out / "simulation.csv")
    assert list(h["passes"]) == [0, 1, 1 + int(passes)]  # step 1 loose; step 2: the loose pass + the strong ones
    assert "1 step redone strong (step 2)" in (out / "run.log").read_text().splitlines()[-1]


def test_switched_off_the_loose_run_fails_with_the_beams_reason(light_wing, tmp_path, capsys):
    """redo_strong = false (a case key; --no-redo-strong the same): Gauss-Seidel as before, the
    beam's Newton iterations fail in step 6 (measured), the run stops there naming it. Whether the
    iteration is caught growing past 1e8 or stops at its 20 iterations near 2e7 depends on the
    round-off of a run blowing up (band LU vs SuperLU: both seen), so either reason is the beam's.
    (The command's main in this process: the subprocess is the test above.)"""
    off, fmus = light_wing
    assert main(["simulate", str(off), "--fmus", str(fmus), "--out", str(tmp_path / "off"), "--quiet",
                 "--no-plots"]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1, err
    assert re.match(r"sharpfmu simulate: error: simulate: step 6 of 6: beam: doStep at t = 0\.05 s \(dt = 0\.01 s\) "
                    r"failed: step at t=0\.05 failed: ConvergenceError: Newmark step at t = \S+ s: (Newton iteration "
                    r"diverged|no convergence in 20 iterations)", err), err
    assert redone_lines(tmp_path / "off") == []
    assert "diverging steps not redone: redo_strong is off" in (tmp_path / "off" / "run.log").read_text()


@pytest.mark.slow
def test_on_the_run_that_failed_completes_with_three_steps_redone(light_wing, tmp_path):
    """The 6 steps of the test above with the redo on: steps 2, 3 and 5 redone strong for
    their load jumps (measured), the loose steps between them and step 6 kept, the run ends."""
    _, fmus = light_wing
    p = cli("simulate", LIGHT_WING, "--fmus", fmus, "--out", tmp_path / "on", "--quiet", "--no-plots")
    assert p.returncode == 0, p.stderr
    lines = redone_lines(tmp_path / "on")
    assert [m.group(1) for m in lines] == ["2", "3", "5"] and all(m.group(4).startswith("load jump") for m in lines)
    h, _ = read_table(tmp_path / "on" / "simulation.csv")
    assert [p == 1 for p in h["passes"][1:]] == [True, False, False, True, False, True]


@pytest.mark.parametrize("relax_first", [True, pytest.param(False, marks=pytest.mark.slow)])
def test_the_redone_step_is_the_strong_step_from_the_same_states(light_wing, relax_first):
    """Step 2 redone (after a loose step 1) against step 1 loose then one strong step, in a
    system that never redoes. With the redo's relaxed start (relax_first) every output is the
    same to the last bit: the rollback leaves no trace of the diverged attempt (no wake row
    shed twice). The strong scheme's own start converges to the same solution to the strong
    tolerance 1e-6 (measured: loads 4e-7, deflection 2.5e-8 relative)."""
    _, fmus = light_wing
    paths = {u: fmus / f"{u}.fmu" for u in ("beam", "uvlm")}
    with CoupledSystem(paths, "gauss-seidel") as redo:
        R0 = redo.outputs()["beam"]["R_a"]
        reports = [redo.step(k * DT, DT) for k in range(2)]
        redone = redo.outputs()
    assert reports[0].redone is None and reports[1].redone.startswith("load jump")
    with CoupledSystem(paths, "gauss-seidel", redo_strong=False) as plain:
        plain.step(0.0, DT)
        link = {(ln.src.name, ln.dst.name): ln for ln in plain.links}
        report = StrongCoupling(list(plain.units.values()), plain.links, link["uvlm", "beam"],
                                plain.scheme.predictors, relax_first=relax_first).step(DT, DT)
        strong = plain.outputs()
    assert report.residual <= 1e-6
    if relax_first:
        assert report.passes == reports[1].passes - 1  # the redo: one loose pass, then these
        assert all(np.array_equal(strong[u][k], redone[u][k]) for u in strong for k in strong[u])
    else:
        F, F_redo = strong["uvlm"]["F_a"], redone["uvlm"]["F_a"]
        assert np.linalg.norm(F - F_redo) <= 1e-6 * np.linalg.norm(F_redo)
        deflection = np.abs(redone["beam"]["R_a"] - R0).max()  # 0.048 m
        assert np.abs(strong["beam"]["R_a"] - redone["beam"]["R_a"]).max() <= 1e-6 * deflection


# ---- the rules on stand-in units (no FMU) ----------------------------------------------------------

class _Unit:
    """Saves, restores and frees states (counted); ``state`` a number the schemes change."""

    def __init__(self, name):
        self.name, self.state, self.saved, self.restored, self.keys = name, 0, {}, 0, itertools.count()

    def save(self):
        key = next(self.keys)
        self.saved[key] = self.state
        return key

    def restore(self, key):
        self.state, self.restored = self.saved[key], self.restored + 1

    def free(self, key):
        del self.saved[key]


class _Link:
    """``src -> dst`` carrying ``values`` (named F_a[i,1])."""

    def __init__(self, src, dst, values):
        self.src, self.dst, self.src_names, self.values = src, dst, tuple(f"F_a[{i + 1},1]" for i in range(len(values))), \
            np.array(values, dtype=float)

    def read(self):
        return self.values.copy()


class _Scheme:
    """Steps its units (state + 1) and sets the loads to ``loads`` (or raises ``error``)."""

    def __init__(self, units, links, loads=None, error=None):
        self.units, self.links, self.loads, self.error = units, links, loads, error

    def step(self, t, dt):
        for u in self.units:
            u.state += 1
        if self.error:
            raise self.error
        self.links[0].values = np.array(self.loads, dtype=float)
        return StepReport(passes=3, residual=1e-7) if self.loads[0] == 1.0 else StepReport()


def _redo(loose_loads=None, loose_error=None, strong_error=None, F0=(1.0, 0.0)):
    """(Redo of a stand-in loose scheme giving ``loose_loads`` or raising ``loose_error``, its
    units, the loads link at ``F0``); the strong scheme gives the loads (1, 0) in 3 passes."""
    units = [_Unit("uvlm"), _Unit("beam")]
    link = _Link(*units, F0)
    loose = _Scheme(units, [link], loose_loads, loose_error)
    return Redo(loose, _Scheme(units, [link], [1.0, 0.0], strong_error), link, 1.5), units, link


def test_the_rules_a_non_finite_value_a_jump_and_no_scale_at_zero_loads():
    redo, units, _ = _redo([np.nan, 0.0])
    report = redo.step(0.0, 0.1)
    assert report.redone == "uvlm -> beam: F_a[1,1] = nan is not finite" and report.passes == 1 + 3
    assert all(u.state == 1 and u.restored == 1 and not u.saved for u in units)  # rolled back once, redone, freed
    assert _redo([-1.0, 0.6])[0].step(0.0, 0.1).redone.startswith("load jump |F(t+dt) - F(t)| = 2.088 > load_jump "
                                                                     "1.5 x 1 (the largest |F| so far")
    assert _redo([-0.4, 0.0])[0].step(0.0, 0.1).redone is None  # 1.4 <= 1.5 x 1
    assert _redo([1e6, 0.0], F0=(0.0, 0.0))[0].step(0.0, 0.1).redone is None  # from zero loads: no scale yet


def test_a_fatal_unit_is_not_redone_and_a_failed_redo_says_why_it_was_redone():
    fatal = StepRejected("beam", 0.0, 0.1, 4, ["out of memory"])
    redo, units, _ = _redo(loose_error=fatal)

    def refuse(key):  # what a unit in the fatal state answers to every call
        raise UnitFailed("beam", "fmi2FreeFMUstate", 4, ["the instance is in the fatal state"])
    units[1].free = refuse
    with pytest.raises(StepRejected, match="out of memory"):  # the step's failure, not the refused free
        redo.step(0.0, 0.1)
    assert units[0].restored == 0 and not units[0].saved  # not redone; the other unit's state freed
    discard = StepRejected("beam", 0.0, 0.1, 2, ["Newton iteration diverged"])
    again = StepRejected("beam", 0.0, 0.1, 2, ["Newton iteration diverged again"])
    with pytest.raises(StepRejected, match=r"failed: Newton iteration diverged again \(the step was redone strong "
                                           r"after the loose step diverged: beam rejected the step: Newton iteration "
                                           r"diverged\)$"):
        _redo(loose_error=discard, strong_error=again)[0].step(0.0, 0.1)
    redo, units, _ = _redo(loose_error=discard)
    assert redo.step(0.0, 0.1).redone == "beam rejected the step: Newton iteration diverged"


def test_a_bad_load_jump_option_is_a_usage_error(tmp_path, capsys):
    """--load-jump is checked by the validator of the case key load_jump: one line, exit 2, nothing written."""
    out = tmp_path / "out"
    assert main(["simulate", str(ROOT / "cases" / "wing_tail.toml"), "--load-jump", "0", "--out", str(out)]) == 2
    assert capsys.readouterr().err == "sharpfmu simulate: error: --load-jump: must be > 0, got 0.0\n"
    assert not out.exists()
