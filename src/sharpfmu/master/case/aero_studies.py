"""Aerodynamics-only study settings: ``[study.aero_steady]`` and ``[study.aero_unsteady]``.

Both run the UVLM alone on the rigid lattice of the case's ``[[surfaces]]`` on the undeformed
beam reference line (no beam solve) and share the coefficient reference (``AeroReference``).
The unsteady study prescribes the motion of frame a: an impulsive start from rest (or a steady
start) and harmonic pitch and plunge (``Harmonic``), and a harmonic deflection of a control
(``ControlMotion``).
"""
from dataclasses import dataclass

import numpy as np

from sharpfmu.master.case.reader import CaseError

STARTS = ("impulsive", "steady")  # AeroUnsteadySettings.start


@dataclass(frozen=True)
class AeroReference:
    """Reference of the coefficients: area ``S_ref`` [m^2], chord ``c_ref`` [m] (Cm), span
    ``b_ref`` [m] (Cl, Cn), ``moment_point`` (3,) [m, in a]; None: the defaults of
    ``resolved`` (the first surface's planform)."""
    S_ref: float | None = None
    c_ref: float | None = None
    b_ref: float | None = None
    moment_point: tuple = (0.0, 0.0, 0.0)

    @classmethod
    def from_table(cls, t):
        lengths = {k: t.real(k, positive=True, unit=u) if t.has(k) else None
                   for k, u in (("S_ref", "m^2"), ("c_ref", "m"), ("b_ref", "m"))}
        point = t.array("moment_point", (3,), list(cls.moment_point))
        return cls(**lengths, moment_point=tuple(float(x) for x in point))

    def resolved(self, surfaces, R0_a, symmetry=False):
        """(S_ref, c_ref, b_ref) with the defaults of the first surface (the main wing) on the
        reference nodes R0_a: its ``ref_area`` else its panel area, its extent along y_a, its
        ``ref_chord`` else S_ref / b_ref (the mean geometric chord); of the surface and its image
        in a half model (``symmetry``)."""
        from sharpfmu.uvlm.lattice import panel_normals_and_areas  # numba: only for an aero study
        s = surfaces[0]
        X_a = (R0_a[s.node_indices][:, None] + s.xi_a).transpose(1, 0, 2)
        sides = 2 if symmetry else 1
        S = self.S_ref or s.ref_area or sides * float(panel_normals_and_areas(X_a)[1].sum())
        b = self.b_ref or float(np.ptp(X_a[..., 1]) if sides == 1 else 2 * X_a[..., 1].max())
        if b <= 0:
            raise CaseError(f"study: surface {s.name!r} has no extent along y_a: give b_ref")
        return S, self.c_ref or s.ref_chord or S / b, b


@dataclass(frozen=True)
class Harmonic:
    """A harmonic motion ``amplitude`` sin(omega t + ``phase``): omega = 2 pi ``frequency`` [Hz],
    or from the ``reduced_frequency`` k = omega (c_ref / 2) / V_inf (exactly one is given)."""
    amplitude: float
    frequency: float | None = None
    reduced_frequency: float | None = None
    phase: float = 0.0

    def omega(self, V_inf, c_ref):
        """Circular frequency [rad/s] at the free-stream speed V_inf [m/s] and chord c_ref [m]."""
        if self.frequency is not None:
            return 2 * np.pi * self.frequency
        return self.reduced_frequency * V_inf / (0.5 * c_ref)

    @classmethod
    def from_table(cls, t, unit):
        """``unit`` of the amplitude (rad for pitch, m for plunge)."""
        given = [k for k in ("frequency", "reduced_frequency") if t.has(k)]
        if len(given) != 1:
            raise CaseError(f"{t.path}: give exactly one of 'frequency' [Hz] or 'reduced_frequency' "
                            f"(k = omega c_ref / (2 V_inf)), got {given or 'none'}")
        value = t.real(given[0], positive=True, unit="Hz" if given[0] == "frequency" else "")
        return cls(amplitude=t.real("amplitude", unit=unit), **{given[0]: value},
                   phase=t.real("phase", 0.0, unit="rad"))


def _unit_vector(t, name, default):
    """The direction ``name`` (3,) of table ``t``, normalised, as a tuple; not the zero vector."""
    v = t.array(name, (3,), list(default))
    if np.linalg.norm(v) == 0:
        raise t.error(name, "must not be the zero vector")
    return tuple(float(x) for x in v / np.linalg.norm(v))


