"""The contract between the units: every quantity they exchange, declared once.

A ``Port`` names one exchanged quantity with its shape, SI unit, frame and description.
The FMU adapters declare their inputs and outputs from these (``SharpSlave.input_port`` /
``output_port``), so a beam output and the uvlm input it feeds are one declaration; the
master links units port by port (``sharpfmu.master.cosim.links``) and sets the start
parameters of ``START`` by the names these objects give (``Port.names``, ``Port.values``).

Shapes use symbolic sizes resolved per model: ``NODES`` (beam nodes), ``ENGINES``, ``CONTROLS``,
``PANELS`` (bound rings of all surfaces), ``WAKE_CORNERS`` (wake corners of all surfaces).
FMI variable names of arrays are structured, 1-based: ``R_a[3,2]`` is y of node 3.
Frames (the paper's notation): G inertial, a body-fixed, B the node triad (section frame).
"""
from dataclasses import dataclass
import re

import numpy as np

NODES = "n_nodes"
ENGINES = "n_engines"
CONTROLS = "n_controls"
PANELS = "n_panels"
WAKE_CORNERS = "n_wake_corners"
_STRUCTURED = re.compile(r"^(?P<base>[^\[]+)(\[(?P<index>\d+(,\d+)*)\])?$")


def structured_names(name, shape) -> list:
    """FMI structured names of an array variable of ``shape``, row-major, 1-based:
    ``R_a[1,1]``, ``R_a[1,2]``, ...; ``[name]`` for a scalar."""
    if not shape:
        return [name]
    return [f"{name}[{','.join(str(i + 1) for i in idx)}]" for idx in np.ndindex(*shape)]


def split_name(name) -> tuple:
    """(base, 1-based index tuple) of a structured name: ``"R_a[3,2]"`` -> ``("R_a", (3, 2))``."""
    m = _STRUCTURED.match(name)
    if m is None:
        raise ValueError(f"{name!r} is not a structured variable name")
    return m["base"], tuple(int(i) for i in m["index"].split(",")) if m["index"] else ()


@dataclass(frozen=True)
class Port:
    """One exchanged quantity. ``shape``: ints and symbolic sizes (NODES, ENGINES);
    ``frame``: the axes its components are in (None: a scalar or not a vector);
    ``start``: the value at rest in the reference configuration (a scalar broadcast, or an array);
    ``type``: float, int or bool (the FMI type)."""
    name: str
    shape: tuple
    unit: str
    description: str
    frame: str | None = None
    start: float | tuple = 0.0
    type: type = float

    def sized(self, **sizes) -> tuple:
        """The shape with its symbolic sizes replaced by ``sizes`` (e.g. n_nodes=21)."""
        try:
            return tuple(sizes[d] if isinstance(d, str) else d for d in self.shape)
        except KeyError as missing:
            raise ValueError(f"port {self.name}: size {missing} not given") from None

    def names(self, **sizes) -> list:
        """FMI variable names of the port, row-major: ``R_a[1,1]``, ``R_a[1,2]``, ..."""
        return structured_names(self.name, self.sized(**sizes))

    def values(self, value) -> dict:
        """{FMI variable name: float} of an array ``value`` of this port's shape (its sizes
        are read from the value); a scalar port gives {name: value}."""
        a = np.asarray(value)
        if a.ndim != len(self.shape):
            raise ValueError(f"port {self.name}: expected {len(self.shape)} dimensions, got shape {a.shape}")
        if a.ndim == 0:
            return {self.name: value.item() if hasattr(value, "item") else value}
        return dict(zip(structured_names(self.name, a.shape), map(float, a.ravel())))


def control(name: str) -> Port:
    """Deflection of the control surface ``name`` (a port per surface: flightdyn -> uvlm)."""
    return Port(f"delta_{name}", (), "rad", f"deflection of control surface {name!r}, positive trailing edge down")


def control_rate(name: str) -> Port:
    """Rate of the deflection of the control surface ``name`` (uvlm input; 0: the deflection held)."""
    return Port(f"delta_dot_{name}", (), "rad/s", f"rate of deflection of control surface {name!r} (its surface "
                "velocity in the non-penetration condition and the loads)")


# ---- frame motion (beam -> uvlm, flightdyn; rigid flightdyn -> uvlm) -------------------------
v_a = Port("v_a", (3,), "m/s", "velocity of the origin of frame a, in a", "a")
omega_a = Port("omega_a", (3,), "rad/s", "angular velocity of frame a, in a", "a")
quat = Port("quat", (4,), "1", "orientation of frame a, unit scalar-first quaternion a -> G", "G",
            (1.0, 0.0, 0.0, 0.0))
