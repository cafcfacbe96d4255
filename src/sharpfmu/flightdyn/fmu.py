"""The flightdyn FMU: FMI variables of one vehicle mapped onto a ``FlightDynamics`` (one doStep = one step).

Model data (resources/, written by ``sharpfmu.master.build``): ``flightdyn.json``, the unit's
parameter document (flightdyn/io.py: the mode, atmosphere, command channels, engines,
rigid body, initial state, gravity, communication step). Its values are the start values of
the FMU's parameters; the library is built from the document with the parameters' values.

* flexible: inputs v_a, omega_a, quat, p_G carry the beam FMU's output names; each doStep
  takes them as the motion at t + dt and writes the outputs at t + dt.
* rigid: inputs F_total_a, M_total_a carry the UVLM FMU's output names (loads about the
  origin of a, held over the step); the rigid 6-DOF integrates them with the engines'
  thrust and gravity and outputs v_a, omega_a, quat, p_G (the UVLM FMU's input names).

Both modes output one ``delta_<control>`` and its rate ``delta_dot_<control>`` per control
surface (the UVLM FMU's inputs), ``thrust[k]`` per engine (the beam FMU's input), density at altitude and inertial outputs.
Each command is trim + schedule + input: the inputs ``delta_input[k]`` per control surface and
``thrust_input[k]`` per engine (start 0) are where a controller FMU connects.
"""
from dataclasses import replace

from sharpfmu.common import ports
from sharpfmu.common.fmi import Enumeration, SharpSlave
from sharpfmu.flightdyn.io import read
from sharpfmu.flightdyn.params import Channel, FlightInputs, Schedule
from sharpfmu.flightdyn.rigid_body import RigidBodyParams
from sharpfmu.flightdyn.schedules import KINDS
from sharpfmu.flightdyn.vehicle import FlightDynamics

DOCUMENT = "flightdyn.json"
SCHEDULE = f"schedule kind: {', '.join(f'{i} {k}' for i, k in enumerate(KINDS))}"
SCHEDULE_KIND = Enumeration("ScheduleKind", "command schedule s(tau), tau = (t - t0)/T (sharpfmu.flightdyn.schedules)",
                            KINDS, ("s = 0", "s = 1 for tau >= 0", "s = clip(tau, 0, 1)",
                                    "(1-cos) doublet: +A at tau = 1/2, -A at tau = 3/2, 0 after tau = 2"))
TRIM_PORTS = {"delta": ports.delta_trim, "thrust": ports.thrust_trim}  # channel group prefix -> trim port


