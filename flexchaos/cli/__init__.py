"""The ``flexchaos`` command line: argparse subcommands, thin over the library.

Each module listed in ``_COMMAND_MODULES`` has ``register(subparsers)``, adding its subcommands
with ``set_defaults(func=handler)``; a handler takes the parsed args and returns an exit code.
Any :class:`~flexchaos.errors.FlexchaosError` is printed as ``flexchaos: error: <message>`` and
exits with status 2, without a traceback."""

from __future__ import annotations

import argparse
import importlib
import logging
import sys

from ..errors import FlexchaosError

_COMMAND_MODULES = (
    "flexchaos.cli.model_cmds",     # modes, simulate, validate-model, calibrate, schema
    "flexchaos.cli.analysis_cmds",  # lyapunov, zero-one
    "flexchaos.cli.report_cmds",    # report
    "flexchaos.cli.run_cmds",       # run CONFIG
    "flexchaos.cli.bench_cmds",     # bench
    "flexchaos.cli.robot_cmds",     # draw, export
    "flexchaos.cli.floquet_cmds",   # floquet
    "flexchaos.cli.study_cmds",     # study robot-clearance | family | clearance-chaos | clearance-compare
)


class ArgumentParser(argparse.ArgumentParser):
    """argparse with its errors as one line, ``flexchaos: error: <command>: <message> (see ...
    --help)``, exit status 2: the form of every other flexchaos error (argparse prints the usage
    and ``flexchaos simulate: error: ...`` over several lines). Subparsers get this class too."""

    def error(self, message):
        command = self.prog.split(" ", 1)[1] if " " in self.prog else ""
        head = f"{command}: " if command else ""
        sys.stderr.write(f"flexchaos: error: {head}{message} (see {self.prog} --help)\n")
        sys.exit(2)


def check_out_file(path, option: str = "--out"):
    """The one rule for every command that writes a file: its folder must exist (a
    :class:`FlexchaosError` naming the option, the file and the missing folder, raised before any
    work; a typo in a folder name never silently creates a tree of folders). Returns ``path``."""
    from pathlib import Path
    p = Path(path)
    folder = p.parent
    if p.is_dir():
        raise FlexchaosError(f"{option} {path}: is a folder, not a file")
    if not folder.is_dir():
        what = "is not a folder" if folder.exists() else "does not exist"
        raise FlexchaosError(f"{option} {path}: the folder {folder} {what}; create it first")
    return path


def check_out_dir(path, option: str = "--out", default=None):
    """The rule for a command that writes into an output folder (``bench``, ``report``, ``run`` of
    a report): the folder itself is created if missing, but the parent of a given folder must
    exist (the same error as :func:`check_out_file`); only the command's own ``default`` (e.g.
    ``out/bench``) is created with its parents. A file of that name is refused. Returns ``path``."""
    from pathlib import Path
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise FlexchaosError(f"{option} {path}: is a file, not a folder")
    if not p.exists() and (default is None or p != Path(default)):
        check_out_file(p, option)
    return path


def build_parser() -> argparse.ArgumentParser:
    parser = ArgumentParser(
        prog="flexchaos",
        description="Flexible-robot dynamics on three engines, with honest chaos indicators.")
    parser.add_argument("--version", action="version", version=_version())
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for name in _COMMAND_MODULES:
        try:
            mod = importlib.import_module(name)
        except ModuleNotFoundError as exc:
            if exc.name == name:   # a command module not written yet
                continue
            raise
        mod.register(sub)
    return parser


def _version() -> str:
    from importlib import metadata
    try:
        return "flexchaos " + metadata.version("flexchaos")
    except metadata.PackageNotFoundError:
        return "flexchaos (source tree)"


class _Stderr(logging.StreamHandler):
    """Log lines to the current ``sys.stderr`` (resolved at each line, so a replaced stderr works)."""

    @property
    def stream(self):
        return sys.stderr

    @stream.setter
    def stream(self, value):
        pass


def _configure_logging():
    """Phase lines and notes of the library (logger ``flexchaos``, INFO) on stderr, once."""
    lg = logging.getLogger("flexchaos")
    if not any(isinstance(h, _Stderr) for h in lg.handlers):
        h = _Stderr()
        h.setFormatter(logging.Formatter("%(message)s"))
        lg.addHandler(h)
        lg.setLevel(logging.INFO)
        lg.propagate = False


def main(argv=None) -> int:
    _configure_logging()
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except FlexchaosError as exc:
        print(f"flexchaos: error: {exc}", file=sys.stderr)
        return exc.exit_code
    except MemoryError as exc:      # e.g. --t-end 1e9: a user error too, not a crash
        print(f"flexchaos: error: out of memory ({exc or 'MemoryError'}); use a shorter run (--t-end), a larger "
              f"--dt or fewer points; finished results were kept", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("flexchaos: interrupted; finished results were kept", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
