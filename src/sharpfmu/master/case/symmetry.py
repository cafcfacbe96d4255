"""``[aero] symmetry = true``: the checks of a half model (the vehicle's y_a >= 0 half, mirrored
in the plane y_a = 0; sharpfmu.uvlm.symmetry).

Everything of a half model must be symmetric about the plane: the lattice in y_a >= 0 without
panels on the plane, no sideslip, a gust in the x-z plane, no turbulence (UVLM checks,
``uvlm.symmetry.check_params``); the beam in y_a >= 0, its clamped nodes or free-flight
reference node on the plane; no lateral load, lateral gravity or lateral initial motion
(v_y, roll, yaw rates, roll and yaw angles, p_y), sideslip or lateral motion in the aero studies,
no flutter study (the linear models have no images). A failed check is one CaseError naming
``aero.symmetry``. ``cut_on_plane`` then halves what the plane cuts in two: the members lying
on it (their section stiffness and mass: the half fuselage carries half the loads with half
the stiffness), the lumped masses and loads at its nodes. Controls need no check: a half model's control is mirrored with its
surface, so it is symmetric by construction (an aileron cannot be said).
"""
from dataclasses import replace

import numpy as np

from sharpfmu.master.case.reader import CaseError
from sharpfmu.uvlm.symmetry import PLANE_TOLERANCE, check_params

KEY = "aero.symmetry"


def _refuse(message):
    raise CaseError(f"{KEY}: {message}")


def check_half_model(case):
    """CaseError naming ``aero.symmetry`` for the first part of ``case`` that is not a half model."""
    try:
        check_params(case.uvlm_params())
    except ValueError as exc:
        _refuse(str(exc))
    R0_a = case.structure.R0_a
    if R0_a[:, 1].min() < -PLANE_TOLERANCE:
        node = int(np.argmin(R0_a[:, 1]))
        _refuse(f"node {node} lies at y_a = {R0_a[node, 1]:.6g} m < 0: a half model lies in y_a >= 0")
    on_plane = np.abs(R0_a[:, 1]) <= PLANE_TOLERANCE
    kind = "reference node" if case.boundary.free_flight else "clamped node"
    for node in case.boundary.nodes:
        if not on_plane[node]:
            _refuse(f"the {kind} {node} lies at y_a = {R0_a[node, 1]:.6g} m: a half beam starts on the "
                    "plane y_a = 0")
    for load in case.loads:
        if on_plane[load.node] and np.any(load.values[[1, 3, 5]] != 0):
            _refuse(f"the load at node {load.node} on the plane has a lateral part (F_y, M_x, M_z = "
                    f"{load.values[[1, 3, 5]].tolist()}): not symmetric")
    if case.gravity.enabled and case.gravity.g_G[1] != 0:
        _refuse(f"gravity g = {case.gravity.g_G.tolist()} has a y component: not symmetric")
    for lm in case.lumped_masses:
        if on_plane[lm.node] and lm.xi[1] != 0:
            _refuse(f"the lumped mass at node {lm.node} on the plane has its cg off the plane (xi_y = {lm.xi[1]:g} m)")
    for e in case.engines:
        if on_plane[e.node]:
            _refuse(f"the engine {e.name!r} sits on the plane (node {e.node}): a half model's engines lie off it")
    if "flutter" in case.study.run:
        _refuse("study.run has 'flutter': the linear analyses have no half model (run the full model)")
    steady, unsteady = case.study.aero_steady, case.study.aero_unsteady
    if steady.beta is not None and any(b != 0 for b in steady.beta):
        _refuse(f"study.aero_steady.beta = {list(steady.beta)}: a half model needs beta = 0")
    pitch, plunge = (None, None) if unsteady is None else (unsteady.pitch, unsteady.plunge)
    if pitch is not None and (pitch.axis[0] != 0 or pitch.axis[2] != 0 or pitch.point[1] != 0):
        _refuse(f"study.aero_unsteady.pitch: axis {list(pitch.axis)} through {list(pitch.point)} is not a "
                "symmetric motion (axis along y_a through a point of the plane)")
    if plunge is not None and plunge.direction[1] != 0:
        _refuse(f"study.aero_unsteady.plunge.direction = {list(plunge.direction)} has a y component")
    f = case.flight
    for name, values in (("v_a", f.v_a[[1]]), ("omega_a", f.omega_a[[0, 2]]), ("attitude", f.attitude[[0, 2]]),
                         ("p_G", f.p_G[[1]])):
        if np.any(values != 0):
            _refuse(f"flight.{name} = {np.asarray(getattr(f, name)).tolist()} is not a symmetric motion "
                    "(no sideways velocity or position, roll or yaw)")


def cut_on_plane(case):
    """The half model of ``case`` (checked by ``check_half_model``) with what the plane cuts in two
    halved: elements with all nodes on y_a = 0 (stiffness S and mass M_cs), lumped masses (mass
    and J_cg) and loads at nodes on it."""
    s = case.structure
    on_plane = np.abs(s.R0_a[:, 1]) <= PLANE_TOLERANCE
    cut = np.all(on_plane[s.connectivity], axis=1)
    structure = replace(s, S=np.where(cut[:, None, None], 0.5 * s.S, s.S),
                        M_cs=np.where(cut[:, None, None], 0.5 * s.M_cs, s.M_cs))
    masses = tuple(replace(lm, mass=0.5 * lm.mass, J_cg=0.5 * np.asarray(lm.J_cg)) if on_plane[lm.node] else lm
                   for lm in case.lumped_masses)
    loads = tuple(replace(load, values=0.5 * load.values) if on_plane[load.node] else load for load in case.loads)
    return replace(case, structure=structure, lumped_masses=masses, loads=loads)
