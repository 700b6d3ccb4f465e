"""Model-based largest Lyapunov exponent: Benettin et al. (1980) two-trajectory method.

A reference trajectory and a perturbed one (initial distance ``d0``) are advanced side by side
for ``renorm_interval``; the stretch of their distance is logged and the perturbation is scaled
back to ``d0`` along its current direction. The mean log stretch per unit time converges to the
largest exponent. Works with any object following :class:`DynamicalSystem` — the backends
implement it for the robot models.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import Protocol, runtime_checkable

import numpy as np

from ._util import AnalysisInputError, jsonable


@runtime_checkable
class DynamicalSystem(Protocol):
    """What :func:`benettin_lle` needs from a system.

    Optional methods, used when present:

    ``perturbation_basis(self) -> np.ndarray``
        columns span the admissible perturbations (constraint nullspace) in state space, at the
        current state;
    ``state_weights(self) -> np.ndarray``
        per-component weights for the distance norm (e.g. 1/omega for velocities).
    """

    def get_state(self) -> np.ndarray: ...            # flat copy of the full state

    def set_state(self, state: np.ndarray) -> None: ...

    def advance(self, duration: float) -> None: ...   # integrate forward by `duration` seconds


@dataclass(frozen=True)
class BenettinResult:
    """Largest Lyapunov exponent from two nearby trajectories.

    Attributes
    ----------
    exponent : float
        Mean log stretch per unit time [1/s].
    times, running : ndarray
        Time after the transient at the end of each interval, and the running estimate there.
    log_stretch : ndarray
        ln(d / d0) of each renormalisation interval.
    stderr : float
        Standard error of the exponent from batch means (10 batches), a rough uncertainty.
    """

    exponent: float
    times: np.ndarray = field(repr=False)
    running: np.ndarray = field(repr=False)
    log_stretch: np.ndarray = field(repr=False)
    stderr: float = float("nan")
    d0: float = 0.0
    renorm_interval: float = 0.0
    n_renorm: int = 0
    t_transient: float = 0.0
    t_align: float = 0.0
    seed: int | None = None
    used_basis: bool = False
    used_weights: bool = False

    def to_dict(self) -> dict:
        return jsonable(asdict(self))


def benettin_lle(system: DynamicalSystem, *, d0: float = 1e-8, renorm_interval: float = 0.1,
                 n_renorm: int | None = None, t_total: float | None = None, t_transient: float = 0.0,
                 t_align: float = 0.0,
                 seed: int | None = 0, rng: np.random.Generator | None = None,
                 project: bool = True) -> BenettinResult:
    """Largest Lyapunov exponent of ``system`` by renormalised two-trajectory divergence.

    Parameters
    ----------
    system : DynamicalSystem
        Advanced in place; on return it holds the reference trajectory's final state.
    d0 : float
        Perturbation size in the (weighted) state norm.
    renorm_interval : float
        Time between renormalisations [s] (1 for maps iterated once per unit time).
    n_renorm, t_total : int or float
        Number of intervals, or the total time after the transient (one of them).
    t_transient : float
        Time advanced first and discarded, so the reference starts on the attractor.
    t_align : float
        Time, after the transient, whose intervals are left out of the exponent (they still count
        in ``running``): a random initial perturbation first has to align with the least stable
        direction, and its early stretch (e.g. of stiff, strongly damped modes) is not the
        exponent. ``exponent`` is then the mean log stretch per unit time after ``t_align``.
    seed, rng :
        Source of the random initial perturbation direction.
    project : bool
        If the system offers ``perturbation_basis``, project every renormalised perturbation
        onto the admissible space at the current state (keeps it inside the constraints).
    """
    if not d0 > 0 or not renorm_interval > 0:
        raise AnalysisInputError("benettin_lle needs d0 > 0 and renorm_interval > 0")
    if n_renorm is None:
        if t_total is None:
            raise AnalysisInputError("benettin_lle needs n_renorm or t_total")
        n_renorm = int(round(t_total / renorm_interval))
    n_renorm = int(n_renorm)
    if n_renorm < 1:
        raise AnalysisInputError("benettin_lle needs at least one renormalisation interval")
    rng = rng if rng is not None else np.random.default_rng(seed)
    has_basis = callable(getattr(system, "perturbation_basis", None))
    has_weights = callable(getattr(system, "state_weights", None))

    if t_transient > 0:
        system.advance(t_transient)
    ref = np.array(system.get_state(), dtype=float)
    w = np.asarray(system.state_weights(), float) if has_weights else np.ones_like(ref)

    def norm(v):
        return float(np.linalg.norm(w * v))

    def admissible(v):
        if not (has_basis and project):
            return v
        basis = np.asarray(system.perturbation_basis(), float)
        # least-squares projection in the weighted norm onto span(basis)
        wb = w[:, None] * basis
        coef, *_ = np.linalg.lstsq(wb, w * v, rcond=None)
        return basis @ coef

    if has_basis:
        basis = np.asarray(system.perturbation_basis(), float)
        delta = basis @ rng.standard_normal(basis.shape[1])
    else:
        delta = rng.standard_normal(ref.size)
    delta = admissible(delta)
    if norm(delta) == 0:
        raise AnalysisInputError("the admissible perturbation space is empty")
    delta *= d0 / norm(delta)

    logs = np.empty(n_renorm)
    for k in range(n_renorm):
        system.set_state(ref + delta)
        system.advance(renorm_interval)
        pert = np.array(system.get_state(), dtype=float)
        system.set_state(ref)
        system.advance(renorm_interval)
        ref = np.array(system.get_state(), dtype=float)
        diff = pert - ref
        dist = norm(diff)
        if not np.isfinite(dist) or dist == 0:
            raise AnalysisInputError(f"benettin_lle: perturbation became {dist} at interval {k}; "
                                     "change d0 or renorm_interval")
        logs[k] = np.log(dist / d0)
        delta = admissible(diff)
        delta *= d0 / norm(delta)
    system.set_state(ref)

    times = renorm_interval * np.arange(1, n_renorm + 1)
    running = np.cumsum(logs) / times
    n_align = int(round(t_align / renorm_interval))
    if not 0 <= n_align < n_renorm:
        raise AnalysisInputError(f"t_align = {t_align} leaves no interval of the {n_renorm} to average")
    kept = logs[n_align:]
    exponent = float(running[-1]) if n_align == 0 else float(kept.sum() / (renorm_interval * kept.size))
    nk = kept.size
    nb = 10 if nk >= 20 else 0
    if nb:
        batches = kept[: nk - nk % nb].reshape(nb, -1).sum(axis=1) / (renorm_interval * (nk // nb))
        stderr = float(batches.std(ddof=1) / np.sqrt(nb))
    else:
        stderr = float("nan")
    return BenettinResult(exponent=exponent, times=times, running=running, log_stretch=logs,
                          stderr=stderr, d0=d0, renorm_interval=renorm_interval, n_renorm=n_renorm,
                          t_transient=t_transient, t_align=t_align, seed=seed, used_basis=has_basis and project,
                          used_weights=has_weights)