p_G = Port("p_G", (3,), "m", "position of the origin of frame a in G", "G")
FRAME_MOTION = (v_a, omega_a, quat, p_G)

# ---- nodal state of the structure (beam -> uvlm) ---------------------------------------------
R_a = Port("R_a", (NODES, 3), "m", "nodal position in a", "a")
Psi = Port("Psi", (NODES, 3), "rad", "nodal CRV, rotation of the node triad from its reference", "a")
R_a_dot = Port("R_a_dot", (NODES, 3), "m/s", "time derivative of R_a", "a")
Psi_dot = Port("Psi_dot", (NODES, 3), "rad/s", "time derivative of Psi", "a")
NODAL_STATE = (R_a, Psi, R_a_dot, Psi_dot)

# ---- loads (uvlm -> beam; resultants uvlm -> rigid flightdyn) --------------------------------
F_a = Port("F_a", (NODES, 3), "N", "aerodynamic nodal force in a, dead over a step", "a")
M_a = Port("M_a", (NODES, 3), "N.m", "aerodynamic nodal moment about the node in a, dead over a step", "a")
NODAL_LOADS = (F_a, M_a)
F_total_a = Port("F_total_a", (3,), "N", "resultant aerodynamic force on the vehicle, in a", "a")
M_total_a = Port("M_total_a", (3,), "N.m", "resultant aerodynamic moment about the origin of a, in a", "a")
RESULTANT_LOADS = (F_total_a, M_total_a)

# ---- propulsion and atmosphere (flightdyn -> beam: thrust; flightdyn -> uvlm: rho) -----------
thrust = Port("thrust", (ENGINES,), "N", "thrust per engine, a follower force along the engine axis")
rho = Port("rho", (), "kg/m3", "air density at the altitude of the origin of a")

# every exchanged port but the per-surface controls (``control(name)``)
EXCHANGED = FRAME_MOTION + NODAL_STATE + NODAL_LOADS + RESULTANT_LOADS + (thrust, rho)

# ---- inputs from outside sharpfmu (a controller, a gust model: connected explicitly) ---------
# No unit of ours outputs them; at their start 0 the case's commands and free stream are unchanged.
delta_input = Port("delta_input", (CONTROLS,), "rad", "deflection per control surface added to its trim + "
                   "schedule command (a controller's), positive trailing edge down")
thrust_input = Port("thrust_input", (ENGINES,), "N", "thrust per engine added to its trim + schedule command")
v_gust_G = Port("v_gust_G", (3,), "m/s", "gust velocity in G, uniform over the lattice and the wake: added to "
                "the free stream and to the prescribed gust field", "G")
EXTERNAL = (delta_input, thrust_input, v_gust_G)

# ---- start parameters the master sets (a trimmed start, Sec. V.D) ----------------------------
R_a_0 = Port("R_a_0", (NODES, 3), "m", "initial nodal position in a (free flight)", "a")
Psi_0 = Port("Psi_0", (NODES, 3), "rad", "initial nodal CRV from the reference triad (free flight)", "a")
quat_0 = Port("quat_0", (4,), "1", "initial orientation of frame a in G, scalar-first quaternion a -> G", "G",
              (1.0, 0.0, 0.0, 0.0))
attitude_0 = Port("attitude_0", (3,), "rad", "initial Euler angles 3-2-1 (roll, pitch, yaw) of a in G (rigid)", "G")
delta_trim = Port("delta_trim", (CONTROLS,), "rad", "trim deflection per control surface")
thrust_trim = Port("thrust_trim", (ENGINES,), "N", "trim thrust per engine")
alpha = Port("alpha", (), "rad", "angle of attack of the free stream in G")
steady_start = Port("steady_start", (), "1", "start from the steady solution for the initial inputs "
                    "(else from rest, no wake)", type=bool)
steady_given = Port("steady_given", (), "1", "the steady start is the state Gamma_b_0, X_w_0 (a trim's) "
                    "instead of a steady solution at initialisation", type=bool)
Gamma_b_0 = Port("Gamma_b_0", (PANELS,), "m2/s", "bound ring circulation of the given steady start "
                 "(surfaces concatenated, each chordwise row by row)")
X_w_0 = Port("X_w_0", (WAKE_CORNERS, 3), "m", "wake corners of the given steady start in G (per surface "
             "wake_rows + 1 lines of N + 1 corners, surfaces concatenated)", "G")
START = (R_a_0, Psi_0, quat_0, attitude_0, delta_trim, thrust_trim, alpha, steady_start, steady_given, Gamma_b_0,
         X_w_0)
