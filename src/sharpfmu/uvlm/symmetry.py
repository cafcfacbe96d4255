"""Symmetry plane y = 0 for half models (UVLMParams.symmetry): mirror images of the lattice.

A vehicle symmetric about its x-z plane in symmetric flight (no sideslip, roll or yaw; symmetric
gusts and controls) has a symmetric flow: the half model carries the lattice of y >= 0 only, and
the other half is its mirror image, with the mirrored circulation. The image of a vortex segment
A -> B of circulation Gamma is the reflection R: y -> -y of its ends with the sense reversed,
R(B) -> R(A) with the same Gamma (a reflection turns the right-hand rule into the left-hand one).
Every Biot-Savart sum of the lattice on itself (A_b of Eq. 2, the wake's normal wash, the
free-wake velocities of Eq. 5, the local velocities of the Kutta-Joukowski loads) runs the
unchanged kernels over the half's segments followed by their images (``with_images``); the
unknowns and the wake are the half's. The plane is y = 0 of frame a and of G together: a
symmetric motion keeps frame a's x-z plane in G's (``Mirror.check_inputs``).

Loads: a chordwise bound segment on the plane (the root line) separates a ring from its own
image, of the same circulation: its net circulation, and force, are zero. The resultants and
coefficients are those of the whole vehicle (``Mirror.whole``: F + R F, M - R M, a moment being
a pseudovector); nodal and panel loads are the half's.
"""
import numpy as np

REFLECT = np.array([1.0, -1.0, 1.0])  # y -> -y
PLANE_TOLERANCE = 1e-9  # m, rad, m/s: how far a point or an input may lie off the symmetric state


def reflect(X):
    """Mirror image (..., 3) of points or vectors X (..., 3) in the plane y = 0."""
    return X * REFLECT


def with_images(A, B, values):
    """Segments A -> B (S, 3) carrying ``values`` (S,) (circulations, or the influence column of
    each segment) followed by their images R(B) -> R(A) carrying the same values."""
    return (np.concatenate([A, reflect(B)]), np.concatenate([B, reflect(A)]),
            np.concatenate([values, values]))


class NoMirror:
    """The full model: every hook leaves its arguments as they are."""
    sides = 1

    @staticmethod
    def with_images(A, B, values):
        return A, B, values

    @staticmethod
    def whole(F, M):
        return F, M

    @staticmethod
    def with_image_points(X):
        return X

    @staticmethod
    def check_inputs(inputs):
        pass

    @staticmethod
    def clear_plane_segments(ring_a, F_chord):
        pass


class Mirror(NoMirror):
    """The half model of a vehicle symmetric about y = 0 (module docstring)."""
    sides = 2
    with_images = staticmethod(with_images)

    @staticmethod
    def with_image_points(X):
        """Points X (n, 3) followed by their images (the whole vehicle's extent)."""
        return np.concatenate([X, reflect(X)])

    @staticmethod
    def whole(F, M):
        """Force and moment (3,) of the half plus its image: (2 F_x, 0, 2 F_z), (0, 2 M_y, 0)."""
        return F + reflect(F), M - reflect(M)

    @staticmethod
    def check_inputs(inputs):
        """ValueError naming the first input that breaks the symmetric motion of validated
        UVLMInputs (named with the FMU's 1-based indices): frame a off the plane (p_G[2]), turned
        out of it (quat[2], quat[4]), moving sideways, rolling or yawing (v_a[2], omega_a[1],
        omega_a[3]), a sideways uniform gust (v_gust_G[2]), or a beam node at y_a < 0 (R_a)."""
        for name, index in (("p_G", 1), ("quat", 1), ("quat", 3), ("v_a", 1), ("omega_a", 0),
                            ("omega_a", 2), ("v_gust_G", 1)):
            value = getattr(inputs, name)[index]
            if abs(value) > PLANE_TOLERANCE:
                raise ValueError(f"{name}[{index + 1}] = {value:.3e}: a half model (symmetry) needs the "
                                 f"symmetric motion, |{name}[{index + 1}]| <= {PLANE_TOLERANCE:g}")
        y = inputs.R_a[:, 1].min()
        if y < -PLANE_TOLERANCE:
            raise ValueError(f"R_a: a beam node at y_a = {y:.3e} m < 0: a half model (symmetry) lies in y_a >= 0")

    @staticmethod
    def clear_plane_segments(ring_a, F_chord):
        """Zero the forces F_chord (M, N+1, 3) of the chordwise segments on the plane (ring
        corners ring_a (M+1, N+1, 3) at y_a = 0): a ring and its image meet there."""
        on_plane = np.all(np.abs(ring_a[..., 1]) <= PLANE_TOLERANCE, axis=0)
        F_chord[:, on_plane] = 0.0


def mirror_of(params):
    """The hooks of UVLMParams ``params``: Mirror for a half model, NoMirror otherwise."""
    return Mirror() if params.symmetry else NoMirror()


def check_params(params):
    """ValueError naming what a half model (params.symmetry) cannot represent: a sideslip, a
    gust with a y component, turbulence (not symmetric), a moment point off the plane, the pressure load form (its side
    terms at the root line are not mirrored), a reference lattice with a point at y_a < 0,
    or a surface with a panel in the plane (its image would coincide with it)."""
    if params.beta != 0:
        raise ValueError(f"beta = {params.beta}: a half model (symmetry) needs beta = 0")
    if params.gust is not None and params.gust.direction_G[1] != 0:
        raise ValueError(f"gust direction_G = {tuple(params.gust.direction_G)}: a half model (symmetry) needs "
                         "a gust in the x-z plane")
    if params.turbulence is not None:
        raise ValueError("turbulence: a half model (symmetry) cannot carry a turbulence field (not symmetric)")
    if params.ref_point_a[1] != 0:
        raise ValueError(f"ref_point_a = {tuple(params.ref_point_a)}: a half model (symmetry) takes moments "
                         "about a point on the plane y_a = 0")
    if params.load_form != "kutta_joukowski":
        raise ValueError(f"load_form = {params.load_form!r}: a half model (symmetry) needs 'kutta_joukowski'")
    for s in params.surfaces:
        y = params.R0_a[s.node_indices][:, None, 1] + s.xi_a[..., 1]
        if y.min() < -PLANE_TOLERANCE:
            raise ValueError(f"surface {s.name!r} reaches y_a = {y.min():.6g} m < 0: a half model (symmetry) "
                             "lies in y_a >= 0 (the plane y = 0 mirrors it)")
        on_plane = np.all(np.abs(y) <= PLANE_TOLERANCE, axis=1)  # per spanwise line
        if np.any(on_plane[1:] & on_plane[:-1]):
            raise ValueError(f"surface {s.name!r} has panels in the symmetry plane y_a = 0 (a fin on the plane "
                             "coincides with its image): leave it out of the half model")
