"""FlightDynamics.step in both modes: the numbers of the former follow/integrate interface (recorded
as hex floats), the RigidBody stepped by hand, bit-exact save/restore, bad params and inputs named."""
from dataclasses import replace

import numpy as np
import pytest

from cases import library_params
from sharpfmu.flightdyn import FlightDynamics, FlightInputs, RigidBody, RigidState, euler_321_to_quat
from sharpfmu.flightdyn.params import Channel, Schedule

DT, N = 0.005, 12
F_IN, M_IN = np.array([3.0, -1.0, 290.0]), np.array([2.0, -5.0, 1.0])

# FlightDynamics(FlightModel, RigidState).integrate(k DT, DT, F_IN, M_IN), k < N, then outputs(), recorded
# before the interface became step(): v_a, omega_a, quat, p_G, t, delta, thrust, altitude, rho, v_G, omega_G,
# euler, gamma
RIGID = ['-0x1.059b18a89e590p+0', '-0x1.87fb222742787p-9', '0x1.c2c9c5d1ad79dp-3', '0x1.0406aca9e49ccp-10',
         '0x1.cc3ca587adc67p-3', '0x1.e8d24ff9867d3p-9', '0x1.ffc5880a9815ap-1', '0x1.0b48fea8a4b28p-16',
         '0x1.e951c1844c3b1p-6', '0x1.4b8b7205c7571p-15', '-0x1.ea6872d109907p-5', '-0x1.5a7fd9478cd05p-14',
         '0x1.04ab0785ab79fp-6', '0x1.eb851eb851eb8p-5', '0x1.47ae147ae147bp-6', '0x1.8000000000000p+3',
         '0x1.e000000000000p+3', '0x1.3880104ab0786p+14', '0x1.6c2c9219235a7p-4', '-0x1.01c65b22bbed0p+0',
         '-0x1.938ac809e3f84p-9', '0x1.1f77e36800b27p-2', '0x1.395566e8b69a6p-10', '0x1.cc3ca14e4fff4p-3',
         '0x1.e131dc45c1726p-9', '0x1.1f7b7c8889a15p-15', '0x1.e96461f41f391p-5', '0x1.4ffccdbd5e921p-14',
         '0x1.166af82bc601bp-2']
# flexible, constant rho 0.09: outputs at t = 0 (frame 0) and after follow((k + 1) DT, frame k + 1), k < N
FLEX_0 = ['-0x1.9000000000000p+4', '0x1.999999999999ap-4', '0x1.0000000000000p+0', '0x0.0p+0', '0x0.0p+0',
          '-0x0.0p+0', '0x1.fc4bdb2a0e984p-1', '0x1.b7b8cc5d121e1p-5', '0x1.1cb4e5c43fe55p-5',
          '-0x1.a039b79cbfa46p-4', '-0x1.8000000000000p+1', '0x1.999999999999ap-3', '0x1.8000000000000p+3',
          '0x0.0p+0', '0x1.47ae147ae147bp-6', '0x1.8000000000000p+3', '0x1.8000000000000p+3',
          '0x1.38b0000000000p+14', '0x1.70a3d70a3d70ap-4', '-0x1.8583b4ae787bcp+4', '0x1.3bcfee21d07cap+2',
          '0x1.7ff43939eb416p+1', '0x0.0p+0', '0x0.0p+0', '0x0.0p+0', '0x1.9999999999999p-4',
          '0x1.47ae147ae147bp-4', '-0x1.9999999999998p-3', '0x1.ec3fa08f0fea4p-4']
FLEX = ['-0x1.c000000000001p+4', '0x1.cac083126e97ap-4', '0x1.1eb851eb851ecp+0', '0x1.eb851eb851eb8p-4',
        '0x1.3333333333334p-1', '-0x1.eb851eb851eb8p-3', '0x1.fc265731041f4p-1', '0x1.bc835d01f1ef2p-5',
        '0x1.4d846c1252037p-5', '-0x1.a1575512d2f82p-4', '-0x1.8000000000000p+1', '0x1.999999999999ap-3',
        '0x1.8000000000000p+4', '0x1.eb851eb851eb8p-5', '0x1.47ae147ae147bp-6', '0x1.8000000000000p+3',
        '0x1.e000000000000p+3', '0x1.38e0000000000p+14', '0x1.70a3d70a3d70ap-4', '-0x1.b397b6cf2c860p+4',
        '0x1.612bf071dcc0cp+2', '0x1.d8ba90eedcd72p+1', '0x1.cb81dac0bb18ep-3', '0x1.2d1ccdaf11cbep-1',
        '-0x1.836aef8ee4280p-3', '0x1.999999999999bp-4', '0x1.78d4fdf3b6459p-4', '-0x1.9999999999999p-3',
        '0x1.0eb34503e8f45p-3']


