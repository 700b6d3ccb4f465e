"""The per-run indicator loop, defined once: Rosenstein on each channel set and the 0-1 test on
each channel of a response (a Dataset with ``x``, ``y``, ``rz``; the transient already dropped).
``flexchaos run`` (task ``chaos``), the report's sweep tasks and the report itself all call it."""

from __future__ import annotations

from flexchaos.errors import FlexchaosError

#: the response's channels
CHANNELS = ("x", "y", "rz")
#: Rosenstein's channel sets: each channel alone, and the three embedded together ("combined")
ROSENSTEIN_SETS = (("x", "x"), ("y", "y"), ("rz", "rz"), ("combined", list(CHANNELS)))


def rosenstein_sets(ds, *, keep_errors: bool = False, cache: dict | None = None) -> tuple[dict, dict]:
    """({key: LyapunovResult}, {key: message}) over :data:`ROSENSTEIN_SETS`. With ``keep_errors``
    an input the estimator refuses (e.g. too short) is recorded with its message and the loop
    goes on; without, the refusal propagates. ``cache``: ``lyapunov_rosenstein``'s (curves of
    the same series reused by later estimates on it)."""
    from .rosenstein import lyapunov_rosenstein
    results, errors = {}, {}
    for key, channels in ROSENSTEIN_SETS:
        try:
            results[key] = lyapunov_rosenstein(ds, channels=channels, cache=cache)
        except FlexchaosError as exc:
            if not keep_errors:
                raise
            errors[key] = str(exc)
    return results, errors


def zero_one_channels(ds, *, seed: int = 0) -> dict:
    """{channel: ZeroOneResult} over :data:`CHANNELS`."""
    from .zero_one import zero_one_test
    return {c: zero_one_test(ds, channel=c, seed=seed) for c in CHANNELS}


def brief(r) -> dict:
    """A Rosenstein result as the sweep points and ``flexchaos run`` record it."""
    return {"mle": r.mle, "exponential_divergence": r.exponential_divergence}
