"""The flightdyn FMU: FMI variables of one case mapped onto a ``FlightDynamics`` (one doStep = one step).

Model data (resources/, written by ``sharpfmu.master.build``): ``case.json``, the case file as one document (its bases merged)
(its [flight], [controls.NAME], [propulsion.NAME], [rigid_body], [[engines]], control surfaces
and gravity) and ``flightdyn.json`` (the mode the build chose: "flexible" or "rigid").

* flexible: inputs v_a, omega_a, quat, p_G carry the beam FMU's output names; each doStep
  takes them as the motion at t + dt and writes the outputs at t + dt.
* rigid: inputs F_total_a, M_total_a carry the UVLM FMU's output names (loads about the
  origin of a, held over the step); the rigid 6-DOF integrates them with the engines'
  thrust and gravity and outputs v_a, omega_a, quat, p_G (the UVLM FMU's input names).

Both modes output one ``delta_<control>`` per control surface (the UVLM FMU's inputs),
``thrust[k]`` per engine (the beam FMU's input), density at altitude and inertial outputs.
"""
import json

import numpy as np

from sharpfmu.common.fmi import SharpSlave
from sharpfmu.flightdyn import (Atmosphere, Commands, FlightDynamics, FlightModel, RigidBodyParams, RigidState,
                            euler_321_to_quat)
from sharpfmu.flightdyn.schedules import KINDS
from sharpfmu.master.case import load_case
from sharpfmu.master.case.flight import commands

CASE_FILE = "case.json"
SETTINGS_FILE = "flightdyn.json"
SCHEDULE = f"schedule kind: {', '.join(f'{i} {k}' for i, k in enumerate(KINDS))}"
FRAME = {  # motion of frame a: name -> (shape, unit, description); inputs (flexible) or outputs (rigid)
    "v_a": ((3,), "m/s", "velocity of the origin of frame a, in a"),
    "omega_a": ((3,), "rad/s", "angular velocity of frame a, in a"),
    "quat": ((4,), "1", "orientation of frame a, scalar-first quaternion a -> G"),
    "p_G": ((3,), "m", "position of the origin of frame a in G"),
}


