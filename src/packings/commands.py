"""Subcommands of the `packings` CLI. Each adds a parser and a function; heavy imports are lazy."""

from __future__ import annotations

import argparse


def _at_least_one(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"{value}: must be >= 1")
    return value


def _simulate(args) -> int:
    from packings.dem.run import simulate

    summary = simulate(args.scene, args.output, threads=args.threads, progress=not args.quiet)
    if args.quiet:
        print(f"{args.output}: {summary['steps']} steps in {summary['wall_s']:.1f} s")
    return 0


def _inspect(args) -> int:
    from packings.io import n_frames, read_meta, read_series

    meta = read_meta(args.run)
    series = read_series(args.run)
    frames = n_frames(args.run)
    print(f"run file      {args.run}")
    print(f"packings      {meta.get('version', '?')}")
    print(f"particles     {meta.get('n_particles')}")
    print(f"mu            {meta.get('mu')}")
    effects = meta.get("effects", {})
    print("effects       " + ", ".join(f"{k}={v}" for k, v in effects.items() if v != "none"))
    print(f"dt            {meta.get('dt'):.6g} (t_c,min = {meta.get('tc_min'):.6g})")
    print(f"series rows   {len(series)}")
    print(f"frames        {frames}")
    if len(series):
        first, last = series.iloc[0], series.iloc[-1]
        cols = ["t", "phi", "p", "ek", "ep", "c", "p_slide"]
        print("              " + "".join(f"{c:>13s}" for c in cols))
        for name, row in (("first", first), ("last", last)):
            print(f"{name:<14s}" + "".join(f"{row[c]:13.6g}" for c in cols))
    if "summary_wall_s" in meta:
        print(f"wall time     {meta['summary_wall_s']:.1f} s, "
              f"{meta.get('summary_particle_steps_per_s', 0):.3g} particle-steps/s")
    else:
        print("status        incomplete (no summary: the run was interrupted or is running)")
    return 0


def _export(args) -> int:
    from packings.io import read_frame, write_extxyz

    frame = read_frame(args.run, args.frame)
    write_extxyz(frame, args.output)
    print(f"{args.output}: frame {frame['index']} of {frame['n_frames']} "
          f"({frame['x'].shape[0]} particles, {len(frame['contacts'])} contacts)")
    return 0


def _estimate(args) -> int:
    from packings.workflow.cost import format_estimate
    from packings.workflow.preset import load_preset

    print(format_estimate(load_preset(args.configfile), cores=args.cores))
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("simulate", help="run a DEM scene (YAML) and write an HDF5 run file")
    p.add_argument("scene", help="scene YAML file")
    p.add_argument("-o", "--output", required=True, help="output run file (.h5)")
    p.add_argument("--threads", type=_at_least_one, default=None,
                   help="threads, >= 1 (default: the scene's, else by size and load: README)")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress lines")
    p.set_defaults(func=_simulate)

    p = sub.add_parser("inspect", help="print a summary of a run file")
    p.add_argument("run", help="HDF5 run file")
    p.set_defaults(func=_inspect)

    p = sub.add_parser("export", help="export a frame as extended XYZ (OVITO, ParaView)")
    p.add_argument("run", help="HDF5 run file")
    p.add_argument("--frame", type=int, default=-1, help="frame index (negative from the end)")
    p.add_argument("-o", "--output", required=True, help="output .xyz file")
    p.set_defaults(func=_export)

    p = sub.add_parser("estimate", help="predicted cost of every rule of a preset")
    p.add_argument("--configfile", default=None, help="preset YAML (merged over config.yaml, "
                   "as snakemake --configfile does)")
    p.add_argument("--cores", type=int, default=2)
    p.set_defaults(func=_estimate)

