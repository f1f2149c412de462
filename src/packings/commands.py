"""Subcommands of the `packings` CLI. Each adds a parser and a function; heavy imports are lazy."""

from __future__ import annotations

import argparse


def register(sub: argparse._SubParsersAction) -> None:
    pass