@dataclass(frozen=True)
class Pitch(Harmonic):
    """Harmonic rotation theta(t) [rad] of frame a about the ``axis`` (unit, in a; default y_a:
    positive nose up for x_a aft) through ``point`` (3,) [m, in a]."""
    axis: tuple = (0.0, 1.0, 0.0)
    point: tuple = (0.0, 0.0, 0.0)

    @classmethod
    def from_table(cls, t):
        base = Harmonic.from_table(t, "rad")
        axis, point = _unit_vector(t, "axis", cls.axis), t.array("point", (3,), list(cls.point))
        t.done()
        return cls(**vars(base), axis=axis, point=tuple(float(x) for x in point))


@dataclass(frozen=True)
class Plunge(Harmonic):
    """Harmonic translation h(t) [m] of frame a along ``direction`` (unit, in G; default z_G, up)."""
    direction: tuple = (0.0, 0.0, 1.0)

    @classmethod
    def from_table(cls, t):
        base = Harmonic.from_table(t, "m")
        direction = _unit_vector(t, "direction", cls.direction)
        t.done()
        return cls(**vars(base), direction=direction)


@dataclass(frozen=True)
class ControlMotion(Harmonic):
    """Harmonic deflection delta(t) [rad] of the control ``name`` (positive trailing edge down), about
    its trim (the case's [controls.NAME] trim)."""
    name: str = ""

    @classmethod
    def from_table(cls, t):
        name = t.string("name")
        base = Harmonic.from_table(t, "rad")
        t.done()
        return cls(**vars(base), name=name)


def _alphas(t, name):
    """A list of angles [rad] (None when absent: the case's [aero] value)."""
    if not t.has(name):
        return None
    value = t.raw(name)
    if (not isinstance(value, list) or not value
            or not all(isinstance(v, (int, float)) and not isinstance(v, bool) and np.isfinite(v) for v in value)):
        raise t.error(name, f"expected a non-empty list of angles [rad], got {value!r}")
    return tuple(float(v) for v in value)


@dataclass(frozen=True)
class AeroSteadySettings:
    """``[study.aero_steady]``: steady solutions (semi-infinite prescribed wake) for every pair of
    ``alpha`` x ``beta`` [rad] (None: the case's [aero] alpha, beta), coefficients on ``reference``."""
    alpha: tuple | None = None
    beta: tuple | None = None
    reference: AeroReference = AeroReference()

    @classmethod
    def from_table(cls, t):
        return cls(alpha=_alphas(t, "alpha"), beta=_alphas(t, "beta"), reference=AeroReference.from_table(t))


@dataclass(frozen=True)
class AeroUnsteadySettings:
    """``[study.aero_unsteady]``: the uvlm FMU alone, frame a moved by ``pitch`` and ``plunge``
    (None: none) from t = 0 to ``t_end`` [s] in steps ``dt`` [s] (None: the aero step,
    ``Aero.step_size``: [aero] dt, else chord / (M V_inf)); ``start``: "impulsive" (from
    rest in the free stream: Wagner's problem) or "steady" (the steady solution at t = 0); ``control``:
    a harmonic deflection of one control (None: the controls held at their trim);
    coefficients on ``reference``; ``threads``: the FMU's kernel threads (0: all cores; 1 is faster
    on busy cores or small lattices)."""
    t_end: float
    dt: float | None = None
    start: str = "impulsive"
    pitch: Pitch | None = None
    plunge: Plunge | None = None
    control: ControlMotion | None = None
    reference: AeroReference = AeroReference()
    threads: int = 0

    @classmethod
    def from_table(cls, t):
        dt = t.real("dt", positive=True, unit="s") if t.has("dt") else None
        t_end = t.real("t_end", positive=True, unit="s")
        if dt is not None and t_end < dt:
            raise t.error("t_end", f"must be >= dt ({dt} s), got {t_end}")
        motion = {name: kind.from_table(t.table(name)) if t.has(name) else None
                  for name, kind in (("pitch", Pitch), ("plunge", Plunge), ("control", ControlMotion))}
        return cls(t_end=t_end, dt=dt, start=t.string("start", cls.start, choices=STARTS), **motion,
                   reference=AeroReference.from_table(t), threads=t.integer("threads", cls.threads, minimum=0))