def hexes(out):
    f, i = out.frame, out.inertial
    values = np.r_[f.v_a, f.omega_a, f.quat, f.p_G, f.t, out.delta, out.thrust, out.altitude, out.rho, i.v_G,
                   i.omega_G, i.euler, i.gamma]
    return [float(x).hex() for x in values]


def frame_inputs(k):
    """The flexible frame motion at step k (the recorded run's)."""
    return FlightInputs(np.array([-25.0, 0.1, 1.0]) * (1 + 0.01 * k), np.array([0.01, 0.05, -0.02]) * k,
                        euler_321_to_quat([0.1, 0.08 + 0.001 * k, -0.2]), np.array([-3.0, 0.2, 12.0 + k]))


def run_rigid(lib, k0, n):
    return [lib.step(k * DT, DT, FlightInputs(F_total_a=F_IN, M_total_a=M_IN)) for k in range(k0, k0 + n)]


def test_rigid_step_equals_the_former_integrate():
    lib = FlightDynamics(library_params("rigid"))
    out = run_rigid(lib, 0, N)[-1]
    assert hexes(out) == RIGID and out.midpoint_iterations == 4
    assert hexes(lib.outputs()) == RIGID


def test_flexible_step_equals_the_former_follow():
    lib = FlightDynamics(library_params("flexible", rho=0.09), frame_inputs(0))
    assert hexes(lib.outputs()) == FLEX_0
    for k in range(N):
        out = lib.step(k * DT, DT, frame_inputs(k + 1))
    assert hexes(out) == FLEX and out.midpoint_iterations == 0


def test_rigid_step_is_the_rigid_body_stepped_by_hand():
    """Thrust at mid-step added to the held loads, gravity g_G, the initial attitude as a quaternion."""
    p = library_params("rigid", gravity=True)
    body = RigidBody(p.rigid_body, RigidState(p.v_a_0.copy(), p.omega_a_0.copy(), euler_321_to_quat(p.attitude_0),
                                              p.p_G_0.copy()), p.g_G)
    prop = p.propulsion_model()
    lib = FlightDynamics(p)
    for k, out in enumerate(run_rigid(lib, 0, N)):
        F_T, M_T = prop.loads_a(prop.thrust_at(k * DT + 0.5 * DT))
        state = body.step(DT, F_IN + F_T, M_IN + M_T)
        for name in ("v_a", "omega_a", "quat", "p_G"):
            assert getattr(out.frame, name).tobytes() == getattr(state, name).tobytes(), (k, name)
        assert out.frame.t == k * DT + DT and out.midpoint_iterations == body.last_iterations  # t from the step
    no_gravity = FlightDynamics(library_params("rigid", gravity=False))
    assert run_rigid(no_gravity, 0, 1)[0].frame.v_a[2] > run_rigid(FlightDynamics(p), 0, 1)[0].frame.v_a[2]


@pytest.mark.parametrize("dynamics", ["rigid", "flexible"])
def test_save_restore_is_bit_exact(dynamics):
    lib = FlightDynamics(library_params(dynamics), frame_inputs(0))

    def steps(k0, n):
        if dynamics == "rigid":
            return [hexes(o) for o in run_rigid(lib, k0, n)]
        return [hexes(lib.step(k * DT, DT, frame_inputs(k + 1))) for k in range(k0, k0 + n)]

    steps(0, 3)
    saved = lib.save()
    at_save = hexes(lib.outputs())
    first = steps(3, 5)
    assert hexes(lib.outputs()) != at_save
    for _ in range(2):  # a saved state may be restored again: save and restore copy it whole
        lib.restore(saved)
        assert hexes(lib.outputs()) == at_save
        lib.state.frame.p_G[...] = 1e3  # in place: must not reach the saved state
        lib.restore(saved)
        assert steps(3, 5) == first


