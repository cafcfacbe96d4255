"""The UVLM FMU built from cases/wing_tail.toml: validated, carrying its uvlm document only, run in
fmpy (FMU2Slave, simulate_fmu) and libcosim with the result of UVLM called directly, steady
start, rollback/serialize bit-exact, NaN and folding inputs refused with a logged reason, and
coupled by hand to the beam FMU of the same case in one process (fmpy and libcosim)."""
from dataclasses import replace
from pathlib import Path
import subprocess
import sys
import textwrap
import zipfile

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.validation import validate_fmu

from fmi_helpers import Instance, assert_initialization_refused, assert_step_refused, model_data, run_python
from test_beam_fmu import names
from sharpfmu.uvlm import UVLM, Gust, UVLMInputs, io
from sharpfmu.master.build import build_case, build_unit, communication_step, stop_time
from sharpfmu.master.case import load_case

ROOT = Path(__file__).resolve().parents[2]
CASE = ROOT / "cases" / "wing_tail.toml"
DT, N = 0.005, 6
N_NODES = 27
# inputs set in initialization mode (FMU names) and the same for the library
START = {"delta_elevator": 0.05, "Psi[1,2]": 0.02, "R_a_dot[9,3]": 0.1, "omega_a[2]": 0.01}
NODAL = ("R_a", "Psi", "R_a_dot", "Psi_dot")
OUTPUTS = (names("F_a", (N_NODES, 3)) + names("M_a", (N_NODES, 3)) + names("F_total_G", (3,))
           + ["CL[1]", "CL[2]", "CDi[1]", "Gamma_w_total", "Gamma_b_max"])


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    """{unit: path} of the case's beam.fmu and uvlm.fmu, built with sharpfmu.master.build."""
    return build_case(CASE, tmp_path_factory.mktemp("wing_tail"))


def library_inputs(params):
    """UVLMInputs equal to the FMU's start values overridden by START."""
    inputs = UVLMInputs.at_rest(params)
    inputs.delta[0] = START["delta_elevator"]
    inputs.Psi[0, 1], inputs.R_a_dot[8, 2], inputs.omega_a[1] = START["Psi[1,2]"], 0.1, 0.01
    return inputs


def library_outputs(out):
    """The OUTPUTS of the FMU from UVLMOutputs."""
    return np.r_[out.F_a.ravel(), out.M_a.ravel(), out.F_total_G, out.CL, out.CDi[0], out.Gamma_w_total,
                 np.max(np.abs(out.Gamma_b))]


def direct(n_steps, steady=False, gust=None, turbulence=None):
    case = load_case(CASE)
    params = replace(case.uvlm_params(), gust=gust, turbulence=turbulence)
    inputs = library_inputs(params)
    model = UVLM(params, inputs)
    out = model.solve_steady(inputs, DT) if steady else None
    for k in range(n_steps):
        out = model.step(k * DT, DT, inputs)
    return library_outputs(out)


def test_validates_and_declares_the_beam_names(built):
    assert set(built) == {"beam", "uvlm", "ssp"}  # and the SSP file wiring them
    assert validate_fmu(str(built["uvlm"])) == []
    md = read_model_description(built["uvlm"])
    assert md.coSimulation.modelIdentifier == "wing_tail_uvlm" and md.defaultExperiment.stepSize == "0.005"
    var = {v.name: v for v in md.modelVariables}
    beam = {v.name: v for v in read_model_description(built["beam"]).modelVariables}
    for name in names("R_a", (N_NODES, 3)) + names("Psi_dot", (N_NODES, 3)) + names("quat", (4,)):
        assert var[name].causality == "input" and beam[name].causality == "output", name
    for name in names("F_a", (N_NODES, 3)) + names("M_a", (N_NODES, 3)):
        assert var[name].causality == "output" and beam[name].causality == "input", name
    assert float(var["R_a[27,2]"].start) == 2.5 and var["delta_elevator"].unit == "rad"
    assert var["free_wake"].type == "Boolean" and var["wake_rows"].type == "Integer"
    assert "2: tail" in var["CL[2]"].description


