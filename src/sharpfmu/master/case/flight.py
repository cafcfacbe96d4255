"""Flight sections: ``[flight]``, ``[controls.NAME]``, ``[propulsion.NAME]`` and ``[rigid_body]``.

``parse_flight(root, case)`` reads all four into one ``Flight`` (defaults when absent):
the atmosphere (altitude for the ISA, or a constant density), the initial motion of
frame a, the command of every control surface of ``case.controls`` and every engine of
``case.engines`` (trim value + schedule: ``sharpfmu.flightdyn.Channel``), and the rigid-body
data of the rigid 6-DOF mode. ``flight_params(case, step_size)`` is the flightdyn unit's
parameter document of a case (``sharpfmu.flightdyn.FlightParams``).
"""
from dataclasses import dataclass, field

import numpy as np

from sharpfmu.flightdyn import KINDS, Atmosphere, Channel, FlightParams, RigidBodyParams, Schedule
from sharpfmu.flightdyn.params import DYNAMICS
from sharpfmu.master.case.masses import _inertia
from sharpfmu.master.case.reader import CaseError

SECTIONS = ("flight", "controls", "propulsion", "rigid_body")


@dataclass(frozen=True)
class Flight:
    """Atmosphere (``altitude`` [m] of the origin of G for the ISA, or constant ``rho`` [kg/m3]),
    ``dynamics`` ("flexible": frame a from the beam, "rigid": the rigid 6-DOF), initial motion of
    a (v_a [m/s], omega_a [rad/s] in a, attitude (roll, pitch, yaw) [rad] 3-2-1, p_G [m]),
    ``controls`` and ``propulsion`` (Channel per control surface / engine, in FMU order),
    ``rigid_body`` (RigidBodyParams or None)."""
    altitude: float = 0.0
    rho: float | None = None
    dynamics: str = "flexible"
    v_a: np.ndarray = field(default_factory=lambda: np.zeros(3))
    omega_a: np.ndarray = field(default_factory=lambda: np.zeros(3))
    attitude: np.ndarray = field(default_factory=lambda: np.zeros(3))
    p_G: np.ndarray = field(default_factory=lambda: np.zeros(3))
    controls: tuple = ()
    propulsion: tuple = ()
    rigid_body: RigidBodyParams | None = None

    def atmosphere(self) -> Atmosphere:
        return Atmosphere(altitude_0=self.altitude, rho=self.rho)


def parse_schedule(t):
    """The schedule keys of a channel table -> Schedule."""
    kind = t.string("schedule", "none", choices=KINDS)
    return Schedule(kind=kind, amplitude=t.real("amplitude", 0.0), start=t.real("start", 0.0, unit="s"),
                    duration=t.real("duration", 1.0, positive=True, unit="s"))


def parse_channels(root, section, names, trims, trim_key):
    """``[section.NAME]`` tables -> Channel per name of ``names`` (absent ones: trim, no schedule)."""
    tables = root.tables(section)
    for name in tables:
        if name not in names:
            raise CaseError(f"{section}.{name}: unknown name (known: {list(names)})")
    channels = []
    for name, trim in zip(names, trims):
        t = tables.get(name)
        if t is None:
            channels.append(Channel(name, trim))
            continue
        channels.append(Channel(name, t.real(trim_key, trim) if trim_key else trim, parse_schedule(t)))
        t.done()
    return tuple(channels)


def parse_rigid_body(root):
    """``[rigid_body]`` -> RigidBodyParams (None when absent)."""
    if not root.has("rigid_body"):
        return None
    t = root.table("rigid_body")
    mass, cg, J = t.real("mass", positive=True, unit="kg"), t.array("cg", (3,), [0.0, 0.0, 0.0]), _inertia(t)
    t.done()
    try:
        return RigidBodyParams(mass=mass, cg_a=cg, J_cg_a=J)
    except ValueError as exc:
        raise t.error("inertia", str(exc).split(": ", 1)[-1]) from None


def parse_flight(root, case) -> Flight:
    """The flight sections of ``root`` (a reader.Table) for ``case`` (its controls, engines, aero)."""
    t = root.table("flight", {})
    if t.has("altitude") and t.has("rho"):
        raise CaseError("flight: give 'altitude' (ISA density) or 'rho' (constant density), not both")
    rho = t.real("rho", positive=True, unit="kg/m3") if t.has("rho") else None
    if rho is None and not t.has("altitude") and case.aero is not None:
        rho = case.aero.rho  # the density of [aero], held
    rigid = parse_rigid_body(root)
    flight = Flight(altitude=t.real("altitude", 0.0, unit="m"), rho=rho,
                    dynamics=t.string("dynamics", "flexible", choices=DYNAMICS),
                    v_a=t.array("v_a", (3,), [0.0, 0.0, 0.0]), omega_a=t.array("omega_a", (3,), [0.0, 0.0, 0.0]),
                    attitude=t.array("attitude", (3,), [0.0, 0.0, 0.0]), p_G=t.array("p_G", (3,), [0.0, 0.0, 0.0]),
                    controls=parse_channels(root, "controls", case.controls, [0.0] * len(case.controls), "trim"),
                    propulsion=parse_channels(root, "propulsion", [e.name for e in case.engines],
                                              [e.thrust for e in case.engines], None),
                    rigid_body=rigid)
    if flight.dynamics == "rigid" and rigid is None:
        raise t.error("dynamics", "'rigid' needs a [rigid_body] table (mass, cg, inertia)")
    t.done()
    try:
        flight.atmosphere().density(flight.altitude + flight.p_G[2])
    except ValueError as exc:
        raise t.error("altitude", str(exc)) from None
    return flight


def flight_params(case, step_size, dynamics=None) -> FlightParams:
    """The flightdyn unit's data of ``case``: its flight sections, the engines at node + offset
    (in a), gravity; ``step_size`` [s] the communication step, ``dynamics`` (default
    ``[flight] dynamics``) the mode."""
    flight, R0_a, engines = case.flight, case.structure.R0_a, case.engines
    return FlightParams(case=case.name, dynamics=dynamics or flight.dynamics, step_size=step_size,
                        altitude_0=flight.altitude, rho=flight.rho, controls=flight.controls,
                        propulsion=flight.propulsion,
                        engine_position_a=np.reshape([R0_a[e.node] + e.offset for e in engines], (len(engines), 3)),
                        engine_direction_a=np.reshape([e.direction for e in engines], (len(engines), 3)),
                        rigid_body=flight.rigid_body, v_a_0=flight.v_a, omega_a_0=flight.omega_a,
                        attitude_0=flight.attitude, p_G_0=flight.p_G, gravity=case.gravity.enabled,
                        g_G=case.gravity.g_G)
