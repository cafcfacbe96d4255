"""A loose coupling step that diverges is redone strong (docs/coupling.md, "Diverging loose steps").

``Redo(loose, strong, loads, load_jump)`` steps like a scheme (Sec. IV.C): it saves every unit's
state at t (fmi2GetFMUstate), takes the step of the ``loose`` scheme (Jacobi, Gauss-Seidel) and
checks it. The step **diverged** when

1. a unit rejected its doStep (fmi2Discard or fmi2Error; e.g. the beam's Newton iterations
   failed, the uvlm refused a folded lattice): the reason is the unit's own;
2. a value sent over a link is not finite after the step;
3. the loads jumped: ``|F(t+dt) - F(t)| > load_jump * max |F|``, F the values of the ``loads``
   link (uvlm -> beam), |.| the 2-norm over the link (that of the strong coupling's residual),
   the max over t0 and every step accepted so far (no test while every load so far is zero).

A diverged step is rolled back to the saved states (fmi2SetFMUstate) and redone by ``strong``
(StrongCoupling: Gauss-Seidel passes with Aitken-relaxed loads to its tolerance); its report
says why (``StepReport.redone``) and counts the loose pass in ``passes``. The next step is
loose again. A rejection with fmi2Fatal is not redone (the unit cannot be restored); a failure
of the strong redo is the step's failure, its message saying why the step was redone.
"""
import numpy as np

from sharpfmu.master.cosim.schemes import StepReport
from sharpfmu.master.cosim.unit import StepRejected, UnitFailed

FMI2_FATAL = 4  # fmi2Status: a unit that returned it cannot be restored


class Redo:
    """``loose`` scheme whose diverging steps (module docstring) are redone by ``strong``."""

    def __init__(self, loose, strong, loads, load_jump):
        self.loose, self.strong, self.loads, self.load_jump = loose, strong, loads, load_jump
        self.units, self.links = loose.units, loose.links
        self.F = loads.read()  # loads of the last accepted step (at t)
        self.F_max = float(np.linalg.norm(self.F))  # largest |F| at t0 and the accepted steps

    def step(self, t, dt) -> StepReport:
        saved = [u.save() for u in self.units]
        try:
            report = self._step_or_redo(t, dt, saved)
        except BaseException:
            for unit, s in zip(self.units, saved):
                try:
                    unit.free(s)
                except UnitFailed:
                    pass  # e.g. a unit in the fatal state: the failure raised is the step's
            raise
        for unit, s in zip(self.units, saved):
            unit.free(s)
        self.F_max = max(self.F_max, float(np.linalg.norm(self.F)))
        return report

    def _step_or_redo(self, t, dt, saved):
        """The loose step, or, if it diverged, the strong one from the ``saved`` states; ``F`` becomes
        the loads after it."""
        report, reason, F = self._loose_step(t, dt)
        if reason is None:
            self.F = F
            return report
        for unit, s in zip(self.units, saved):
            unit.restore(s)
        try:
            strong = self.strong.step(t, dt)
        except UnitFailed as e:
            e.args = (f"{e} (the step was redone strong after the loose step diverged: {reason})",)
            raise
        self.F = self.loads.read()
        return StepReport(passes=1 + strong.passes, residual=strong.residual, redone=reason)

    def _loose_step(self, t, dt):
        """The loose scheme's report, why its step diverged (None: it did not) and the loads after it."""
        try:
            report = self.loose.step(t, dt)
        except StepRejected as e:
            if e.status == FMI2_FATAL:
                raise
            return None, f"{e.unit} rejected the step: {e.why}", None
        return report, *self._divergence()

    def _divergence(self):
        """Why the values after a loose step show divergence (rules 2 and 3; None: they do not) and the
        loads (every link read once)."""
        for link in self.links:
            values = link.read()
            bad = np.flatnonzero(~np.isfinite(values))
            if bad.size:
                return (f"{link.src.name} -> {link.dst.name}: {link.src_names[bad[0]]} = {values[bad[0]]} is not "
                        "finite", None)
            if link is self.loads:
                F = values
        jump = float(np.linalg.norm(F - self.F))
        if self.F_max > 0 and jump > self.load_jump * self.F_max:
            return (f"load jump |F(t+dt) - F(t)| = {jump:.4g} > load_jump {self.load_jump:g} x {self.F_max:.4g} "
                    f"(the largest |F| so far, {self.loads.src.name} -> {self.loads.dst.name})", F)
        return None, F
