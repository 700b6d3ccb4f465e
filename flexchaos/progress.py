"""Progress of long runs: a tqdm bar on a terminal, plain phase lines elsewhere.

``bar(total, desc)`` returns an object with ``update(n)``, ``update_to(done)``, ``finish()`` (all
done: a run that reports its progress at intervals calls it when it ends) and ``close()`` (also a
context manager); counts are written with plural units ("2000 steps"). ``phase(desc)`` is a
context manager for a step without a count (a build): a start and an end line. When stderr is a terminal it is a tqdm bar; otherwise (a log file, a
pipe, a worker process) it writes one line when the phase starts and one when it ends, through
the ``flexchaos`` logger, so that redirected output holds no carriage-return bar lines. The CLI
shows INFO lines on stderr; a library user sees them only after configuring logging."""

from __future__ import annotations

import logging
import sys
import time

log = logging.getLogger("flexchaos")


def on_terminal() -> bool:
    try:
        return bool(sys.stderr.isatty())
    except (AttributeError, ValueError):      # replaced or closed stderr
        return False


def plural(n, unit: str) -> str:
    """``unit`` for a count ``n``: "1 step", "2000 steps"."""
    return unit if n == 1 or not unit or unit.endswith("s") else unit + "s"


class _Phase:
    """Plain start and end lines of a phase (no bar)."""

    def __init__(self, total, desc, unit, initial=0):
        self.total, self.desc, self.unit, self.n = total, desc, unit, initial
        self.t0 = time.perf_counter()
        log.info("%s: started (%s %s)", desc, total, plural(total, unit))

    def update(self, n=1):
        self.n += n

    def update_to(self, done):
        self.n = done

    def finish(self):
        """All ``total`` units done (a run whose last update came before its end)."""
        self.update_to(self.total)

    def close(self):
        if self.t0 is not None:
            log.info("%s: %s of %s %s done in %.1f s", self.desc, self.n, self.total, plural(self.total, self.unit),
                     time.perf_counter() - self.t0)
            self.t0 = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


class _Bar:
    def __init__(self, total, desc, unit, initial=0):
        from tqdm import tqdm
        self.tq = tqdm(total=total, initial=initial, desc=desc, unit=unit, file=sys.stderr)

    def update(self, n=1):
        self.tq.update(n)

    def update_to(self, done):
        if done > self.tq.n:
            self.tq.update(done - self.tq.n)

    def finish(self):
        self.update_to(self.tq.total)

    def close(self):
        self.tq.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


class _Silent(_Phase):
    def __init__(self, *a, **k):
        self.t0 = None
        self.n = self.total = 0

    def finish(self):
        pass

    def close(self):
        pass


class phase:
    """A phase without a count (a build, a measurement): ``desc ...`` when it starts and ``desc:
    done in X s`` when it ends, through the ``flexchaos`` logger (the CLI shows them on stderr, on
    a terminal too); nothing when ``enabled`` is False. A context manager."""

    def __init__(self, desc: str, enabled: bool = True):
        self.desc, self.enabled, self.t0 = desc, enabled, None

    def __enter__(self):
        if self.enabled:
            self.t0 = time.perf_counter()
            log.info("%s ...", self.desc)
        return self

    def __exit__(self, exc_type, *exc):
        if self.enabled and exc_type is None:
            log.info("%s: done in %.1f s", self.desc, time.perf_counter() - self.t0)


def bar(total, desc: str, unit: str = "step", enabled: bool = True, initial: int = 0):
    """A progress reporter for ``total`` units: a tqdm bar on a terminal, phase lines otherwise,
    nothing when ``enabled`` is False."""
    if not enabled:
        return _Silent()
    return (_Bar if on_terminal() else _Phase)(total, desc, unit, initial)