def test_step_refuses_bad_dt_and_inputs():
    lib = FlightDynamics(library_params("rigid"))
    with pytest.raises(ValueError, match="dt must be positive"):
        lib.step(0.0, 0.0, FlightInputs())
    with pytest.raises(ValueError, match="F_total_a: contains NaN"):
        lib.step(0.0, DT, FlightInputs(F_total_a=[1.0, np.nan, 0.0]))
    with pytest.raises(ValueError, match=r"quat: expected shape \(4,\)"):
        FlightDynamics(library_params("flexible"), FlightInputs(quat=[1.0, 0.0, 0.0]))
    with pytest.raises(ValueError, match=r"delta_input: expected shape \(1,\)"):
        lib.step(0.0, DT, FlightInputs(delta_input=[0.1, 0.2]))
    with pytest.raises(ValueError, match="thrust_input: contains NaN"):
        lib.step(0.0, DT, FlightInputs(thrust_input=[1.0, np.nan]))
    assert lib.state.frame.t == 0.0  # a refused step leaves the state


@pytest.mark.parametrize("overrides, match", [
    ({"dynamics": "elastic"}, "dynamics: 'elastic' is not one of flexible, rigid"),
    ({"step_size": 0.0}, "step_size: must be > 0"),
    ({"step_size": None}, "step_size: expected a finite number"),
    ({"stop_time": 0.0}, "stop_time: must be > 0"),
    ({"altitude_0": np.inf}, "altitude_0: expected a finite number"),
    ({"altitude_0": 90000.0}, "altitude_0: altitude 90000.0 m is outside"),
    ({"rho": -1.0}, "rho: must be > 0"),
    ({"rigid_body": None}, "rigid_body: the rigid mode needs"),
    ({"controls": ("elevator",)}, r"controls\[0\]: expected a Channel"),
    ({"propulsion": (Channel("left"), Channel("left"))}, "propulsion: channel names repeat"),
    ({"engine_position_a": np.zeros((1, 3))}, r"engine_position_a: expected shape \(2, 3\)"),
    ({"engine_direction_a": np.array([[-1.0, 0, 0], [0, 0, 0]])}, "engine_direction_a: .*engine 1 has a zero"),
    ({"v_a_0": [0.0, np.nan, 0.0]}, "v_a_0: contains NaN"),
    ({"attitude_0": ["a", 0, 0]}, r"attitude_0: expected numbers of shape \(3,\)"),
    ({"gravity": "yes"}, "gravity: expected true or false"),
])
def test_bad_params_name_the_field(overrides, match):
    with pytest.raises(ValueError, match=match):
        library_params(**{"dynamics": "rigid", **overrides})


@pytest.mark.parametrize("make, match", [
    (lambda: Schedule("sine"), "kind: 'sine' is not one of none, step, ramp, doublet"),
    (lambda: Schedule("step", duration=0.0), "duration: must be > 0"),
    (lambda: Schedule("step", amplitude=True), "amplitude: expected a finite number"),
    (lambda: Channel(""), "name: expected a non-empty string"),
    (lambda: Channel("elevator", np.nan), "trim: expected a finite number"),
    (lambda: Channel("elevator", schedule="doublet"), "schedule: expected a Schedule"),
])
def test_bad_channels_name_the_field(make, match):
    with pytest.raises(ValueError, match=match):
        make()


def doublet_closed_form(A, t0, T, t):
    """The (1-cos) doublet of Fig. 11a written out: +A (1 - cos 2 pi tau)/2 on the first period, minus it on the second."""
    tau = (t - t0) / T
    bump = A * (1 - np.cos(2 * np.pi * tau)) / 2
    return bump if 0 <= tau < 1 else -bump if 1 <= tau < 2 else 0.0


