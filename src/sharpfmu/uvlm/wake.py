"""Wake of one surface: preallocated ring grid, shedding (Kutta) and convection (Eqs. 4-6).

The wake holds at most ``rows`` rings per spanwise strip. Corner line 0 sits on the
ring trailing edge of the surface; shedding moves every line one place downstream
(convected by V dt, Eq. 4), copies the trailing-edge bound circulation into row 0
(Eq. 6, Kelvin) and drops the oldest row when the wake is full (truncation). Memory
is (rows + 1) (N + 1) corners per surface whatever the number of steps.
"""
from dataclasses import dataclass

import numpy as np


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

    @property
    def active_corners(self):
        return self.X_G[:self.n_rows + 1]

    @property
    def active_Gamma(self):
        return self.Gamma_w[:self.n_rows]

    def shed(self, displacement, trailing_edge_G, Gamma_te):
        """One step: lines move by displacement (n_rows+1, N+1, 3), new line 0, new row 0 = Gamma_te."""
        rows = self.Gamma_w.shape[0]
        k = min(self.n_rows + 1, rows)
        self.X_G[1:k + 1] = self.X_G[:k] + displacement[:k]
        self.X_G[0] = trailing_edge_G
        self.Gamma_w[1:k] = self.Gamma_w[:k - 1]
        self.Gamma_w[0] = Gamma_te
        self.n_rows = k
