"""Wake of one surface: preallocated ring grid, shedding (Kutta) and convection (Eqs. 4-6).

The wake holds at most ``rows`` rings per spanwise strip. Corner line 0 sits on the
ring trailing edge of the surface; shedding moves every line one place downstream
(convected by V dt, Eq. 4), copies the trailing-edge bound circulation into row 0
(Eq. 6, Kelvin) and drops the oldest row when the wake is full (truncation). Memory
is (rows + 1) (N + 1) corners per surface whatever the number of steps.

A wake whose strips each carry one circulation along straight sides (the steady wake, and the
wake of a steady flight) induces as one ring per strip: the lines between its rows carry no
circulation and the pieces of a straight side add up to one segment (the Biot-Savart law of a
straight segment is additive along its line; the core of kernels.py, measured from each piece,
differs from the whole side's only near the pieces' ends, by (r_c / D)^4 / 2 at most). ``inducing``
gives that grid; the corners kept are unchanged.
"""
from dataclasses import dataclass

import numpy as np

STRAIGHT = 1e-13  # a side is straight when no corner lies farther than this x its length from it


@dataclass
class Wake:
    """X_G (rows+1, N+1, 3) m corners in G; Gamma_w (rows, N) m^2/s; n_rows active rows."""
    X_G: np.ndarray
    Gamma_w: np.ndarray
    n_rows: int = 0

    @classmethod
    def empty(cls, rows, trailing_edge_G):
        X = np.zeros((rows + 1,) + trailing_edge_G.shape)
        X[0] = trailing_edge_G
        return cls(X_G=X, Gamma_w=np.zeros((rows, trailing_edge_G.shape[0] - 1)))

    def copy(self):
        """An independent copy (the arrays copied)."""
        return Wake(X_G=self.X_G.copy(), Gamma_w=self.Gamma_w.copy(), n_rows=self.n_rows)

    @property
    def active_corners(self):
        return self.X_G[:self.n_rows + 1]

    @property
    def active_Gamma(self):
        return self.Gamma_w[:self.n_rows]

    def straight_strips(self):
        """The active corners, or only their first and last lines when the side lines of every strip are
        straight (then one ring per strip spans the wake)."""
        X = self.active_corners
        if X.shape[0] < 3:
            return X
        side = X[-1] - X[0]
        off_line = np.linalg.norm(np.cross(X[1:-1] - X[0], side), axis=-1)
        return X[[0, -1]] if np.all(off_line <= STRAIGHT * np.sum(side * side, axis=-1)) else X

    @property
    def inducing(self):
        """(corners, Gamma) of rings that induce as the active wake: one ring per strip when every strip
        has one circulation and straight sides (``straight_strips``), else the active rings."""
        G = self.active_Gamma
        if G.shape[0] < 2 or np.any(G != G[0]):
            return self.active_corners, G
        X = self.straight_strips()
        return X, G[:X.shape[0] - 1]

    def shed(self, displacement, trailing_edge_G, Gamma_te):
        """One step: lines move by displacement (n_rows+1, N+1, 3), new line 0, new row 0 = Gamma_te."""
        rows = self.Gamma_w.shape[0]
        k = min(self.n_rows + 1, rows)
        self.X_G[1:k + 1] = self.X_G[:k] + displacement[:k]
        self.X_G[0] = trailing_edge_G
        self.Gamma_w[1:k] = self.Gamma_w[:k - 1]
        self.Gamma_w[0] = Gamma_te
        self.n_rows = k
