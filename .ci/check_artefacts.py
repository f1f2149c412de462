"""Every artefact of a preset exists and is non-empty: Table 1, Figs 1-18 (PDF + PNG) and the
claims table, whose rows all carry a verdict (and a reason where it is not `holds`)."""

import sys
from pathlib import Path

root = Path(sys.argv[1])
expected = [root / "tables/table1.md", root / "tables/table1.csv"]
expected += [root / f"figures/fig{k:02d}.{ext}" for k in range(1, 19) for ext in ("pdf", "png")]
expected += [root / "claims/claims.csv", root / "claims/claims.md"]
bad = [p for p in expected if not p.is_file() or p.stat().st_size == 0]
claims = root / "claims/claims.csv"
if claims.is_file() and claims.stat().st_size:
    import pandas as pd

    table = pd.read_csv(claims)
    verdicts = {"holds", "fails", "not resolved here"}
    odd = table[~table["verdict"].isin(verdicts)
                | ((table["verdict"] != "holds") & table["why"].fillna("").eq(""))]
    if len(table) < 20 or len(odd):
        print(f"claims table: {len(table)} rows, {len(odd)} without a valid verdict or reason",
              file=sys.stderr)
        bad.append(claims)
    print("claims: " + ", ".join(f"{v} {n}" for v, n in table["verdict"].value_counts().items()))
for p in bad:
    print(f"missing or empty artefact: {p}", file=sys.stderr)
print(f"artefacts: {len(expected) - len(bad)}/{len(expected)} present and non-empty")
sys.exit(1 if bad else 0)
