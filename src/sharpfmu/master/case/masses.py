"""Lumped masses ``[[lumped_masses]]``: point masses rigidly attached to nodes (Eq. 20 form)."""
import numpy as np

from sharpfmu.beam.model import LumpedMass


def _inertia(t):
    """``inertia`` [kg m^2] about the mass's own cg: [Jxx, Jyy, Jzz] or a 3x3 matrix."""
    value = t.raw("inertia", [0.0, 0.0, 0.0])
    shape = (3,) if isinstance(value, list) and value and not isinstance(value[0], list) else (3, 3)
    J = t.as_array("inertia", value, shape)
    J = np.diag(J) if shape == (3,) else J
    if not np.allclose(J, J.T) or np.linalg.eigvalsh(0.5 * (J + J.T)).min() < -1e-12 * max(1.0, abs(J).max()):
        raise t.error("inertia", "must be symmetric positive semi-definite")
    return J


def parse_lumped_mass(t, structure):
    """One ``[[lumped_masses]]`` table -> LumpedMass (offset and inertia in frame a axes)."""
    lm = LumpedMass(node=structure.node(t.raw("node"), t.key("node")),
                    mass=t.real("mass", positive=True, unit="kg"),
                    xi=t.array("offset", (3,), [0.0, 0.0, 0.0]), J_cg=_inertia(t))
    t.done()
    return lm
