"""Command-line interface: `packings <command>`. Subcommands register themselves here."""

from __future__ import annotations

import argparse
import os
import sys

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


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help(sys.stderr)
        return 2  # a command is required (usage error, as argparse's own)
    from packings.dem.engine import Interrupted, NumericalError

    try:
        rc = int(args.func(args) or 0)
        sys.stdout.flush()  # a closed pipe shows here, not at exit
        return rc
    except BrokenPipeError:
        # the reader stopped (`packings inspect RUN.h5 | head -2`): nothing more to say
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 0
    except Interrupted as exc:
        print(f"packings {args.command}: interrupted: {exc}", file=sys.stderr)
        return 75  # EX_TEMPFAIL: rerun the same command to continue from the checkpoint
    except (ConfigError, NumericalError, FileNotFoundError, KeyError, IndexError, OSError,
            ValueError) as exc:
        msg = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        print(f"packings {args.command}: error: {msg}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