def test_carries_the_uvlm_document_only(built, tmp_path):
    """resources/ holds the unit's document (no case file): the case's at its communication step and
    stop time ([study] dynamic t_end = 0.1 s, the DefaultExperiment's stopTime)."""
    with zipfile.ZipFile(built["uvlm"]) as z:
        assert [n for n in model_data(z) if n.endswith(".json")] == ["resources/uvlm.json"]
        carried = z.read("resources/uvlm.json").decode()
    case = load_case(CASE)
    expected = replace(case.uvlm_document(communication_step(case)), stop_time=stop_time(case))
    io.write(expected, tmp_path / "expected.json")
    assert carried == (tmp_path / "expected.json").read_text()
    assert read_model_description(str(built["uvlm"])).defaultExperiment.stopTime == "0.1"
    assert io.read(tmp_path / "expected.json").controls == ("elevator",)


def test_fmu2slave_matches_the_library(built):
    u = Instance(built["uvlm"], start=START)
    u.step(DT, N)
    got = np.array(u.real(*OUTPUTS))
    u.close()
    expected = direct(N)
    np.testing.assert_array_equal(got, expected)
    assert expected[-5] > 0.2 and expected[-4] != 0.0  # wing CL; tail CL with its elevator


def test_control_rate_input_is_the_library_delta_dot(built):
    """The input delta_dot_elevator (start 0) is UVLMInputs.delta_dot: with the elevator turning at
    0.7 rad/s the FMU's outputs equal the library's to the bit, and its flap's own velocity changes the
    tail's lift against the deflection held."""
    assert float({v.name: v for v in read_model_description(str(built["uvlm"])).modelVariables}[
        "delta_dot_elevator"].start) == 0.0
    u = Instance(built["uvlm"], start=START | {"delta_dot_elevator": 0.7})
    u.step(DT, N)
    got = np.array(u.real(*OUTPUTS))
    u.close()
    params = load_case(CASE).uvlm_params()
    inputs = replace(library_inputs(params), delta_dot=np.array([0.7]))
    model = UVLM(params, inputs)
    for k in range(N):
        out = model.step(k * DT, DT, inputs)
    np.testing.assert_array_equal(got, library_outputs(out))
    assert abs(out.CL[1] - direct(N)[-4]) > 1e-3 * abs(out.CL[1])


def test_gust_kind_is_an_enumeration_set_by_its_integer(built):
    """gust_kind is of the FMI Enumeration type GustKind and reaches the UVLM as an Integer: the
    sharp-edged gust (2) of 1 m/s with its front downstream of the lattice (x0 = 100 m) gives the
    library's Gust("sharp") bit for bit."""
    var = {v.name: v for v in read_model_description(built["uvlm"]).modelVariables}
    assert var["gust_kind"].declaredType.name == "GustKind"
    assert [(i.name, int(i.value)) for i in var["gust_kind"].declaredType.items] == [
        ("none", 0), ("1-cos", 1), ("sharp", 2)]
    u = Instance(built["uvlm"], start={**START, "gust_kind": 2, "gust_amplitude": 1.0, "gust_x0": 100.0})
    assert u.slave.getInteger([u.vr["gust_kind"]]) == [2]
    u.step(DT, N)
    got = np.array(u.real(*OUTPUTS))
    u.close()
    np.testing.assert_array_equal(got, direct(N, gust=Gust(kind="sharp", amplitude=1.0, x0=100.0)))
    assert abs(got[-5] - direct(N)[-5]) > 1e-3  # the wing's CL moved by the gust


