"""ParaView series the master writes (sharpfmu.common.vtk): mode shapes over one period and the
beam of a coupled run in G (the uvlm FMU writes its lattice and wake itself)."""
import numpy as np

from sharpfmu.common.rotations import quat_to_rotation
from sharpfmu.common.vtk import Series

BEAM_DATA = {"beam": ("R_a", "Psi", "R_a_dot", "Psi_dot"), "uvlm": ("F_a", "M_a")}  # nodal point data


def add_beam(series, k, t, outputs, connectivity):
    """Frame ``k`` at time ``t`` [s] of the beam in G, X_G = p_G + C^{Ga}(quat) R_a (Eq. 29), elements
    ``connectivity``, from the units' ``outputs`` {unit: {name: array}} of a coupled system, with
    the nodal quantities of BEAM_DATA as point data."""
    beam = outputs["beam"]
    X_G = beam["p_G"] + beam["R_a"] @ quat_to_rotation(beam["quat"]).T
    data = {n: outputs[u][n] for u, names in BEAM_DATA.items() if u in outputs for n in names}
    series.add(k, t, X_G, lines=connectivity, point_data=data)


def write_mode_shape(system, vector, omega, reference, lines, path_stem, n_frames=16, amplitude=0.05):
    """ParaView series of the mode ``vector`` (a state vector of ``system``) of frequency ``omega``
    > 0 [rad/s] over one period about the BeamState ``reference``, beam ``lines`` (elements):
    node i at p_G + C^{Ga}_0 (R_a,i + Re(D_i e^{i omega t})), D = dR_a + theta_a x R_a + v_a / (i
    omega) (the elastic displacement, and in free flight the attitude and the displacement of
    frame a), scaled so that max |D| is ``amplitude`` times the span. Point data: the elastic
    dR_a, dPsi (in a) and the whole displacement dX_G."""
    if not omega > 0:
        raise ValueError(f"omega: a mode shape over one period needs a frequency > 0 rad/s, got {omega}")
    phi = np.asarray(vector)[:system.n_S]
    re, im = system.beam.increments(phi.real), system.beam.increments(phi.imag)
    dq = re[0] + 1j * im[0]
    R_a = reference.R_a
    D = dq[:, :3]
    if system.beam.system.free_flight:
        v_a, theta_a = re[2] + 1j * im[2], re[4] + 1j * im[4]
        D = D + np.cross(theta_a, R_a) + v_a / (1j * omega)
    scale = amplitude * np.ptp(R_a, axis=0).max() / max(np.abs(D).max(), 1e-300)
    C_Ga = quat_to_rotation(reference.frame.quat)
    series = Series(path_stem)
    for f, phase in enumerate(np.linspace(0, 2 * np.pi, n_frames, endpoint=False)):
        d, dX = (scale * (z * np.exp(1j * phase)).real for z in (dq, D))
        series.add(f, phase / omega, reference.p_G + (R_a + dX) @ C_Ga.T, lines=lines,
                   point_data={"dR_a": d[:, :3], "dPsi": d[:, 3:], "dX_G": dX @ C_Ga.T})
    return series.path
