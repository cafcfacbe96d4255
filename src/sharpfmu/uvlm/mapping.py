"""Lattice loads to beam nodal forces and moments (Eqs. 35-36, Fig. 4b).

A panel between spanwise lines j and j+1 (beam nodes n_j, n_j+1) has its force F at the
point x (middle of its leading ring segment). Half of F goes to each node together with
the moment (x - R_node) x F/2 about that node. A force on spanwise line j itself (the
Kutta-Joukowski force of a chordwise bound segment, loads.py) goes wholly to node n_j with
its moment. So the sum of nodal forces is the total force and the sum of nodal moments
plus R x F_node is the total moment about any point.
"""
import numba as nb
import numpy as np


@nb.njit(cache=True)
def _accumulate(nodes, x_a, F_a, weight, R_a, F_nodes_a, M_nodes_a):
    """F_nodes_a[nodes[p]] += weight F_a[p] and M_nodes_a[nodes[p]] += (x_a[p] - R_a[nodes[p]]) x weight F_a[p]."""
    for p in range(nodes.shape[0]):
        k = nodes[p]
        f0, f1, f2 = weight * F_a[p, 0], weight * F_a[p, 1], weight * F_a[p, 2]
        r0, r1, r2 = x_a[p, 0] - R_a[k, 0], x_a[p, 1] - R_a[k, 1], x_a[p, 2] - R_a[k, 2]
        F_nodes_a[k, 0] += f0
        F_nodes_a[k, 1] += f1
        F_nodes_a[k, 2] += f2
        M_nodes_a[k, 0] += r1 * f2 - r2 * f1
        M_nodes_a[k, 1] += r2 * f0 - r0 * f2
        M_nodes_a[k, 2] += r0 * f1 - r1 * f0


def _add(nodes, x_a, F_a, R_a, F_nodes_a, M_nodes_a, weight=1.0):
    """Accumulate forces weight F_a at points x_a (..., 3) onto ``nodes`` (...) with their moments."""
    points = (np.ascontiguousarray(v, dtype=float).reshape(-1, 3) for v in (x_a, F_a))
    _accumulate(np.ascontiguousarray(nodes, dtype=np.int64).ravel(), *points, float(weight), R_a, F_nodes_a, M_nodes_a)


def panel_loads_to_nodes(node_indices, x_a, F_a, R_a, F_nodes_a, M_nodes_a):
    """Accumulate one surface's panel forces onto nodal loads (in place).

    x_a, F_a : (M, N, 3) force points [m] and forces [N], a components
    node_indices : (N+1,) beam nodes of the spanwise lines; R_a (n_nodes, 3) node positions
    F_nodes_a, M_nodes_a : (n_nodes, 3) accumulators [N], [N m] (moments about each node)
    """
    for side in (0, 1):
        nodes = np.broadcast_to(node_indices[side:side + F_a.shape[1]], F_a.shape[:2])
        _add(nodes, x_a, F_a, R_a, F_nodes_a, M_nodes_a, 0.5)


def line_loads_to_nodes(node_indices, x_a, F_a, R_a, F_nodes_a, M_nodes_a):
    """Accumulate forces on the spanwise lattice lines onto nodal loads (in place).

    x_a, F_a : (M, N+1, 3) points [m] on line j and forces [N], a components; the rest as
    ``panel_loads_to_nodes``.
    """
    _add(np.broadcast_to(node_indices, F_a.shape[:2]), x_a, F_a, R_a, F_nodes_a, M_nodes_a)