def test_control_trim_is_the_start_of_its_input(built, tmp_path):
    """[controls.elevator] trim is the start of the uvlm's delta_elevator (the flightdyn's initial
    command; in a clamped case the deflection held): the FMU of the case with trim = 0.05 stepped
    from its start values equals the wing_tail FMU given delta_elevator = 0.05."""
    path = tmp_path / "trimmed.toml"
    path.write_text(CASE.read_text() + "\n[controls.elevator]\ntrim = 0.05\n")
    fmu = build_unit(load_case(path), "uvlm", tmp_path)
    assert {v.name: v for v in read_model_description(str(fmu)).modelVariables}["delta_elevator"].start == "0.05"
    runs = []
    for f, start in ((fmu, {}), (built["uvlm"], {"delta_elevator": 0.05})):
        u = Instance(f, start=start)
        u.step(DT, N)
        runs.append(np.array(u.real(*OUTPUTS)))
        u.close()
    np.testing.assert_array_equal(*runs)


@pytest.mark.slow  # a build of its own: 19 s on the busy machine
def test_turbulence_of_the_document_with_its_seed_and_intensities_as_parameters(tmp_path):
    """A case with [aero.turbulence] builds a uvlm FMU with the parameters turbulence_seed and
    turbulence_sigma_u/v/w; set to another seed and intensity it gives the library's UVLM with that
    Turbulence bit for bit, and the lift differs from calm air."""
    path = tmp_path / "turbulent.toml"
    path.write_text(CASE.read_text().replace("wake_rows = 40\n", "wake_rows = 40\n[aero.turbulence]\n"
                                             "sigma = 1.0\nlength_scale = 20.0\nperiod = 100.0\n") + "\n")
    case = load_case(path)
    fmu = build_unit(case, "uvlm", tmp_path)
    u = Instance(fmu, start={**START, "turbulence_seed": 5, "turbulence_sigma_w": 2.0})
    u.step(DT, N)
    got = np.array(u.real(*OUTPUTS))
    u.close()
    turbulence = replace(case.aero.turbulence, seed=5, sigma=(1.0, 1.0, 2.0))
    np.testing.assert_array_equal(got, direct(N, turbulence=turbulence))
    assert abs(got[-5] - direct(N)[-5]) > 1e-3  # the wing's CL moved by the turbulence


def test_one_kernel_thread_gives_the_same_outputs(built):
    """``threads = 1`` (for busy machines: docs/simulate.md) changes the speed, not the result:
    each target's Biot-Savart sum is serial in both."""
    results = []
    for threads in (0, 1):
        u = Instance(built["uvlm"], start={**START, "threads": threads})
        u.step(DT, N)
        results.append(np.array(u.real(*OUTPUTS)))
        u.close()
    np.testing.assert_array_equal(*results)


@pytest.mark.parametrize("start, expected", [
    ({"threads": -1}, "threads: expected an integer >= 0, got -1"),
    ({"V_inf": 0.0}, "V_inf: must be > 0, got 0.0"),
    ({"epsilon": 1.5}, "epsilon must lie in [0, 1]"),
    ({"wake_rows": 0}, "wake_rows must be >= 1"),
])
def test_bad_parameters_fail_initialization_naming_them(built, start, expected):
    assert_initialization_refused(built["uvlm"], start, expected, DT)


def test_simulate_fmu_and_libcosim_match_the_library(built):
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave
    expected = direct(N)
    res = simulate_fmu(str(built["uvlm"]), stop_time=N * DT, step_size=DT, output_interval=DT, output=OUTPUTS,
                       start_values=START)
    np.testing.assert_allclose([res[v][-1] for v in OUTPUTS], expected, rtol=1e-12, atol=1e-12)
    ex = CosimExecution.from_step_size(step_size=int(DT * 1e9))
    idx = ex.add_local_slave(CosimLocalSlave(fmu_path=str(built["uvlm"]), instance_name="uvlm"))
    vr = {v.name: v.valueReference for v in read_model_description(built["uvlm"]).modelVariables}
    for name, value in START.items():
        assert ex.real_initial_value(idx, vr[name], value)
    obs = CosimObserver.create_last_value()
    ex.add_observer(obs)
    assert ex.step(N)
    got = obs.last_real_values(slave_index=idx, variable_references=[vr[v] for v in OUTPUTS])
    np.testing.assert_allclose(got, expected, rtol=1e-9, atol=1e-9)  # libcosim's dt differs by 1 ulp


