"""LU factorisation of the beam's iteration matrix on its fixed pattern: a band plus a dense border.

The pattern of the Newton iteration matrix ``M + gamma dt C + beta dt^2 K`` (Eq. 32) is the
model's: the element and node blocks never change place. So is a band-reducing ordering of it,
computed once: the nodal DOFs in reverse Cuthill-McKee order (a beam assembly of few branches is
then banded, a few nodes wide) and the rigid-body DOFs ``v_a``, ``omega_a`` of a free-flying
structure last, a dense border (they couple with every node). Each Jacobian is summed straight
into the LAPACK band storage of the nodal block and the border arrays; the nodal block is
factorised by ``gbtrf`` (partial pivoting within the band), the border by its Schur complement.
For the HALE (318 nodal DOFs, bandwidth 17 in that order) this is several times faster than a
sparse LU that finds its ordering and supernodes at every factorisation.
"""
import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
from scipy.linalg.lapack import dgbtrf, dgbtrs
from scipy.sparse.csgraph import reverse_cuthill_mckee


class BorderedBand:
    """Band + border layout of an ``n x n`` pattern whose last ``n_border`` DOFs are the border.

    ``rows``, ``cols`` (k,): the positions of the summed entries (repeats add up), structurally
    symmetric. ``index`` (k,) places each entry in the flat buffer of ``factorise``.
    """

    def __init__(self, rows, cols, n, n_border):
        nb = n - n_border
        inner = (rows < nb) & (cols < nb)
        pattern = sp.csr_matrix((np.ones(int(inner.sum())), (rows[inner], cols[inner])), shape=(nb, nb))
        self.perm = np.r_[reverse_cuthill_mckee(pattern, symmetric_mode=True), np.arange(nb, n)]
        position = np.empty(n, np.int64)
        position[self.perm] = np.arange(n)
        i, j = position[rows], position[cols]
        self.n, self.nb, self.n_border = n, nb, n_border
        self.kl = int(np.abs(i - j)[inner].max()) if inner.any() else 0
        k = self.kl
        band = (3 * k + 1) * nb                                # LAPACK gbtrf storage, kl = ku = k
        sizes = np.cumsum([band, nb * n_border, n_border * nb, n_border * n_border])
        blocks = [(2 * k + i - j) * nb + j,                                      # ab[2k + i - j, j]
                  sizes[0] + i * n_border + (j - nb),                            # A12 (nb, n_border)
                  sizes[1] + (i - nb) * nb + j,                                  # A21 (n_border, nb)
                  sizes[2] + (i - nb) * n_border + (j - nb)]                     # A22
        which = np.where(inner, 0, np.where(i < nb, 1, np.where(j < nb, 2, 3)))
        self.index = np.choose(which, blocks)
        self._sizes = sizes

    def factorise(self, values):
        """BandedLU of the matrix with entries ``values`` (k,) at (rows, cols)."""
        buf = np.bincount(self.index, weights=values, minlength=int(self._sizes[-1]))
        nb, m, k = self.nb, self.n_border, self.kl
        ab = buf[:self._sizes[0]].reshape(3 * k + 1, nb)
        lu, piv, info = dgbtrf(ab, k, k, overwrite_ab=True)
        if info > 0:
            raise RuntimeError(f"iteration matrix is singular (zero pivot at DOF {int(self.perm[info - 1])})")
        A12 = buf[self._sizes[0]:self._sizes[1]].reshape(nb, m)
        A21 = buf[self._sizes[1]:self._sizes[2]].reshape(m, nb)
        A22 = buf[self._sizes[2]:].reshape(m, m)
        Y = dgbtrs(lu, k, k, A12, piv)[0] if m else A12
        schur = sla.lu_factor(A22 - A21 @ Y, check_finite=False) if m else None
        return BandedLU(self, lu, piv, A21, Y, schur)


class BandedLU:
    """A factorised BorderedBand matrix; ``solve(b)`` as scipy's SuperLU.solve."""

    def __init__(self, layout, lu, piv, A21, Y, schur):
        self.layout, self.lu, self.piv, self.A21, self.Y, self.schur = layout, lu, piv, A21, Y, schur

    def solve(self, b):
        """x with ``A x = b`` (b: (n,))."""
        L = self.layout
        bp = b[L.perm]
        y = dgbtrs(self.lu, L.kl, L.kl, bp[:L.nb], self.piv)[0]
        x = np.empty(L.n)
        if self.schur is None:
            x[L.perm] = y
            return x
        x2 = sla.lu_solve(self.schur, bp[L.nb:] - self.A21 @ y, check_finite=False)
        x[L.perm] = np.concatenate([y - self.Y @ x2, x2])
        return x