class FlightDynamicsSlave(SharpSlave):
    """Vehicle around the structure: commands, thrust, atmosphere, inertial outputs, rigid 6-DOF."""

    description = "sharpfmu flightdyn: commands, propulsion, ISA atmosphere, inertial outputs, rigid 6-DOF (SHARP Eqs. 28-29)"

    def declare(self):
        self.case = load_case(self.resource(CASE_FILE))
        self.flight = self.case.flight
        self.rigid = json.loads(self.resource(SETTINGS_FILE).read_text())["dynamics"] == "rigid"
        case, flight = self.case, self.flight
        dyn, aero = case.study.dynamic, case.aero
        type(self).step_size = dyn.dt if dyn else (aero.step_size(case.surfaces) if aero else 0.01)
        self.parameter("altitude_0", flight.altitude, unit="m", description="geometric altitude of the origin of G")
        self.parameter("isa", flight.rho is None, type=bool,
                       description="density from the ISA 1976 at altitude_0 + p_G[3] (else the constant rho)")
        self.parameter("rho_0", flight.rho or flight.atmosphere().density(flight.altitude), unit="kg/m3",
                       description="constant air density, used when isa is false")
        self.channel_parameters("delta", flight.controls, "rad", "control deflection")
        self.channel_parameters("thrust", flight.propulsion, "N", "engine thrust")
        if self.rigid:
            self.rigid_parameters()
            self.input("F_total_a", shape=(3,), unit="N", description="aerodynamic force on the vehicle, in a "
                                                                      "(UVLM FMU output F_total_a)")
            self.input("M_total_a", shape=(3,), unit="N.m", description="aerodynamic moment about the origin of a, "
                                                                        "in a (UVLM FMU output M_total_a)")
        for name, (shape, unit, text) in FRAME.items():
            if self.rigid:
                self.output(name, shape=shape, unit=unit, description=text)
            else:
                self.input(name, shape=shape, unit=unit, start=[1.0, 0, 0, 0] if name == "quat" else 0.0,
                           description=f"{text} (beam FMU output {name})")
        for c in flight.controls:
            self.output(f"delta_{c.name}", unit="rad", description=f"commanded deflection of control surface "
                                                                   f"{c.name!r} (UVLM FMU input delta_{c.name})")
        if flight.propulsion:
            names = ", ".join(f"{k + 1}: {c.name}" for k, c in enumerate(flight.propulsion))
            self.output("thrust", shape=(len(flight.propulsion),), unit="N",
                        description=f"thrust per engine ({names}) (beam FMU input thrust)")
        self.output("rho", unit="kg/m3", description="air density at the altitude of the origin of a")
        self.output("altitude", unit="m", description="geometric altitude of the origin of a, altitude_0 + p_G[3]")
        self.output("v_G", shape=(3,), unit="m/s", description="velocity of the origin of a, in G")
        self.output("omega_G", shape=(3,), unit="rad/s", description="angular velocity of frame a, in G")
        self.output("euler", shape=(3,), unit="rad",
                    description="Euler angles 3-2-1 (roll phi, pitch theta, yaw psi) of C^Ga = Rz(psi) Ry(theta) Rx(phi)")
        self.output("gamma", unit="rad", description="flight-path angle asin(v_G[3]/|v_G|), climbing positive")

    def channel_parameters(self, prefix, channels, unit, text):
        """Trim and schedule parameters (k,) of command channels: <prefix>_trim, _schedule, _amplitude, _t0, _T."""
        if not channels:
            return
        names = ", ".join(f"{k + 1}: {c.name}" for k, c in enumerate(channels))
        k = (len(channels),)
        cmd = commands(channels)
        self.parameter(f"{prefix}_trim", cmd.trim, shape=k, unit=unit, description=f"trim {text} ({names})")
        self.parameter(f"{prefix}_schedule", cmd.kind, shape=k, type=int, description=f"{text} {SCHEDULE}")
        self.parameter(f"{prefix}_amplitude", cmd.amplitude, shape=k, unit=unit,
                       description=f"{text} schedule amplitude A (doublet: peak +A then -A)")
        self.parameter(f"{prefix}_t0", cmd.t0, shape=k, unit="s", description=f"{text} schedule start t0")
        self.parameter(f"{prefix}_T", cmd.duration, shape=k, unit="s",
                       description=f"{text} schedule duration T (ramp: rise time; doublet: each half)")

    def rigid_parameters(self):
        body, flight = self.flight.rigid_body, self.flight
        self.parameter("mass", body.mass, unit="kg", description="vehicle mass")
        self.parameter("cg_a", body.cg_a, shape=(3,), unit="m", description="centre of gravity in a")
        self.parameter("J_cg_a", body.J_cg_a, shape=(3, 3), unit="kg.m2",
                       description="inertia tensor about the centre of gravity, a axes (symmetric)")
        self.parameter("gravity", self.case.gravity.enabled, type=bool,
                       description=f"apply gravity g_G = {self.case.gravity.g_G.tolist()} m/s2")
        for name, value, unit, text in (("v_a_0", flight.v_a, "m/s", "initial v_a"),
                                        ("omega_a_0", flight.omega_a, "rad/s", "initial omega_a"),
                                        ("attitude_0", flight.attitude, "rad", "initial Euler angles 3-2-1 "
                                                                               "(roll, pitch, yaw) of a in G"),
                                        ("p_G_0", flight.p_G, "m", "initial p_G")):
            self.parameter(name, value, shape=(3,), unit=unit, description=text)
        self.output("midpoint_iterations", type=int, description="implicit-midpoint iterations of the last step")

    # ---- library ----------------------------------------------------------------------------
    def commands(self, prefix, channels):
        """Commands of a channel group from its parameters (empty without channels)."""
        if not channels:
            return Commands.constant([])
        io = self.io
        return Commands(*(getattr(io, f"{prefix}_{p}").copy() for p in ("trim", "schedule", "amplitude", "t0", "T")))

    def initialize(self):
        io, case, flight = self.io, self.case, self.flight
        rigid = RigidBodyParams(float(io.mass), io.cg_a.copy(), io.J_cg_a.copy()) if self.rigid else None
        model = FlightModel(controls=self.commands("delta", flight.controls),
                            propulsion=flight.propulsion_model(case, self.commands("thrust", flight.propulsion)),
                            atmosphere=Atmosphere(float(io.altitude_0), None if bool(io.isa) else float(io.rho_0)),
                            rigid=rigid, g_G=case.gravity.g_G if self.rigid and bool(io.gravity) else np.zeros(3))
        if self.rigid:
            frame = RigidState(io.v_a_0.copy(), io.omega_a_0.copy(), euler_321_to_quat(io.attitude_0), io.p_G_0.copy())
        else:
            frame = self.frame_inputs(0.0)
        library = FlightDynamics(model, frame)
        self.write(library)
        return library

    def step(self, t, dt):
        if self.rigid:
            self.library.integrate(t, dt, self.io.F_total_a.copy(), self.io.M_total_a.copy())
        else:
            self.library.follow(t + dt, self.frame_inputs(t + dt))
        self.write(self.library)

    def frame_inputs(self, t):
        """RigidState of the frame inputs (flexible mode) at time t."""
        io = self.io
        return RigidState(io.v_a.copy(), io.omega_a.copy(), io.quat.copy(), io.p_G.copy(), t)

    def write(self, library):
        io, out = self.io, library.outputs()
        if self.rigid:
            for name in FRAME:
                getattr(io, name)[...] = getattr(out.frame, name)
            io.midpoint_iterations[...] = library.body.last_iterations
        for c, value in zip(self.flight.controls, out.delta):
            getattr(io, f"delta_{c.name}")[...] = value
        if self.flight.propulsion:
            io.thrust[...] = out.thrust
        io.rho[...] = out.rho
        io.altitude[...] = out.altitude
        io.v_G[...] = out.inertial.v_G
        io.omega_G[...] = out.inertial.omega_G
        io.euler[...] = out.inertial.euler
        io.gamma[...] = out.inertial.gamma
