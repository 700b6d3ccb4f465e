"""Time-series and chaos analysis; knows nothing about backends.

Works on numpy arrays and on the response :class:`xarray.Dataset` every backend returns.
Main entry points::

    amplitude_spectrum, dominant_peaks, mean_frequency, mean_period      (spectrum)
    drop_transient, phase_portrait, stroboscopic, section_crossings      (phase)
    delay_autocorr, delay_mutual_information, cao_dimension, delay_embed (embedding)
    lyapunov_rosenstein -> LyapunovResult                                (rosenstein)
    zero_one_test -> ZeroOneResult                                       (zero_one)
    rosenstein_sets, zero_one_channels: the per-run indicator loop       (indicators)
    surrogate_test -> SurrogateResult                                    (surrogates)
    benettin_lle(system) -> BenettinResult, DynamicalSystem protocol     (benettin)
    floquet_from_monodromy, floquet_fd -> FloquetResult                  (floquet)
    run_sweep, bifurcation, make_executor, shared_pool, sweep_cpu        (sweep)
"""

import importlib

#: public name -> submodule. Attributes load on first use (PEP 562), so that importing one
#: estimator (``flexchaos lyapunov``) does not import scipy.signal, scipy.interpolate or the sweep
#: machinery.
_EXPORTS = {
    "benettin": ("BenettinResult", "DynamicalSystem", "benettin_lle"),
    "floquet": ("FloquetResult", "floquet_fd", "floquet_from_monodromy"),
    "indicators": ("rosenstein_sets", "zero_one_channels"),
    "embedding": ("cao_dimension", "delay_autocorr", "delay_embed", "delay_mutual_information"),
    "phase": ("drop_transient", "phase_portrait", "section_crossings", "stroboscopic"),
    "rosenstein": ("LyapunovResult", "lyapunov_rosenstein"),
    "spectrum": ("amplitude_spectrum", "dominant_peaks", "mean_frequency", "mean_period"),
    "surrogates": ("surrogate_test",),
    "sweep": ("FailedPoint", "bifurcation", "make_executor", "run_sweep", "shared_pool", "sweep_cpu"),
    "zero_one": ("ZeroOneResult", "zero_one_test"),
}
_WHERE = {name: mod for mod, names in _EXPORTS.items() for name in names}
__all__ = sorted(_WHERE)


def __getattr__(name):
    mod = _WHERE.get(name)
    if mod is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{mod}", __name__), name)
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(__all__))
