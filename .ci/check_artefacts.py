"""Every artefact of a preset exists and is non-empty: Table 1 and Figs 1-18 (PDF + PNG)."""

import sys
from pathlib import Path

root = Path(sys.argv[1])
expected = [root / "tables/table1.md", root / "tables/table1.csv"]
expected += [root / f"figures/fig{k:02d}.{ext}" for k in range(1, 19) for ext in ("pdf", "png")]
bad = [p for p in expected if not p.is_file() or p.stat().st_size == 0]
for p in bad:
    print(f"missing or empty artefact: {p}", file=sys.stderr)
print(f"artefacts: {len(expected) - len(bad)}/{len(expected)} present and non-empty")
sys.exit(1 if bad else 0)
