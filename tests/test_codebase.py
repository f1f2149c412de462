"""Properties of the code base a reader relies on: short functions, no development diary."""

import ast
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
MAX_FUNCTION_LINES = 150


def test_no_function_in_the_package_is_over_150_lines():
    long = []
    for path in sorted((ROOT / "src/packings").rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                lines = node.end_lineno - node.lineno + 1
                if lines > MAX_FUNCTION_LINES:
                    long.append(f"{path.relative_to(ROOT)}:{node.lineno} {node.name} ({lines})")
    assert not long, "functions over 150 lines: " + ", ".join(long)


def test_no_development_round_labels_or_dated_history():
    label = re.compile(r"\bsessions?[ -]?\d|\bsession \d", re.IGNORECASE)
    texts = [ROOT / "README.md", *(ROOT / "docs").glob("*.md")]
    for folder in ("src", "benchmarks", "workflow", "tests"):
        texts += [p for p in (ROOT / folder).rglob("*") if p.suffix in {".py", ".smk", ".yaml", ".md"}]
    hits = [f"{p.relative_to(ROOT)}: {m.group(0)}" for p in texts if p.is_file()
            for m in label.finditer(p.read_text(errors="replace"))]
    assert not hits, hits
    assert (ROOT / "README.md").stat().st_size <= 20_000
