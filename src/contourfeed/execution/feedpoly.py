"""A piecewise-polynomial squared feed: the common currency of fit, execute, NC output and verify.

On part ``i`` (``breaks[i] <= s <= breaks[i+1]``, length ``L_i``) the squared feed is

    P(s) = sum_k coefficients[i, k] * sigma**k,    sigma = (s - breaks[i]) / L_i in [0, 1],

in (m/s)^2, the feed is ``sdot = sqrt(max(P, 0))`` and the path acceleration is
``sddot = dP/ds / 2 = P'(sigma) / (2 L_i)``.

The squared feed (not the feed itself, as in the paper) is what is represented: at a stop the
feed grows like ``sqrt(s)``, which no polynomial follows, while ``sdot^2`` grows linearly in s
and is the time-optimal solver's own state. An interpolator integrating ``ds/dt = sqrt(P)``
leaves a stop because ``sddot = P'/2 > 0`` there.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from contourfeed.errors import FeedProfileError
from contourfeed.execution.feedpoly_kernel import duration_integrand, duration_integrand_many, horner_points, stalls, stalls_many

# Gauss-Legendre rule on [0, 1] for the part times (see part_durations).
_GL_NODES, _GL_WEIGHTS = np.polynomial.legendre.leggauss(64)
_GL_NODES = 0.5 * (_GL_NODES + 1.0)
_GL_WEIGHTS = 0.5 * _GL_WEIGHTS


def polyval_sigma(coefficients: NDArray[np.float64], sigma: NDArray[np.float64]) -> NDArray[np.float64]:
    """Evaluate ``sum_k c[..., k] sigma^k`` by Horner's rule.

    Parameters
    ----------
    coefficients : (..., D+1) array
        Ascending coefficients, broadcast against ``sigma``.
    sigma : (...) array
        Normalised parameter.
    """
    if (type(sigma) is np.ndarray and sigma.ndim == 1 and sigma.dtype == np.float64
            and type(coefficients) is np.ndarray and coefficients.ndim == 1 and coefficients.dtype == np.float64):
        # one polynomial at many points (the fit's case, thousands of calls): compiled, the same
        # operations
        return horner_points(coefficients, sigma)
    shape = np.broadcast_shapes(coefficients.shape[:-1], np.shape(sigma))
    top = coefficients.shape[-1] - 1
    # the same operations as ``out = 0; out = out * sigma + c_k`` (0 * sigma + c_D = c_D),
    # in place: no temporary per coefficient
    if not shape:  # one value: Python floats, the same IEEE operations
        c = coefficients.tolist() if isinstance(coefficients, np.ndarray) else list(coefficients)
        x = float(sigma)
        value = float(c[top])
        for k in range(top - 1, -1, -1):
            value = value * x + c[k]
        return np.float64(value)
    out = np.array(np.broadcast_to(coefficients[..., top], shape), dtype=float)
    for k in range(top - 1, -1, -1):
        out *= sigma
        out += coefficients[..., k]
    return out


def _horner_scalar(c: tuple[float, ...] | list[float], x: float) -> float:
    """Horner's rule on Python floats: the same IEEE operations as :func:`polyval_sigma`."""
    out = c[-1]
    for k in range(len(c) - 2, -1, -1):
        out = out * x + c[k]
    return out


# The quadrature of part_durations and the stall scan of stalls, computed once.
_DUR_TAU = _GL_NODES
_DUR_SIGMA = np.concatenate([0.5 * _DUR_TAU**2, 1.0 - 0.5 * _DUR_TAU**2])  # (128,)
_DUR_WEIGHTS = np.concatenate([_GL_WEIGHTS, _GL_WEIGHTS]) * np.concatenate([_DUR_TAU, _DUR_TAU])
_STALL_SIGMA = np.linspace(0.0, 1.0, 257)[1:-1]  # (255,)


def part_duration(coefficients: NDArray[np.float64], length: float) -> float:
    """``PiecewiseFeed([0, length], coefficients[None]).part_durations()[0]`` for one part, to
    the last bit, without building the feed (the fit asks for it once per part; the stall scan
    and the quadrature's terms are :mod:`contourfeed.execution.feedpoly_kernel`)."""
    c = np.ascontiguousarray(coefficients, dtype=float)
    if not c[2:].any():
        p0, p1 = c[0], c[:2].sum()
        if p0 >= 0 and p1 >= 0 and p0 + p1 > 0:
            return float(2.0 * length / (np.sqrt(max(p0, 0)) + np.sqrt(max(p1, 0))))
        return float("inf")
    if stalls(c, _STALL_SIGMA):
        return float("inf")
    integrand = np.empty(_DUR_SIGMA.size)
    duration_integrand(c, _DUR_SIGMA, _DUR_WEIGHTS, integrand)
    return float(length * integrand.sum())