def test_steady_start_gives_the_steady_solution_then_holds_it(built):
    u = Instance(built["uvlm"], start={**START, "steady_start": True})
    initial = np.array(u.real(*OUTPUTS))
    u.step(DT, 2)
    after = np.array(u.real(*OUTPUTS))
    u.close()
    np.testing.assert_array_equal(initial[:-2], direct(0, steady=True)[:-2])
    # wing CL stays near steady: the finite steady wake is the one the steps keep (the lattice
    # velocities of START turn the wake a little: measured CL -0.1 %)
    assert abs(after[-5] - initial[-5]) < 0.02 * initial[-5]


def test_given_steady_start_is_the_state_handed_over(built):
    """steady_given: the FMU starts from the parameters Gamma_b_0, X_w_0 (what a trim hands over; here
    the library's steady solution on the same inputs with wake panels of 2 dt, which the FMU's own
    steady solve would not give), its initial outputs are that state's bit for bit and its next step
    is the library's from that state; a wake_rows other than the built one is refused, named."""
    from sharpfmu.common import ports
    params = load_case(CASE).uvlm_params()
    inputs = library_inputs(params)
    model = UVLM(params, inputs)
    steady = library_outputs(model.solve_steady(inputs, 2 * DT))
    given = {**START, "steady_start": True, "steady_given": True, **ports.Gamma_b_0.values(model.state.Gamma_b),
             **ports.X_w_0.values(model.wake_corners())}
    u = Instance(built["uvlm"], start=given)
    initial = np.array(u.real(*OUTPUTS))
    u.step(DT, 1)
    after = np.array(u.real(*OUTPUTS))
    u.close()
    np.testing.assert_array_equal(initial[:-2], steady[:-2])
    np.testing.assert_array_equal(after, library_outputs(model.step(0.0, DT, inputs)))
    assert_initialization_refused(built["uvlm"], {**given, "wake_rows": 7}, "X_w_0 holds wakes of the built wake_rows")


def test_density_input_scales_the_loads_step_by_step(built):
    """rho is an input (start: the document's density): at the same kinematics the loads of
    every step are rho_k / rho_0 times those at rho_0 (Eqs. 7-8 linear in rho, 1e-13) and the
    circulation, solved without rho (Eq. 2), and the coefficients are unchanged."""
    md = {v.name: v for v in read_model_description(built["uvlm"]).modelVariables}
    rho_0 = load_case(CASE).uvlm_params().rho
    assert md["rho"].causality == "input" and float(md["rho"].start) == rho_0 and "rho" not in \
        [v.name for v in md.values() if v.causality == "parameter"]
    loads = names("F_a", (N_NODES, 3)) + names("M_a", (N_NODES, 3)) + names("F_total_G", (3,))
    rest = ["CL[1]", "CL[2]", "CDi[1]", "Gamma_w_total", "Gamma_b_max"]
    ref, varied = Instance(built["uvlm"], start=START), Instance(built["uvlm"], start=START)
    for k in range(N):
        rho = rho_0 * (1.0 + 0.5 * k)
        varied.set("rho", rho)
        ref.step(DT)
        varied.step(DT)
        a, b = np.array(ref.real(*loads, *rest)), np.array(varied.real(*loads, *rest))
        n = len(loads)
        np.testing.assert_allclose(b[:n], rho / rho_0 * a[:n], rtol=1e-13, atol=1e-13 * np.abs(b[:n]).max())
        np.testing.assert_allclose(b[n:], a[n:], rtol=1e-13)
    ref.close()
    varied.close()
    assert_step_refused(built["uvlm"], DT, ("rho", -0.1), "rho: must be > 0")