@pytest.mark.parametrize("dynamics", ["rigid", "flexible"])
def test_command_is_trim_plus_schedule_plus_input(dynamics):
    """delta = trim + doublet(t) + delta_input, thrust = trim + step(t) + thrust_input at every output
    time, the input of a step held to its end; the initial outputs carry the inputs of inputs0."""
    p = library_params(dynamics)
    elevator, (left, right) = p.controls[0], p.propulsion
    d_in, T_in = np.array([0.03]), np.array([-2.0, 5.0])
    lib = FlightDynamics(p, FlightInputs(delta_input=d_in, thrust_input=T_in))
    out = lib.outputs()
    assert out.delta[0] == pytest.approx(elevator.trim + d_in[0], abs=1e-16)
    np.testing.assert_allclose(out.thrust, [left.trim + T_in[0], right.trim + T_in[1]], rtol=1e-15)
    s = elevator.schedule
    for k in range(N):
        d_in, T_in = np.array([0.01 * np.sin(k)]), np.array([0.5 * k, -0.25 * k])
        t = (k + 1) * DT
        out = lib.step(k * DT, DT, FlightInputs(F_total_a=F_IN, M_total_a=M_IN, delta_input=d_in, thrust_input=T_in))
        expected = elevator.trim + doublet_closed_form(s.amplitude, s.start, s.duration, t) + d_in[0]
        assert out.delta[0] == pytest.approx(expected, abs=1e-15), k
        step = 3.0 if t >= 0.02 else 0.0
        np.testing.assert_allclose(out.thrust, [12.0 + T_in[0], 12.0 + step + T_in[1]], rtol=1e-15, atol=1e-15)
        np.testing.assert_array_equal(lib.outputs().delta, out.delta)


@pytest.mark.parametrize("dynamics", ["rigid", "flexible"])
def test_control_rate_is_the_schedule_derivative_plus_the_input_change(dynamics):
    """delta_dot = d/dt of the doublet (A pi/T sin 2 pi tau, minus it on the second period) + (input_k - input_k-1)/dt:
    a held input that changes moves the surface by that change over the step; a constant one adds no rate."""
    p = library_params(dynamics)
    s = p.controls[0].schedule
    lib = FlightDynamics(p, FlightInputs(delta_input=np.array([0.02])))
    assert lib.outputs().delta_dot[0] == pytest.approx(0.0, abs=1e-15)  # before the doublet, input held
    d_in = 0.02
    for k in range(N):
        change = 0.004 * (k % 3 == 1)  # held on two steps of three
        d_in += change
        t = (k + 1) * DT
        out = lib.step(k * DT, DT, FlightInputs(F_total_a=F_IN, M_total_a=M_IN, delta_input=np.array([d_in])))
        tau = (t - s.start) / s.duration
        slope = s.amplitude * np.pi / s.duration * np.sin(2 * np.pi * tau) * (1 if tau < 1 else -1) * (0 <= tau < 2)
        assert out.delta_dot[0] == pytest.approx(slope + change / DT, rel=1e-12, abs=1e-12), k


def test_thrust_input_acts_as_a_trim_change_on_the_rigid_body():
    """A held thrust_input dT moves the rigid body as the same vehicle with trim thrust + dT does
    (the engines' force and moment about a, Eq. 27, with thrust at mid-step)."""
    dT = np.array([4.0, -1.5])
    p = library_params("rigid")
    shifted = library_params("rigid", propulsion=tuple(replace(c, trim=c.trim + d) for c, d in zip(p.propulsion, dT)))
    with_input, by_trim = FlightDynamics(p), FlightDynamics(shifted)
    for k in range(N):
        a = with_input.step(k * DT, DT, FlightInputs(F_total_a=F_IN, M_total_a=M_IN, thrust_input=dT))
        b = by_trim.step(k * DT, DT, FlightInputs(F_total_a=F_IN, M_total_a=M_IN))
    for name in ("v_a", "omega_a", "quat", "p_G"):
        np.testing.assert_allclose(getattr(a.frame, name), getattr(b.frame, name), rtol=1e-13, atol=1e-15)
    np.testing.assert_allclose(a.thrust, b.thrust, rtol=1e-15)
    assert abs(a.frame.v_a[0] - FlightDynamics(p).step(0.0, DT, FlightInputs(F_total_a=F_IN)).frame.v_a[0]) > 1e-3
