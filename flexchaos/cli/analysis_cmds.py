"""``flexchaos lyapunov`` and ``flexchaos zero-one``: chaos indicators of a series file."""

from __future__ import annotations

import json

from ..errors import InputError

#: the fewest surrogates ``--surrogates`` accepts: a one-sided rank test at 5 % needs 19
SURROGATES_MIN = 19


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "lyapunov", help="largest Lyapunov exponent of a series (Rosenstein) with a divergence verdict",
        description="Largest Lyapunov exponent by Rosenstein's method [1/s]. SERIES is .csv (header "
                    "row; first column or --column), .npy (1-D) or .nc (variable via --column).")
    p.add_argument("series", metavar="SERIES")
    p.add_argument("--dt", type=float,
                   help="sampling interval [s]; default: the step of the file's time (a .nc time coordinate "
                        "or a .csv column named time or t; a .npy file needs --dt)")
    p.add_argument("--column", help="column (.csv) or variable (.nc) to analyse")
    add_t_start(p)
    p.add_argument("--delay", type=int, help="embedding delay [samples] (default: automatic)")
    p.add_argument("--dim", type=int, help="embedding dimension (default: Cao's method)")
    p.add_argument("--max-steps", type=int, help="horizon of the divergence curve [steps]")
    p.add_argument("--prefilter", default=None,
                   help="against observational noise: 'auto' (a Savitzky-Golay filter over a fifth of "
                        "the mean period, flows only) or an odd width [samples]; default off")
    p.add_argument("--denoise", default=None,
                   help="against observational noise: 'auto' (Schreiber's simple nonlinear noise reduction "
                        "with the noise level estimated from the data; maps, i.e. a mean period below 15 "
                        "samples) or the noise level as a fraction of the standard deviation (0 < level < 1); "
                        "default off")
    p.add_argument("--fit", default="auto", choices=("auto", "line", "offset"),
                   help="model fitted to the divergence curve's window: 'line' (Rosenstein's straight line), "
                        "'offset' (exponential growth plus a part that does not grow, e.g. along a flow) or "
                        "'auto' (default: 'offset' on a sampled flow whose curve bends upward, 'line' otherwise)")
    p.add_argument("--jacobian", action="store_true",
                   help="also the exponent from local linear maps on the same embedding (Sano & Sawada), "
                        "a cross-check: positive on some regular signals too, so not a test for chaos")
    p.add_argument("--surrogates", type=int, metavar="N", default=None,
                   help="also test the series against N IAAFT surrogates (a linear Gaussian process, observed "
                        "through a monotone function; N >= 19 for a 5 %% test, 39 usual): exponential "
                        "divergence alone does not exclude linear stochastic dynamics (red noise can show it)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=_lyapunov)

    z = subparsers.add_parser(
        "zero-one", help="0-1 test for chaos (Gottwald-Melbourne): K near 0 regular, near 1 chaotic",
        description="0-1 test for chaos as Gottwald & Melbourne (2009) recommend: modified mean-square "
                    "displacement, correlation method, median K over 100 random c. Flows are "
                    "subsampled to one sample per embedding delay (--subsample auto, the default) or "
                    "once per forcing period (--subsample period --period T --dt DT). Fewer than "
                    "1000 points after subsampling give no verdict (the command says how long a "
                    "record is needed).")
    z.add_argument("series", metavar="SERIES")
    z.add_argument("--dt", type=float, help="sampling interval [s] (needed with --subsample period)")
    z.add_argument("--column", help="column (.csv) or variable (.nc) to analyse")
    add_t_start(z)
    z.add_argument("--subsample", default="auto",
                   help="keep every k-th sample, 'auto' (default) or 'period' (with --period)")
    z.add_argument("--period", type=float, help="forcing period [s] for --subsample period")
    z.add_argument("--seed", type=int, default=0, help="seed of the random c values")
    z.add_argument("--json", action="store_true", help="print one JSON object")
    z.set_defaults(func=_zero_one)


def add_t_start(p) -> None:
    p.add_argument("--t-start", type=float, metavar="SECONDS",
                   help="drop the samples before this time [s] (a transient): the file's time values, or "
                        "sample index x --dt for a file without them; an error if nothing is left")


def drop_transient(x, time, dt, t_start, path):
    """``(x, time)`` without the samples before ``t_start`` [s] (the file's time values, or index ×
    dt where it has none); ``t_start`` None keeps everything. An error names the file's time span
    when nothing would be left, or when there is no time to cut by."""
    import numpy as np
    if t_start is None:
        return x, time
    if not np.isfinite(t_start):
        raise InputError(f"--t-start must be a finite time [s], got {t_start}")
    if time is None:
        if dt is None:
            raise InputError(f"{path}: --t-start needs the samples' times: the file has no time coordinate or "
                             f"time column; give --dt")
        t = np.arange(len(x)) * dt
    else:
        t = np.asarray(time, float)
    keep = t >= t_start - 1e-9 * max(abs(t_start), 1.0)
    if not keep.any():
        raise InputError(f"{path}: --t-start {t_start:g} s leaves no samples (the series spans {t[0]:g}-{t[-1]:g} s)")
    return x[keep], (None if time is None else t[keep])


def _lyapunov(args) -> int:
    from ..analysis.io import read_series
    from ..analysis.rosenstein import lyapunov_rosenstein
    if args.dt is not None and not args.dt > 0:
        raise InputError(f"--dt must be positive, got {args.dt}")
    pre = args.prefilter
    if pre is not None and pre != "auto":
        try:
            pre = int(pre)
        except ValueError:
            raise InputError(f"--prefilter must be 'auto' or an odd integer width >= 3, got {pre!r}") from None
    den = args.denoise
    if den is not None and den != "auto":
        try:
            den = float(den)
        except ValueError:
            den = None
        if den is None or not 0 < den < 1:
            raise InputError(f"--denoise must be 'auto' or a noise level between 0 and 1 (a fraction of the "
                             f"standard deviation), got {args.denoise!r}")
    if args.surrogates is not None and args.surrogates < SURROGATES_MIN:
        raise InputError(f"--surrogates must be at least {SURROGATES_MIN} (a one-sided test at 5 % needs 19), "
                         f"got {args.surrogates}")
    x, name, time = read_series(args.series, args.column)
    dt = args.dt if args.dt is not None else _time_step(args.series, time)
    x, time = drop_transient(x, time, dt, args.t_start, args.series)
    sur = None
    try:
        res = lyapunov_rosenstein(x, dt, delay=args.delay, dim=args.dim, max_steps=args.max_steps,
                                  prefilter=pre, denoise=den, jacobian=args.jacobian, fit=args.fit)
        if args.surrogates is not None:
            from ..analysis.surrogates import surrogate_test
            sur = surrogate_test(x, null="iaaft", n_surrogates=args.surrogates)
    except InputError as exc:
        raise InputError(f"{args.series}: column {name!r}: {exc}") from None
    line = lyapunov_verdict_line(res)
    if args.json:
        d = res.to_dict()
        d["series"] = str(args.series)
        d["column"] = name
        d["t_start"] = args.t_start
        # what the verdict judged (the same numbers as its text line; divergence_rise and r2 stay
        # the exponent's fit on the first horizon)
        d["verdict_rise"], d["verdict_r2"], d["verdict_text"] = res.verdict_rise, res.verdict_r2, line
        if sur is not None:
            d["surrogate_test"] = {k: v for k, v in sur.to_dict().items() if k != "surrogate_statistics"}
        print(json.dumps(d))
    else:
        cut = f" from t = {args.t_start:g} s" if args.t_start is not None else ""
        print(f"{args.series} [{name}]: largest Lyapunov exponent {res.mle:.4g} 1/s ({res.n_points} points{cut})")
        print(f"  verdict: {line}")
        print(f"  delay {res.delay} samples, dimension {res.embedding_dimension}, mean period "
              f"{res.mean_period:.4g} s, exponent fitted over {res.fit_range[0]:.4g}-{res.fit_range[1]:.4g} s")
        if res.parameters.get("fit_model") == "line + offset":
            print(f"  fit: line + offset (the straight line's slope {res.mle_line:.4g} 1/s)")
        if args.jacobian:
            print(f"  local-Jacobian cross-check: {res.mle_jacobian:.4g} 1/s (a second number, not a test for chaos)")
        for note in res.notes:
            print(f"  note: {note}")
        if sur is not None:
            print(f"  surrogate test (IAAFT, {sur.n_surrogates} surrogates, nonlinear prediction error): p = "
                  f"{sur.p_value:.3g}, the linear Gaussian null is "
                  + ("rejected (nonlinear determinism)" if sur.rejected else
                     "NOT rejected: the series is consistent with linear stochastic dynamics"
                     + (" (so its divergence is no evidence of chaos)" if res.exponential_divergence else "")))
        elif res.exponential_divergence:
            print("  note: exponential divergence alone is not chaos: slowly correlated noise can show it "
                  "too; --surrogates 39 tests against a linear stochastic process")
    return 0


def lyapunov_verdict_line(res) -> str:
    """The divergence verdict in one line, with the rise and R^2 it judged (``verdict_rise``,
    ``verdict_r2``: on the curve up to its plateau, which may extend past the exponent's fit)."""
    import math
    if not math.isfinite(res.mle):
        return "NO exponential divergence (no usable neighbour pairs)"
    v = res.parameters.get("verdict_curve")
    fr = v["fit_range"] if v else res.fit_range
    where = (f"on the curve extended to {v['max_steps']} steps" if v else "on the divergence curve")
    return (("exponential divergence" if res.exponential_divergence else "NO exponential divergence")
            + f": rise {res.verdict_rise:.2f} e-folds, R^2 {res.verdict_r2:.3f} over {fr[0]:.4g}-{fr[1]:.4g} s "
            + where)


def _time_step(path, time) -> float:
    """The uniform step of a series file's time values, for a command given no --dt."""
    from ..analysis._util import uniform_step
    step = None if time is None else uniform_step(time, f"{path}: its time values are")
    if step is None:
        raise InputError(f"{path}: no time coordinate or time column to take the sampling interval from; give --dt")
    return step


def _zero_one(args) -> int:
    from ..analysis.io import read_series
    from ..analysis.zero_one import zero_one_test
    sub = args.subsample
    if sub not in ("auto", "period"):
        try:
            sub = int(sub)
        except ValueError:
            raise InputError(f"--subsample must be an integer, 'auto' or 'period', got {sub!r}") from None
    x, name, time = read_series(args.series, args.column)
    x, time = drop_transient(x, time, args.dt, args.t_start, args.series)
    try:
        res = zero_one_test(x, dt=args.dt, subsample=sub, period=args.period, seed=args.seed)
    except InputError as exc:
        raise InputError(f"{args.series}: column {name!r}: {exc}") from None
    if args.json:
        d = res.to_dict()
        d.pop("K_c"), d.pop("c")
        d["K_c_quartiles"] = ([float(q) for q in __import__("numpy").percentile(res.K_c, [25, 50, 75])]
                              if res.K_c.size else None)
        d["series"] = str(args.series)
        d["column"] = name
        d["t_start"] = args.t_start
        print(json.dumps(d))
    else:
        cut = f" from t = {args.t_start:g} s" if args.t_start is not None else ""
        print(f"{args.series} [{name}]: 0-1 test, {res.n_used} points{cut} (sampled {res.sampling})")
        print(f"  verdict: {res.verdict} (K = {res.K:.3f})" if res.K == res.K else     # NaN: no K
              f"  verdict: no K: {res.verdict}")
        for note in res.notes:
            print(f"  note: {note}")
    return 0
