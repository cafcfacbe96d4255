"""Rigid-body mass properties of a beam model (for the rigid 6-DOF model of the same vehicle).

``mass_properties(model)`` integrates the section mass matrices (Eq. 20: m, cg offset,
inertia per unit length about the reference line) along every element of the reference
(undeformed) configuration and adds the lumped masses: the 6x6 rigid-body mass matrix about
the origin of a, M = sum w A^T M_B A with A = [[I, -r~], [0, I]] (a point at r moves with
v - r~ omega under a rigid motion (v, omega)) and M_B the section (or lumped) mass matrix in a
axes. Gauss quadrature with nodes-per-element + 1 points is exact for the straight elements
of the case files (the integrand is quadratic along a 2-node element).

``rigid_body_table(model)`` writes the result as a case file's ``[rigid_body]`` table, and
``rigid_case_text(case_path)`` a rigid 6-DOF variant of a free-flight case file (a case with
that file as its ``base``; cases/hale_rigid.toml is one).
"""
from dataclasses import dataclass
import os
from pathlib import Path

import numpy as np

from sharpfmu.beam.element import IntegrationPoints


@dataclass(frozen=True)
class MassProperties:
    """``mass`` [kg], ``cg_a`` (3,) [m] in a, ``J_cg_a`` (3, 3) [kg m^2] about the cg in a axes,
    ``J_o_a`` about the origin of a, ``matrix`` the 6x6 rigid-body mass matrix about the origin."""
    mass: float
    cg_a: np.ndarray
    J_cg_a: np.ndarray
    J_o_a: np.ndarray
    matrix: np.ndarray


def _transport(r):
    """(..., 6, 6) A = [[I, -r~], [0, I]] of points r (..., 3)."""
    A = np.zeros(r.shape[:-1] + (6, 6))
    A[..., :3, :3] = np.eye(3)
    A[..., 3:, 3:] = np.eye(3)
    A[..., :3, 3:] = -skew_many(r)
    return A


def skew_many(r):
    r = np.asarray(r, float)
    out = np.zeros(r.shape[:-1] + (3, 3))
    out[..., 0, 1], out[..., 0, 2], out[..., 1, 2] = -r[..., 2], r[..., 1], -r[..., 0]
    out[..., 1, 0], out[..., 2, 0], out[..., 2, 1] = r[..., 2], -r[..., 1], r[..., 0]
    return out


def mass_properties(model) -> MassProperties:
    """Mass, cg and inertia of the BeamModel ``model`` in its reference configuration (frame a)."""
    pts = IntegrationPoints.gauss(model, model.nodes_per_element + 1)
    M_B = pts.rotate_section(model.M_cs)                                   # (e, g, 6, 6) in a axes
    r = np.einsum("gn,enk->egk", pts.N, model.R0_a[model.connectivity])    # Gauss points in a
    A = _transport(r)
    M = np.einsum("eg,egji,egjk,egkl->il", pts.wJ, A, M_B, A)
    for lm in model.lumped:
        A = _transport(model.R0_a[lm.node])
        M += A.T @ lm.mass_matrix() @ A
    M = 0.5 * (M + M.T)
    m = M[0, 0]
    c = np.array([M[5, 1], M[3, 2], M[4, 0]]) / m                          # M[3:, :3] = m c~
    J_o = M[3:, 3:]
    J_cg = J_o - m * (c @ c * np.eye(3) - np.outer(c, c))
    return MassProperties(float(m), c, J_cg, J_o, M)


def rigid_body_table(props: MassProperties) -> str:
    """``[rigid_body]`` case-file table of ``props`` (17 significant digits)."""
    J = ", ".join("[" + ", ".join(f"{x:.17g}" for x in row) + "]" for row in props.J_cg_a)
    cg = ", ".join(f"{x:.17g}" for x in props.cg_a)
    return f"[rigid_body]\nmass = {props.mass:.17g}\ncg = [{cg}]\ninertia = [{J}]\n"


def rigid_case_text(case_path, out_dir=".", sigma=None) -> str:
    """A case file in ``out_dir`` that is the free-flight case ``case_path`` (its ``base``, by
    relative path) flown as a rigid 6-DOF body: ``[flight] dynamics = "rigid"`` and the
    ``[rigid_body]`` of its beam model (stiffness scale ``sigma``: irrelevant to the mass)."""
    from sharpfmu.master.case import load_case
    case = load_case(case_path)
    if case.flight.dynamics == "rigid":
        raise ValueError(f"{case_path}: already a rigid case")
    base = Path(os.path.relpath(Path(case_path).resolve(), Path(out_dir).resolve())).as_posix()
    return (f"# Rigid 6-DOF variant of {Path(case_path).name} (sharpfmu.master.analyses.mass_properties.rigid_case_text): the same\n"
            f"# lifting surfaces, engines and controls; mass, cg and inertia of its beam model.\n"
            f'[case]\nbase = "{base}"\nname = "{case.name}_rigid"\n\n[flight]\ndynamics = "rigid"\n\n'
            + rigid_body_table(mass_properties(case.beam_model(sigma))))


def write_rigid_case(case_path, out_path, sigma=None) -> Path:
    """Write ``rigid_case_text(case_path)`` to ``out_path``; returns the path."""
    out_path = Path(out_path)
    out_path.write_text(rigid_case_text(case_path, out_path.parent, sigma))
    return out_path


__all__ = ["MassProperties", "mass_properties", "rigid_body_table", "rigid_case_text", "write_rigid_case"]