def test_uniform_gust_input_is_the_turned_free_stream(built):
    """v_gust_G = (0, 0, w) in G on the case's free stream V at alpha equals, from the steady start
    on, the free stream V' = |u|, alpha' = atan2(u_z, u_x) of u = u_inf + v_gust without it
    (the lattice and the wake in the same disturbed stream): the loads to 1e-12."""
    p, w = load_case(CASE).uvlm_params(), 0.8
    u = p.u_inf_G + [0.0, 0.0, w]
    common = START | {"steady_start": True}
    gust = Instance(built["uvlm"], start=common | {"v_gust_G[3]": w})
    turned = Instance(built["uvlm"], start=common | {"V_inf": float(np.hypot(u[0], u[2])),
                                                     "alpha": float(np.arctan2(u[2], u[0]))})
    still = Instance(built["uvlm"], start=common)
    loads = names("F_a", (N_NODES, 3)) + names("M_a", (N_NODES, 3)) + names("F_total_G", (3,)) + ["Gamma_b_max"]
    for k in range(N + 1):
        a, b = np.array(gust.real(*loads)), np.array(turned.real(*loads))
        np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-12 * np.abs(b).max())
        for unit in (gust, turned, still):
            unit.step(DT)
    lift = gust.real("F_total_G[3]")[0] - still.real("F_total_G[3]")[0]
    for unit in (gust, turned, still):
        unit.close()
    assert lift > 0.0  # an upward gust adds lift


def test_rollback_and_serialize_are_bit_exact(built):
    """Across deforming steps (A_b LU rebuilt) and rigid ones (cached LU reused)."""
    u = Instance(built["uvlm"], start=START)
    u.step(DT, 3)
    state = u.slave.getFMUstate()
    t0 = u.t

    def run():
        u.t = t0
        for k in range(4):
            u.set("Psi[27,1]", 0.01 * (k % 2))  # bend the right tail tip on every other step
            u.step(DT)
        return np.array(u.real(*OUTPUTS))

    first = run()
    u.slave.setFMUstate(state)
    assert np.array_equal(run(), first)
    u.slave.setFMUstate(u.slave.deSerializeFMUstate(u.slave.serializeFMUstate(state)))
    assert np.array_equal(run(), first)
    u.slave.freeFMUstate(state)
    u.close()


def folded_tip():
    """R_a of the left wing tip moved inboard past its neighbour: the lattice folds."""
    R0 = load_case(CASE).structure.R0_a
    return R0[7, 1] + 0.5  # node 1 (y = -8) to y = -6.5, beyond node 2 (y = -7)


@pytest.mark.parametrize("bad, expected", [
    (("Psi_dot[3,2]", np.nan), "input Psi_dot[3,2] is not finite: step refused"),
    (("quat[1]", np.inf), "input quat[1] is not finite"),
    (("quat[1]", 0.5), "quat must be a unit quaternion"),
    (("R_a[1,2]", folded_tip()), "surface 'wing': panel(s) with a fold"),
])
def test_bad_input_is_discarded_logged_and_host_survives(built, bad, expected):
    assert_step_refused(built["uvlm"], DT, bad, expected)


# beam output -> uvlm input and uvlm output -> beam input, scalar names
BEAM_TO_UVLM = [n for v in NODAL for n in names(v, (N_NODES, 3))] + [
    n for v, s in (("v_a", 3), ("omega_a", 3), ("quat", 4), ("p_G", 3)) for n in names(v, (s,))]
UVLM_TO_BEAM = names("F_a", (N_NODES, 3)) + names("M_a", (N_NODES, 3))
TIP = ["R_tip_a[3]", "R_a[17,3]"]  # beam tip outputs


def jacobi_fmpy(built, n_steps):
    """Both FMUs in one fmpy process, Jacobi coupling by hand (outputs of step k -> inputs of k+1)."""
    beam, uvlm = Instance(built["beam"], "beam"), Instance(built["uvlm"], "uvlm")
    beam_out = [beam.vr[n] for n in BEAM_TO_UVLM]
    uvlm_in = [uvlm.vr[n] for n in BEAM_TO_UVLM]
    loads_out = [uvlm.vr[n] for n in UVLM_TO_BEAM]
    loads_in = [beam.vr[n] for n in UVLM_TO_BEAM]
    for _ in range(n_steps):
        state, loads = beam.slave.getReal(beam_out), uvlm.slave.getReal(loads_out)
        uvlm.slave.setReal(uvlm_in, state)
        beam.slave.setReal(loads_in, loads)
        uvlm.step(DT)
        beam.step(DT)
    got = np.r_[beam.real(*TIP), uvlm.real(*OUTPUTS)]
    beam.close()
    uvlm.close()
    return got


