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
    z.add_argument("--subsample", default="auto",
                   help="keep every k-th sample, 'auto' (default) or 'period' (with --period)")
    z.add_argument("--period", type=float, help="forcing period [s] for --subsample period")
    z.add_argument("--seed", type=int, default=0, help="seed of the random c values")
    z.add_argument("--json", action="store_true", help="print one JSON object")
    z.set_defaults(func=_zero_one)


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
    sur = None
    try:
        res = lyapunov_rosenstein(x, dt, delay=args.delay, dim=args.dim, max_steps=args.max_steps,
                                  prefilter=pre, denoise=den, jacobian=args.jacobian, fit=args.fit)
        if args.surrogates is not None:
            from ..analysis.surrogates import surrogate_test
            sur = surrogate_test(x, null="iaaft", n_surrogates=args.surrogates)
    except InputError as exc:
        raise InputError(f"{args.series}: column {name!r}: {exc}") from None
    if args.json:
        d = res.to_dict()
        d["series"] = str(args.series)
        d["column"] = name
        if sur is not None:
            d["surrogate_test"] = {k: v for k, v in sur.to_dict().items() if k != "surrogate_statistics"}
        print(json.dumps(d))
    else:
        verdict = "exponential divergence" if res.exponential_divergence else "NO exponential divergence"
        print(f"{args.series} [{name}]: largest Lyapunov exponent {res.mle:.4g} 1/s ({verdict})")
        print(f"  delay {res.delay} samples, dimension {res.embedding_dimension}, mean period "
              f"{res.mean_period:.4g} s, fit {res.fit_range[0]:.4g}-{res.fit_range[1]:.4g} s, "
              f"R^2 {res.r2:.3f}, rise {res.divergence_rise:.2f} e-folds, {res.n_points} points")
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
    x, name, _ = read_series(args.series, args.column)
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
        print(json.dumps(d))
    else:
        if res.K == res.K:       # not NaN
            print(f"{args.series} [{name}]: K = {res.K:.3f} ({res.verdict}; sampled {res.sampling}, "
                  f"{res.n_used} points)")
        else:
            print(f"{args.series} [{name}]: no K: {res.verdict} (sampled {res.sampling}, {res.n_used} points)")
        for note in res.notes:
            print(f"  note: {note}")
    return 0
