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


def _positive_seconds(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number of seconds") from None
    if not value > 0:
        raise argparse.ArgumentTypeError(f"{value:g}: must be > 0")
    return value


def _simulate(args) -> int:
    from packings.dem.run import simulate

    summary = simulate(args.scene, args.output, threads=args.threads, progress=not args.quiet,
                       force=args.force, stop_after_s=args.stop_after)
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
        attempts = int(meta.get("summary_attempts", 1))
        over = f" over {attempts} attempts (resumed from checkpoints)" if attempts > 1 else ""
        print(f"steps         {meta.get('summary_steps', '?')}")
        print(f"wall time     {meta['summary_wall_s']:.1f} s{over}, "
              f"{meta.get('summary_particle_steps_per_s', 0):.3g} particle-steps/s")
    else:
        print("status        incomplete (no summary: the run was interrupted or is running)")
    return 0


def _export(args) -> int:
    import sys

    from packings.export import export_run, output_format, parse_frame_spec
    from packings.io import n_frames

    fmt = output_format(args.output, args.format)  # refused before the run file is read
    count = n_frames(args.run)
    spec = str(args.frame) if args.frame is not None else args.frames
    summary = export_run(args.run, args.output, fmt, parse_frame_spec(spec, count))
    # with -o - the data owns stdout: the summary goes to stderr
    print(summary, file=sys.stderr if args.output == "-" else sys.stdout)
    return 0


def _estimate(args) -> int:
    from packings.workflow.cost import format_estimate
    from packings.workflow.preset import load_preset

    print(format_estimate(load_preset(args.configfile), cores=args.cores))
    return 0


def _kernel(args) -> int:
    from packings.dem import effects as fx
    from packings.dem import kernels
    from packings.dem.plan import SPLIT_ROWS_MIN_PARTICLES, use_split_rows
    from packings.dem.scene import load_scene

    scene = load_scene(args.scene)
    n = args.particles or scene.raw.get("particles", {}).get("count")
    if not n and "file" in scene.raw["initial"]:
        from packings.dem.prepare import state_from_csv

        path = scene.resolve_path(scene.raw["initial"]["file"])
        n = state_from_csv(path, float(scene.raw["box"]["length"])).n if path.is_file() else None
    chosen = scene.effects
    if args.preparation:  # the random start is compressed without friction (run.initial_state)
        chosen = fx.choose_effects({**scene.contact, "mu": 0.0}, scene.background)
    split = use_split_rows(int(n)) if n else True
    source, params = kernels.generate_source(chosen, parallel=True, split_rows=split)
    size = (f"N = {n}" if n else f"N unknown (the kernel of N >= {SPLIT_ROWS_MIN_PARTICLES}; "
            "--particles N for another size)")
    print(f"# packings kernel {args.scene}{' --preparation' if args.preparation else ''}: "
          f"{size}; prm = [{', '.join(params)}]")
    print(f"# active effects: {kernels.describe(chosen) or 'none'}")
    print(source, end="")
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("simulate", help="run a DEM scene (YAML) and write an HDF5 run file")
    p.add_argument("scene", help="scene YAML file")
    p.add_argument("-o", "--output", required=True, help="output run file (.h5)")
    p.add_argument("--threads", type=_at_least_one, default=None,
                   help="threads, >= 1 (default: the scene's, else by size and load: README)")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress output")
    p.add_argument("--force", action="store_true",
                   help="replace a finished OUTPUT (only once the new run completes) and discard "
                   "a checkpoint of another scene")
    p.add_argument("--stop-after", type=_positive_seconds, default=None, metavar="SECONDS",
                   help="wall-time budget: checkpoint and exit 75 once it is spent (a job limit "
                   "less the time to save); the same command continues the run")
    p.set_defaults(func=_simulate)

    p = sub.add_parser("inspect", help="print a summary of a run file")
    p.add_argument("run", help="HDF5 run file")
    p.set_defaults(func=_inspect)

    p = sub.add_parser("export", help="export frames for viewers: extended XYZ, LAMMPS dump "
                       "(OVITO, ParaView) or H5MD")
    p.add_argument("run", help="HDF5 run file")
    p.add_argument("-o", "--output", required=True,
                   help="output file; its extension picks the format: .xyz/.extxyz (extended "
                   "XYZ), .dump/.lammpstrj (LAMMPS dump custom; contacts in NAME.contacts.dump), "
                   ".h5md; "
                   "'-': stdout (text formats, with --format)")
    p.add_argument("--format", choices=("xyz", "dump", "h5md"), default=None,
                   help="format when the output has no (or another) extension, e.g. for -o -")
    which = p.add_mutually_exclusive_group()
    which.add_argument("--frames", default="all", metavar="SPEC",
                       help="frames: all (default), K, A:B, A:B:S (Python slices, negative "
                       "from the end), or a comma-separated list, e.g. 0,5:10,-1 (a spec "
                       "starting with '-' as --frames=-3:)")
    which.add_argument("--frame", type=int, default=None, metavar="K",
                       help="one frame (negative from the end); same as --frames K")
    p.set_defaults(func=_export)

    p = sub.add_parser("kernel", help="print the generated DEM kernel a scene runs (its contact "
                       "law's calls, in the memory layout of its size)")
    p.add_argument("scene", help="scene YAML file")
    p.add_argument("--particles", type=_at_least_one, default=None, metavar="N",
                   help="system size (default: the scene's particles.count); picks the list "
                   "layout the kernel expects")
    p.add_argument("--preparation", action="store_true",
                   help="the kernel of the frictionless preparation of a random start instead")
    p.set_defaults(func=_kernel)

    p = sub.add_parser("estimate", help="predicted cost of every rule of a preset")
    p.add_argument("--configfile", default=None, help="preset YAML (merged over config.yaml, "
                   "as snakemake --configfile does)")
    p.add_argument("--cores", type=int, default=2)
    p.set_defaults(func=_estimate)

