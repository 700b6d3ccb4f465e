"""Observational noise in a scalar series: its level from the data, and nonlinear noise reduction.

* :func:`noise_level`: the standard deviation of additive white observational noise, estimated
  from the data alone. Every sample ``x_n`` is predicted from its neighbours in time,
  ``z_n = (x_{n-2}, x_{n-1}, x_{n+1}, x_{n+2})``, by a local linear model fitted to the ``K``
  nearest neighbours of ``z_n`` in that 4-D space (leave-one-out: the point and its temporal
  neighbours are excluded). For a deterministic series, noise-free, the residual is of second
  order in the neighbours' distance; with noise of level sigma on every sample it is
  ``e_n = eta_n - g . eta(z_n) + ...`` (``g``: the local model's gradient), whose variance is
  ``sigma^2 (1 + |g|^2)`` plus the fit's own error, ``sigma^2 (p + 1) / K``. The estimate is the
  robust scale (median |e| / 0.6745) of ``e_n / sqrt((1 + |g|^2)(1 + (p + 1)/K))``. The idea of
  reading the noise level off a local prediction error is Schreiber & Kantz's (Kantz & Schreiber,
  *Nonlinear Time Series Analysis*, 2nd ed., 2004, ch. 6 and 10); the gradient normalisation is
  ours. Measured on the accuracy benchmark's maps (N = 500, 5 records): 0.0 / 0.97 / 4.8 % of the
  standard deviation for 0 / 1 / 5 % noise on the logistic map, 0.01 / 1.0 / 4.9 % on Hénon's.
* :func:`simple_noise_reduction`: Schreiber's (1993) "extremely simple nonlinear noise reduction"
  (Phys. Rev. E 47, 2401): in delay vectors of ``k`` past and ``k`` future samples around
  ``x_n`` (delay ``tau``), replace ``x_n`` by the mean of the middle coordinate over all vectors
  within ``eps`` of its own in the maximum norm (itself included). A locally constant
  projection onto the attractor; ``eps`` a few times the noise level.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from ._util import AnalysisInputError, as_array
from .embedding import delay_embed

#: the local linear model's neighbours per fitted coefficient (K = this * (p + 1), p = 2k inputs)
NEIGHBOURS_PER_COEFFICIENT = 3


def _window(x: np.ndarray, k: int, tau: int) -> np.ndarray:
    """Delay vectors (x_{n-k tau} .. x_{n+k tau}) of the series; the middle column is x_n."""
    return delay_embed(x, 2 * k + 1, tau)


def noise_level(x, *, k: int = 2, tau: int = 1, theiler: int = 1, block: int = 4096) -> float:
    """Standard deviation of additive white observational noise in ``x`` (its units), from the
    error of a local linear interpolation of every sample from its ``k`` neighbours in time on
    either side (see the module docstring). About 0 on noise-free deterministic data."""
    x = as_array(x)
    if x.ndim != 1:
        raise AnalysisInputError(f"noise_level needs a 1-D series, got shape {x.shape}")
    w = _window(x, k, tau)
    mid = w[:, k]
    z = np.delete(w, k, axis=1)
    n, p = z.shape
    kn = NEIGHBOURS_PER_COEFFICIENT * (p + 1)
    q = kn + 2 * theiler + 1
    if n < q + 1:
        raise AnalysisInputError(f"series of {x.size} points is too short to estimate its noise level "
                                 f"(needs more than {q + 2 * k * tau + 1})")
    tree = cKDTree(z)
    scaled = np.empty(n)
    for s in range(0, n, block):
        rows = np.arange(s, min(n, s + block))
        _, idx = tree.query(z[rows], k=q)
        ok = np.abs(idx - rows[:, None]) > theiler
        # the first kn admissible neighbours of every row (each row has at least kn of them)
        order = np.argsort(~ok, axis=1, kind="stable")[:, :kn]
        nb = np.take_along_axis(idx, order, axis=1)                      # (b, kn)
        a = np.concatenate([np.ones((rows.size, kn, 1)), z[nb] - z[rows, None, :]], axis=2)
        coef = np.einsum("bik,bk->bi", np.linalg.pinv(a), mid[nb])        # least squares, min-norm
        g2 = np.einsum("bi,bi->b", coef[:, 1:], coef[:, 1:])
        scaled[rows] = (mid[rows] - coef[:, 0]) / np.sqrt((1.0 + g2) * (1.0 + (p + 1) / kn))
    return float(np.median(np.abs(scaled)) / 0.6744897501960817)


def simple_noise_reduction(x, eps: float, *, k: int = 1, tau: int = 1, passes: int = 1) -> np.ndarray:
    """Schreiber's (1993) simple nonlinear noise reduction of a scalar series: ``passes`` times,
    every sample with ``k`` samples (delay ``tau``) on either side is replaced by the mean
    middle coordinate of the delay vectors within ``eps`` (maximum norm) of its own. The first
    and last ``k tau`` samples are kept as they are."""
    x = np.array(x, dtype=float)
    if x.ndim != 1:
        raise AnalysisInputError(f"simple_noise_reduction needs a 1-D series, got shape {x.shape}")
    if not eps > 0:
        return x
    for _ in range(int(passes)):
        w = _window(x, k, tau)
        tree = cKDTree(w)
        mid = w[:, k]
        new = np.empty(mid.size)
        for i, nb in enumerate(tree.query_ball_point(w, eps, p=np.inf)):
            new[i] = mid[nb].mean()
        x[k * tau:k * tau + new.size] = new
    return x