def polyder_sigma(coefficients: NDArray[np.float64]) -> NDArray[np.float64]:
    """Ascending coefficients of dP/dsigma, shape (..., D) (a constant has derivative 0)."""
    degree = coefficients.shape[-1] - 1
    if degree == 0:
        return np.zeros_like(coefficients)
    return coefficients[..., 1:] * np.arange(1, degree + 1, dtype=float)


def restrict(coefficients: ArrayLike, sigma_a: float, sigma_b: float) -> NDArray[np.float64]:
    """Coefficients of ``Q(tau) = P(sigma_a + (sigma_b - sigma_a) tau)`` (exact composition).

    Used when a part is written as several NC blocks (chords of a blend, a split block): each
    block gets the polynomial over its own normalised parameter.

    Parameters
    ----------
    coefficients : (D+1,) array
        Ascending coefficients of P in sigma.
    sigma_a, sigma_b : float
        The sub-interval of [0, 1] (``sigma_b > sigma_a``).
    """
    work = np.asarray(coefficients, dtype=float).tolist()
    d = sigma_b - sigma_a
    x = float(sigma_a)
    # Taylor shift to sigma_a, then scale: Q_k = d^k * P^(k)(sigma_a) / k! (on Python floats:
    # the operations of polyval_sigma and polyder_sigma, one value at a time)
    out = []
    factorial = 1.0
    for k in range(len(work)):
        out.append(_horner_scalar(work, x) / factorial * d**k)
        work = [work[j + 1] * float(j + 1) for j in range(len(work) - 1)] if len(work) > 1 else [0.0]
        factorial *= k + 1
    return np.array(out, dtype=float)


def restrict_rows(coefficients: ArrayLike, sigma_a: ArrayLike, sigma_b: ArrayLike) -> NDArray[np.float64]:
    """:func:`restrict` of many polynomials to a sub-interval each at once, (M, D+1): row i is
    ``restrict(coefficients[i], sigma_a[i], sigma_b[i])`` to the last bit (the same IEEE
    operations, elementwise; the writer's chords of all smoothing blocks).

    Parameters
    ----------
    coefficients : ndarray (M, D+1)
        One polynomial per row, lowest order first.
    sigma_a, sigma_b : ndarray (M,)
        Ends of each row's sub-interval in that polynomial's parameter.
    """
    work = np.array(coefficients, dtype=float, ndmin=2)
    a = np.asarray(sigma_a, dtype=float).reshape(-1)
    d_list = (np.asarray(sigma_b, dtype=float).reshape(-1) - a).tolist()
    degree = work.shape[1] - 1
    out = np.empty((a.size, degree + 1))
    factorial = 1.0
    for k in range(degree + 1):
        value = work[:, -1].copy()
        for j in range(work.shape[1] - 2, -1, -1):
            value = value * a + work[:, j]
        # d**k with C's pow as Python computes it (numpy squares for k = 2: another rounding)
        out[:, k] = value / factorial * np.array([x**k for x in d_list])
        work = work[:, 1:] * np.arange(1.0, work.shape[1]) if work.shape[1] > 1 else np.zeros((a.size, 1))
        factorial *= k + 1
    return out


