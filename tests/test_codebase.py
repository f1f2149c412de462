"""Properties of the code base a reader relies on: short functions, no development diary."""

import ast
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
MAX_FUNCTION_LINES = 100
# Compiled kernels whose split measurably slows them (more than 5 %), with the measurement.
LONG_KERNELS = {
    # Dijkstra with each node's relaxation written out: settling a source and a sink node as
    # two inline="always" helpers returning (size, nt) made SSP on bench_topology's
    # 20 000-point consecutive pair 11-13 % slower (1 thread, best of 5, interleaved:
    # 1.90-2.06 s against 1.69-1.80 s), values the same to the bit.
    "src/packings/topology/w2/_ssp.py:_shortest_path",
}


def test_no_function_in_the_package_is_over_100_lines():
    long, excepted = [], set()
    for path in sorted((ROOT / "src/packings").rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                lines = node.end_lineno - node.lineno + 1
                name = f"{path.relative_to(ROOT)}:{node.name}"
                if lines > MAX_FUNCTION_LINES and name in LONG_KERNELS:
                    excepted.add(name)
                elif lines > MAX_FUNCTION_LINES:
                    long.append(f"{path.relative_to(ROOT)}:{node.lineno} {node.name} ({lines})")
    assert not long, f"functions over {MAX_FUNCTION_LINES} lines: " + ", ".join(long)
    assert excepted == LONG_KERNELS, f"listed but not over the limit: {LONG_KERNELS - excepted}"


def test_no_development_round_labels_or_dated_history():
    label = re.compile(r"\bsessions?[ -]?\d|\bsession \d", re.IGNORECASE)
    texts = [ROOT / "README.md", *(ROOT / "docs").glob("*.md")]
    for folder in ("src", "benchmarks", "workflow", "tests"):
        texts += [p for p in (ROOT / folder).rglob("*") if p.suffix in {".py", ".smk", ".yaml", ".md"}]
    hits = [f"{p.relative_to(ROOT)}: {m.group(0)}" for p in texts if p.is_file()
            for m in label.finditer(p.read_text(errors="replace"))]
    assert not hits, hits
    assert (ROOT / "README.md").stat().st_size <= 20_000


def test_lower_layers_never_import_the_workflow_figures_or_cli():
    """io, dem, topology and analysis are the layers below: none of their modules imports
    packings.workflow, packings.figures or packings.cli (at the top or inside a function)."""
    import ast

    src = ROOT / "src/packings"
    lower = [src / "io.py", src / "lock.py", src / "config.py", src / "export.py", src / "layout.py",
             *(src / "dem").rglob("*.py"), *(src / "topology").rglob("*.py"),
             *(src / "analysis").rglob("*.py")]
    upper = ("packings.workflow", "packings.figures", "packings.cli", "packings.commands")
    bad = []
    for path in lower:
        for node in ast.walk(ast.parse(path.read_text())):
            names = []
            if isinstance(node, ast.ImportFrom) and node.module:
                names = [node.module] + [f"{node.module}.{a.name}" for a in node.names]
            elif isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            bad += [f"{path.relative_to(src)}: {n}" for n in names if n.startswith(upper)]
    assert not bad, bad


def _module_imports() -> dict[str, set[str]]:
    """Every module of the package -> the package modules it imports (at the top or inside a
    function; `from a import b` counts as importing a.b where b is a module)."""
    src = ROOT / "src"
    paths = {}
    for path in (src / "packings").rglob("*.py"):
        parts = list(path.relative_to(src).with_suffix("").parts)
        paths[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = path
    graph = {}
    for name, path in paths.items():
        package = name if path.name == "__init__.py" else name.rsplit(".", 1)[0]
        out = set()
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                out |= {a.name for a in node.names}
            elif isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:
                    up = package.split(".")[: len(package.split(".")) - node.level + 1]
                    base = ".".join(up + ([base] if base else []))
                out |= {f"{base}.{a.name}" if f"{base}.{a.name}" in paths else base
                        for a in node.names}
        graph[name] = {m for m in out if m in paths and m != name}
    return graph


def test_no_import_cycle_between_the_package_modules():
    import graphlib

    graph = _module_imports()
    assert "packings.io" in graph["packings.export"]  # the walk sees imports at all
    try:
        order = list(graphlib.TopologicalSorter(graph).static_order())
    except graphlib.CycleError as exc:
        raise AssertionError("import cycle: " + " -> ".join(exc.args[1])) from None
    assert set(order) == set(graph)