def test_beam_and_uvlm_coupled_by_hand_in_fmpy_and_libcosim(built):
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave
    n_steps = 20
    fmpy_result = jacobi_fmpy(built, n_steps)
    # the loads reach the beam: its tip moves (the impulsive start sets it oscillating: z_tip -5.8e-5, +4.7e-5,
    # -6.2e-4 m after 10, 20, 40 steps; the old BDF2 rate across the start kicked it to +1.5e-4 at 20)
    assert np.all(np.isfinite(fmpy_result)) and abs(fmpy_result[0]) > 1e-5
    ex = CosimExecution.from_step_size(step_size=int(DT * 1e9))
    b = ex.add_local_slave(CosimLocalSlave(fmu_path=str(built["beam"]), instance_name="beam"))
    a = ex.add_local_slave(CosimLocalSlave(fmu_path=str(built["uvlm"]), instance_name="uvlm"))
    vr = {unit: {v.name: v.valueReference for v in read_model_description(built[unit]).modelVariables}
          for unit in ("beam", "uvlm")}
    for name in BEAM_TO_UVLM:
        assert ex.connect_real_variables(b, vr["beam"][name], a, vr["uvlm"][name]) == 0  # C status: 0 is success
    for name in UVLM_TO_BEAM:
        assert ex.connect_real_variables(a, vr["uvlm"][name], b, vr["beam"][name]) == 0  # C status: 0 is success
    obs = CosimObserver.create_last_value()
    ex.add_observer(obs)
    assert ex.step(n_steps)
    got = np.r_[obs.last_real_values(slave_index=b, variable_references=[vr["beam"][n] for n in TIP]),
                obs.last_real_values(slave_index=a, variable_references=[vr["uvlm"][n] for n in OUTPUTS])]
    np.testing.assert_allclose(got, fmpy_result, rtol=1e-7, atol=1e-9)


def test_conformance_checker_passes(built):
    checker = ROOT.parent / "shared" / "tools" / "fmu_conformance.py"
    if not checker.exists():
        pytest.skip("shared/tools/fmu_conformance.py not present")
    run = subprocess.run([sys.executable, str(checker), str(built["uvlm"]), "--steps", "10"],
                         capture_output=True, text=True, timeout=300)
    assert run.returncode == 0 and "0 failed" in run.stdout, run.stdout[-2000:]


@pytest.mark.slow
def test_reset_and_initialise_again_is_a_fresh_instance(built):
    """fmi2Reset of the uvlm after steps and a saved state, with a logging callback, three times
    in one process: each re-initialised run gives a fresh instance's outputs bit for bit, and
    the process exits 0 (issue 14 saw heap corruption at exit here; not reproduced since)."""
    run = run_python(textwrap.dedent(f"""
        from fmi_helpers import Instance, LogCapture
        outputs = {list(OUTPUTS)!r}
        fresh = Instance({str(built['uvlm'])!r}, start={START!r})
        fresh.step({DT}, 4)
        ref = fresh.real(*outputs)
        fresh.close()
        log = LogCapture()
        u = Instance({str(built['uvlm'])!r}, callbacks=log.callbacks, logging=True)
        u.step({DT}, 3)
        for _ in range(3):
            state = u.slave.getFMUstate()
            u.slave.reset()
            u.slave.freeFMUstate(state)
            u.t = 0.0
            u.initialize({START!r})
            u.step({DT}, 4)
            print(u.real(*outputs) == ref)
        u.close()
        print([r for r in log.records if r[0] != 0])  # not debug messages
    """), timeout=600)
    assert run.returncode == 0, run.stderr[-3000:]
    assert run.stdout.splitlines() == ["True"] * 3 + ["[]"]
