"""Machine-independent linear algebra of the generator: every number a drop holds is computed
here, in mpmath at PREC_BITS bits, and rounded once to a double.

Why not numpy: numpy's matmul, QR, solve and SVD go through the BLAS/LAPACK kernel OpenBLAS
picks for the CPU (AVX-512, AVX2 with FMA, SSE...), and each kernel orders and fuses its
operations differently, so the last bits of the results, and with them the generated C,
differed between machines. mpmath computes with integers only: the same bits on every CPU,
thread count and BLAS. At 200 bits the results carry >= 130 correct bits even for the
report's cost (cond(W^T W) ~ 1e18 costs ~60), so rounding them once gives the correctly
rounded double of the exact value except within ~2^-130 of a tie. The inputs are CasADi's
evaluations of the model (scalar IEEE arithmetic in a fixed order, so already the same
everywhere); CasADi stays the model's single source of truth.

Small matrices only (the axis QP: 4N x N, N <= MAX_HORIZON), so pure Python is fast enough:
N = 40 costs about a second.
"""
from __future__ import annotations

from fractions import Fraction

import mpmath
import numpy as np
from mpmath.libmp import round_nearest, to_float

#: working precision (bits) of every computation here
PREC_BITS = 200


def precision():
    """Context for mpmath arithmetic done outside this module (mpf operators use the
    global precision)."""
    return mpmath.workprec(PREC_BITS)


_ctx = precision


def to_mp(a) -> mpmath.matrix:
    """A float array as an mpmath matrix, exactly (every double is an mpf)."""
    arr = np.asarray(a, dtype=float)
    if arr.ndim == 1:
        arr = arr[:, None]
    with _ctx():
        return mpmath.matrix([[mpmath.mpf(float(v)) for v in row] for row in arr])


def to_float_array(m: mpmath.matrix, shape: tuple[int, ...] | None = None) -> np.ndarray:
    """Round every entry once to the nearest double."""
    out = np.array([[to_float(m[i, j]._mpf_, rnd=round_nearest) for j in range(m.cols)]
                    for i in range(m.rows)], dtype=float)
    return out.reshape(shape) if shape is not None else out


def thin_qr(W) -> tuple[mpmath.matrix, mpmath.matrix, mpmath.matrix]:
    """W = Q R with R upper triangular of positive diagonal (the unique thin factor), and
    R^-1. R is the Cholesky factor of W^T W (at this precision its squared condition costs
    nothing), Q = W R^-1. Raises ValueError when W^T W is not positive definite."""
    with _ctx():
        Wm = to_mp(W)
        L = mpmath.cholesky(Wm.T * Wm)           # ValueError if not positive definite
        R = L.T
        n = R.rows
        R_inv = mpmath.zeros(n, n)
        for j in range(n):                       # back substitution, column by column
            for i in range(j, -1, -1):
                s = (1 if i == j else 0) - mpmath.fsum(R[i, k] * R_inv[k, j]
                                                       for k in range(i + 1, j + 1))
                R_inv[i, j] = s / R[i, i]
        return Wm * R_inv, R, R_inv


def matmul(a: mpmath.matrix, b: mpmath.matrix) -> mpmath.matrix:
    with _ctx():
        return a * b


def row_norms(m: mpmath.matrix) -> mpmath.matrix:
    """Euclidean norm of each row (a column vector)."""
    with _ctx():
        return mpmath.matrix([mpmath.sqrt(mpmath.fsum(m[i, j] ** 2 for j in range(m.cols)))
                              for i in range(m.rows)])


def scale_rows(m: mpmath.matrix, s: mpmath.matrix) -> mpmath.matrix:
    """diag(s) m."""
    with _ctx():
        out = m.copy()
        for i in range(m.rows):
            for j in range(m.cols):
                out[i, j] = m[i, j] * s[i]
        return out


def apply(m: mpmath.matrix, f) -> mpmath.matrix:
    """f applied to every entry."""
    with _ctx():
        out = m.copy()
        for i in range(m.rows):
            for j in range(m.cols):
                out[i, j] = f(m[i, j])
        return out


def singular_values(R: mpmath.matrix) -> list:
    """Singular values of a square R, largest first (square roots of the eigenvalues of
    R^T R)."""
    with _ctx():
        ev = mpmath.eigsy(R.T * R, eigvals_only=True)
        return sorted((mpmath.sqrt(max(e, 0)) for e in ev), reverse=True)


def condition(R: mpmath.matrix) -> float:
    """2-norm condition number of a square, invertible R, as a double."""
    sv = singular_values(R)
    with _ctx():
        return to_float((sv[0] / sv[-1])._mpf_, rnd=round_nearest)


def as_float(x) -> float:
    with _ctx():
        return to_float(mpmath.mpf(x)._mpf_, rnd=round_nearest)


def gram(g: np.ndarray) -> np.ndarray:
    """g g^T of a float table, exactly (rational arithmetic), each entry rounded once: the
    Gram matrix of the rows as the C stores them."""
    rows = [[Fraction(float(v)) for v in row] for row in np.asarray(g, dtype=float)]
    m = len(rows)
    out = np.empty((m, m))
    for i in range(m):
        for j in range(i, m):
            out[i, j] = out[j, i] = float(sum(a * b for a, b in zip(rows[i], rows[j])))
    return out
