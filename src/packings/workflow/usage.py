"""What a rule's process used over its whole life: CPU seconds (all threads, user + system)
against wall seconds since it started. The rule wrappers write it as a line of their log.

Snakemake's benchmark files cannot give this for jobs of a minute or so: they sample the job's
CPU every 0.5 s for the first 15 s, then every 30 s, and count nothing after the last sample,
so a job busy throughout for 40 s shows `cpu_time` ~ 14 s and `mean_load` ~ 35 %."""

from __future__ import annotations

import re
import time
from pathlib import Path

import psutil

_LINE = re.compile(r"^usage: cpu ([0-9.]+) s .*wall ([0-9.]+) s")


def usage() -> dict[str, float]:
    """{cpu_s, wall_s, load_percent} of this process (and its finished children) so far."""
    proc = psutil.Process()
    t = proc.cpu_times()
    cpu = t.user + t.system + t.children_user + t.children_system
    wall = max(time.time() - proc.create_time(), 1e-9)
    return {"cpu_s": cpu, "wall_s": wall, "load_percent": 100.0 * cpu / wall}


def usage_line() -> str:
    u = usage()
    return (f"usage: cpu {u['cpu_s']:.2f} s (all threads, user + system), wall {u['wall_s']:.2f} s "
            f"since the process started, load {u['load_percent']:.0f} %")


def read_usage(log: str | Path) -> dict[str, float] | None:
    """The last usage line of a rule's log, or None."""
    try:
        lines = Path(log).read_text(errors="replace").splitlines()
    except OSError:
        return None
    for line in reversed(lines):
        m = _LINE.match(line)
        if m:
            cpu, wall = float(m.group(1)), float(m.group(2))
            return {"cpu_s": cpu, "wall_s": wall, "load_percent": 100.0 * cpu / wall}
    return None
