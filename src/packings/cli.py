"""Command-line interface: `packings <command>`. Subcommands register themselves here."""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from packings import __version__
from packings.config import ConfigError


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="packings",
        description="DEM compression of frictional sphere packings and persistence analysis "
        "of their force networks (Taghizadeh et al., Soft Matter 2024).",
    )
    parser.add_argument("--version", action="version", version=f"packings {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    from packings import commands

    commands.register(sub)
    return parser


# Exit codes (README, "Running on a cluster and resuming"): 0 done; 2 refused (bad input, an
# unreachable stop, an output held by another run); 74 (EX_IOERR) a write failed, e.g. a full disk:
# the work so far is kept and the same command continues once the cause is gone; 75
# (EX_TEMPFAIL) stopped by SIGTERM/SIGINT at a checkpoint: rerun the same command to continue.
EXIT_REFUSED = 2
EXIT_WRITE_FAILED = 74
EXIT_INTERRUPTED = 75


def exit_status(exc: BaseException, command: str) -> tuple[int, str] | None:
    """(exit code, one-line message) for an exception a command ends with; None for one that
    is a bug (its traceback is the message)."""
    from packings.dem.engine import Interrupted, NumericalError
    from packings.io import OutputWriteError

    if isinstance(exc, Interrupted | KeyboardInterrupt):
        text = str(exc) or "stopped; rerun the same command to continue from the checkpoint"
        return EXIT_INTERRUPTED, f"packings {command}: interrupted: {text}"
    if isinstance(exc, OutputWriteError):
        return EXIT_WRITE_FAILED, (f"packings {command}: error: {exc}; the run so far and its "
                                   "last checkpoint are kept: rerun the same command to continue "
                                   "once there is room")
    if isinstance(exc, ConfigError | NumericalError | FileNotFoundError | KeyError | IndexError
                  | OSError | ValueError):
        msg = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        return EXIT_REFUSED, f"packings {command}: error: {msg}"
    return None


def _after_write_failure(code: int, hard: bool) -> int:
    """After a failed write, end the process here (`hard`: when this is the program, not a
    caller's function): HDF5 would try its failed writes once more while the interpreter shuts
    down (and may crash there); everything worth keeping is on disk and closed."""
    if code == EXIT_WRITE_FAILED and hard:
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(code)
    return code


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help(sys.stderr)
        return 2  # a command is required (usage error, as argparse's own)
    try:
        rc = int(args.func(args) or 0)
        sys.stdout.flush()  # a closed pipe shows here, not at exit
        return rc
    except BrokenPipeError:
        # the reader stopped (`packings inspect RUN.h5 | head -2`): nothing more to say
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 0
    except Exception as exc:
        status = exit_status(exc, args.command)
        if status is None:
            raise
        print(status[1], file=sys.stderr)
        return _after_write_failure(status[0], hard=argv is None)


def run_logged(command: str, log_path: str | Path, work, hard: bool = True) -> int:
    """Run `work(log)` for a workflow rule with its log file open as `log` and as stderr, and
    return the exit code of `packings COMMAND` for how it ended: the one-line message goes to
    the log and to the job's own stderr (a rule's log is closed before Python would print an
    uncaught exception, and Snakemake shows the job's stderr)."""
    with open(log_path, "a") as log:
        previous, sys.stderr = sys.stderr, log
        try:
            work(log)
            return 0
        except (Exception, KeyboardInterrupt) as exc:
            status = exit_status(exc, command)
            if status is None:
                import traceback

                traceback.print_exc(file=log)
                status = (1, f"packings {command}: failed: {type(exc).__name__}: {exc} "
                             f"(traceback in {log_path})")
            print(status[1], file=log, flush=True)
            print(status[1], file=previous, flush=True)
            log.close()
            return _after_write_failure(status[0], hard)
        finally:
            sys.stderr = previous


if __name__ == "__main__":
    sys.exit(main())