@dataclass(frozen=True)
class PiecewiseFeed:
    """A squared feed made of polynomial parts in the normalised parameter of each part.

    Parameters
    ----------
    breaks : (K+1,) array
        Part boundaries in m, strictly increasing.
    coefficients : (K, D+1) array
        Ascending coefficients of P over sigma for each part, P in (m/s)^2.
    """

    breaks: NDArray[np.float64]
    coefficients: NDArray[np.float64]

    def __post_init__(self) -> None:
        breaks = np.array(self.breaks, dtype=float)
        coefficients = np.array(self.coefficients, dtype=float)
        if breaks.ndim != 1 or breaks.size < 2:
            raise FeedProfileError(f"breaks must be a 1-D array of at least 2 values, got shape {breaks.shape}")
        if coefficients.ndim != 2 or coefficients.shape[0] != breaks.size - 1:
            raise FeedProfileError(
                f"coefficients must have shape ({breaks.size - 1}, D+1) for {breaks.size} breaks, "
                f"got {coefficients.shape}"
            )
        if not (np.all(np.isfinite(breaks)) and np.all(np.isfinite(coefficients))):
            raise FeedProfileError("breaks and coefficients must be finite")
        bad = np.flatnonzero(np.diff(breaks) <= 0.0)
        if bad.size:
            raise FeedProfileError(
                f"breaks must increase strictly: part {bad[0]} spans [{float(breaks[bad[0]])!r}, {float(breaks[bad[0] + 1])!r}] m"
            )
        breaks.flags.writeable = False
        coefficients.flags.writeable = False
        object.__setattr__(self, "breaks", breaks)
        object.__setattr__(self, "coefficients", coefficients)

    @property
    def n_parts(self) -> int:
        """Number of parts K."""
        return self.coefficients.shape[0]

    @property
    def lengths(self) -> NDArray[np.float64]:
        """Part lengths in m, shape (K,)."""
        return np.diff(self.breaks)

    def part_index(self, s: ArrayLike) -> NDArray[np.intp]:
        """Index of the part holding each s (a break belongs to the part that starts there; the
        end of the path to the last part). Values outside the path are clipped to the end parts."""
        idx = np.searchsorted(self.breaks, np.asarray(s, dtype=float), side="right") - 1
        return np.clip(idx, 0, self.n_parts - 1)

    def evaluate(self, s: ArrayLike, part: ArrayLike | None = None) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """The squared feed and its derivative with respect to s.

        Parameters
        ----------
        s : (M,) array
            Path parameter in m.
        part : (M,) int array, optional
            Part to evaluate each sample with (so a break can be evaluated one-sided with either
            neighbour); default :meth:`part_index`.

        Returns
        -------
        value : (M,) array
            P in (m/s)^2.
        derivative : (M,) array
            dP/ds in m/s^2 (twice the path acceleration).
        """
        s = np.asarray(s, dtype=float)
        idx = self.part_index(s) if part is None else np.asarray(part, dtype=np.intp)
        lengths = self.lengths[idx]
        sigma = (s - self.breaks[idx]) / lengths
        c = self.coefficients[idx]
        value = polyval_sigma(c, sigma)
        derivative = polyval_sigma(polyder_sigma(c), sigma) / lengths
        return value, derivative

    def feed(self, s: ArrayLike) -> NDArray[np.float64]:
        """The feed sqrt(max(P, 0)) in m/s at s (M,)."""
        value, _ = self.evaluate(s)
        return np.sqrt(np.maximum(value, 0.0))

    def part_durations(self) -> NDArray[np.float64]:
        """Time to traverse each part, integral of ds / sqrt(P), in s, shape (K,).

        The integrand is singular like 1/sqrt(sigma) at a stop (P = 0 at an end with P' != 0);
        each half of the part is integrated with the substitution sigma = tau^2 / 2 (and
        sigma = 1 - tau^2 / 2), which makes it smooth, then by a 64-point Gauss-Legendre rule.
        A part whose P is not positive inside has infinite duration (the interpolator stalls).
        """
        # sigma (128,) and the weights times d sigma / d tau: _DUR_SIGMA, _DUR_WEIGHTS; the
        # terms compiled (feedpoly_kernel), their sum numpy's (pairwise, row by row)
        coefficients = np.ascontiguousarray(self.coefficients, dtype=float)
        sums = np.empty(coefficients.shape[0])
        for rows in _row_blocks(sums.size):  # bounded temporaries on long programs (row by row)
            integrand = np.empty((rows.stop - rows.start, _DUR_SIGMA.size))
            duration_integrand_many(coefficients[rows], _DUR_SIGMA, _DUR_WEIGHTS, integrand)
            sums[rows] = integrand.sum(axis=1)
        # A sample exactly at a stop (tau -> 0 has weight*jac -> 0) cannot occur: GL nodes are interior.
        durations = self.lengths * sums
        durations[self.stalls()] = np.inf
        linear = np.all(self.coefficients[:, 2:] == 0.0, axis=1)
        if np.any(linear):
            # exact: 2 L / (sqrt(P(0)) + sqrt(P(1)))
            p0 = self.coefficients[linear, 0]
            p1 = self.coefficients[linear, :2].sum(axis=1)
            with np.errstate(divide="ignore"):
                exact = np.where(
                    (p0 >= 0) & (p1 >= 0) & (p0 + p1 > 0),
                    2.0 * self.lengths[linear] / (np.sqrt(np.maximum(p0, 0)) + np.sqrt(np.maximum(p1, 0))),
                    np.inf,
                )
            durations[linear] = exact
        return durations

    def stalls(self) -> NDArray[np.bool_]:
        """Parts (K,) on which an interpolator would never arrive: P not positive inside (below
        1e-12 of its largest value: a root or a touch), or a stop at the start that does not
        accelerate (P(0) = 0, P'(0) <= 0) or at the end that is approached with P'(1) >= 0."""
        out = np.empty(self.coefficients.shape[0], dtype=bool)
        stalls_many(np.ascontiguousarray(self.coefficients, dtype=float), _STALL_SIGMA, out)
        return out

    def duration(self) -> float:
        """Total traversal time in s (inf when the feed stalls inside a part)."""
        return float(self.part_durations().sum())


#: Parts per block of the row-wise computations of :class:`PiecewiseFeed` (temporaries of
#: about 255 x 8 bytes per part).
ROW_BLOCK = 8192


def _row_blocks(count: int) -> list[slice]:
    return [slice(k, min(k + ROW_BLOCK, count)) for k in range(0, count, ROW_BLOCK)] or [slice(0, 0)]