class FlightDynamicsSlave(SharpSlave):
    """Vehicle around the structure: commands, thrust, atmosphere, inertial outputs, rigid 6-DOF."""

    description = "sharpfmu flightdyn: commands, propulsion, ISA atmosphere, inertial outputs, rigid 6-DOF (SHARP Eqs. 28-29)"

    def declare(self):
        self.params = p = read(self.resource(DOCUMENT))
        type(self).step_size, type(self).stop_time = p.step_size, p.stop_time  # DefaultExperiment
        self.sizes = {ports.CONTROLS: len(p.controls), ports.ENGINES: len(p.propulsion)}
        self.control_ports = [ports.control(c.name) for c in p.controls]
        self.rate_ports = [ports.control_rate(c.name) for c in p.controls]
        self.parameter("altitude_0", p.altitude_0, unit="m", description="geometric altitude of the origin of G")
        self.parameter("isa", p.rho is None, type=bool,
                       description="density from the ISA 1976 at altitude_0 + p_G[3] (else the constant rho)")
        self.parameter("rho_0", p.rho or p.atmosphere().density(p.altitude_0), unit="kg/m3",
                       description="constant air density, used when isa is false")
        self.channel_parameters("delta", p.controls, "rad", "control deflection")
        self.channel_parameters("thrust", p.propulsion, "N", "engine thrust")
        self.command_inputs()
        if p.rigid:
            self.rigid_parameters()
            for port in ports.RESULTANT_LOADS:
                self.input_port(port, description=f"{port.description} (UVLM FMU output {port.name})")
        for port in ports.FRAME_MOTION:
            if p.rigid:
                self.output_port(port)
            else:
                self.input_port(port, description=f"{port.description} (beam FMU output {port.name})")
        for port in self.control_ports + self.rate_ports:
            self.output_port(port, description=f"commanded {port.description} (UVLM FMU input {port.name})")
        if p.propulsion:
            names = ", ".join(f"{k + 1}: {c.name}" for k, c in enumerate(p.propulsion))
            self.output_port(ports.thrust, **self.sizes,
                             description=f"thrust per engine ({names}) (beam FMU input thrust)")
        self.output_port(ports.rho)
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
        self.parameter_port(TRIM_PORTS[prefix], [c.trim for c in channels], description=f"trim {text} ({names})",
                            **self.sizes)
        self.parameter(f"{prefix}_schedule", [KINDS.index(c.schedule.kind) for c in channels], shape=k, type=int,
                       description=f"{text} {SCHEDULE}", enumeration=SCHEDULE_KIND)
        self.parameter(f"{prefix}_amplitude", [c.schedule.amplitude for c in channels], shape=k, unit=unit,
                       description=f"{text} schedule amplitude A (doublet: peak +A then -A)")
        self.parameter(f"{prefix}_t0", [c.schedule.start for c in channels], shape=k, unit="s",
                       description=f"{text} schedule start t0")
        self.parameter(f"{prefix}_T", [c.schedule.duration for c in channels], shape=k, unit="s",
                       description=f"{text} schedule duration T (ramp: rise time; doublet: each half)")

    def command_inputs(self):
        """delta_input (k,) per control surface and thrust_input (k,) per engine, added to the
        trim + schedule commands (none declared without channels)."""
        for port, channels in ((ports.delta_input, self.params.controls), (ports.thrust_input, self.params.propulsion)):
            if channels:
                names = ", ".join(f"{k + 1}: {c.name}" for k, c in enumerate(channels))
                self.input_port(port, description=f"{port.description} ({names})", **self.sizes)

    def rigid_parameters(self):
        p = self.params
        body = p.rigid_body
        self.parameter("mass", body.mass, unit="kg", description="vehicle mass")
        self.parameter("cg_a", body.cg_a, shape=(3,), unit="m", description="centre of gravity in a")
        self.parameter("J_cg_a", body.J_cg_a, shape=(3, 3), unit="kg.m2",
                       description="inertia tensor about the centre of gravity, a axes (symmetric)")
        self.parameter("gravity", p.gravity, type=bool, description=f"apply gravity g_G = {p.g_G.tolist()} m/s2")
        self.parameter("v_a_0", p.v_a_0, shape=(3,), unit="m/s", description="initial v_a")
        self.parameter("omega_a_0", p.omega_a_0, shape=(3,), unit="rad/s", description="initial omega_a")
        self.parameter_port(ports.attitude_0, p.attitude_0,
                            description="initial Euler angles 3-2-1 (roll, pitch, yaw) of a in G")
        self.parameter("p_G_0", p.p_G_0, shape=(3,), unit="m", description="initial p_G")
        self.output("midpoint_iterations", type=int, description="implicit-midpoint iterations of the last step")

    # ---- library ----------------------------------------------------------------------------
    def channels(self, prefix, channels):
        """The channels with their trim and schedule from the FMU parameters <prefix>_trim, ...
        (none declared without channels)."""
        if not channels:
            return ()
        trim, kind, amplitude, t0, T = (getattr(self.io, f"{prefix}_{p}") for p in ("trim", "schedule", "amplitude",
                                                                                    "t0", "T"))
        result = []
        for k, c in enumerate(channels):
            if not 0 <= kind[k] < len(KINDS):
                raise ValueError(f"{prefix}_schedule[{k + 1}] = {kind[k]}: not a {SCHEDULE}")
            try:
                result.append(Channel(c.name, float(trim[k]), Schedule(KINDS[kind[k]], float(amplitude[k]),
                                                                       float(t0[k]), float(T[k]))))
            except ValueError as exc:  # names the Schedule field: t0 is start, T is duration
                raise ValueError(f"{prefix} channel {k + 1} ({c.name}): {exc}") from None
        return tuple(result)

    def settings(self):
        """The document's FlightParams with the values of the FMU parameters."""
        io, p = self.io, self.params
        values = dict(altitude_0=float(io.altitude_0), rho=None if bool(io.isa) else float(io.rho_0),
                      controls=self.channels("delta", p.controls), propulsion=self.channels("thrust", p.propulsion))
        if p.rigid:
            values.update(rigid_body=RigidBodyParams(float(io.mass), io.cg_a.copy(), io.J_cg_a.copy()),
                          gravity=bool(io.gravity), v_a_0=io.v_a_0.copy(), omega_a_0=io.omega_a_0.copy(),
                          attitude_0=io.attitude_0.copy(), p_G_0=io.p_G_0.copy())
        return replace(p, **values)

    def inputs(self):
        """FlightInputs of the mode's inputs (rigid: the resultant loads; flexible: the frame motion)
        and of the command inputs declared."""
        p = self.params
        names = (ports.RESULTANT_LOADS if p.rigid else ports.FRAME_MOTION) \
            + ((ports.delta_input,) if p.controls else ()) + ((ports.thrust_input,) if p.propulsion else ())
        return FlightInputs(**{port.name: getattr(self.io, port.name).copy() for port in names})

    def initialize(self):
        library = FlightDynamics(self.settings(), self.inputs())
        self.write(library.outputs())
        return library

    def step(self, t, dt):
        self.write(self.library.step(t, dt, self.inputs()))

    def write(self, out):
        io = self.io
        if self.params.rigid:
            for port in ports.FRAME_MOTION:
                getattr(io, port.name)[...] = getattr(out.frame, port.name)
            io.midpoint_iterations[...] = out.midpoint_iterations
        for port, value in zip(self.control_ports + self.rate_ports, [*out.delta, *out.delta_dot]):
            getattr(io, port.name)[...] = value
        if self.params.propulsion:
            io.thrust[...] = out.thrust
        io.rho[...] = out.rho
        io.altitude[...] = out.altitude
        io.v_G[...] = out.inertial.v_G
        io.omega_G[...] = out.inertial.omega_G
        io.euler[...] = out.inertial.euler
        io.gamma[...] = out.inertial.gamma
