"""Every artefact of a preset exists and is non-empty: Table 1, Figs 1-18 (PDF + PNG) and the
claims table, whose rows all carry a verdict (and a reason where it is not `holds`).

    python .ci/check_artefacts.py results/<preset> [REALISATIONS]

With REALISATIONS: Table 1 says it is the mean over that many, with non-zero seed-to-seed
standard deviations, the claims say how many realisations each verdict rests on, and the
event counts are there per realisation and summed."""

import sys
from pathlib import Path

root = Path(sys.argv[1])
realisations = int(sys.argv[2]) if len(sys.argv) > 2 else None
expected = [root / "tables/table1.md", root / "tables/table1.csv", root / "analysis/event_counts.csv"]
expected += [root / f"figures/fig{k:02d}.{ext}" for k in range(1, 19) for ext in ("pdf", "png")]
expected += [root / "claims/claims.csv", root / "claims/claims.md"]
bad = [p for p in expected if not p.is_file() or p.stat().st_size == 0]
claims = root / "claims/claims.csv"
if claims.is_file() and claims.stat().st_size:
    import pandas as pd

    table = pd.read_csv(claims)
    verdicts = {"holds", "fails", "not resolved here", "paper inconsistent"}
    odd = table[~table["verdict"].isin(verdicts)
                | ((table["verdict"] != "holds") & table["why"].fillna("").eq(""))]
    columns = ["id", "section", "figure", "statement", "quantity", "criterion", "paper", "run",
               "verdict", "why", "command", "cost", "n_realisations"]
    no_command = table[~table["command"].fillna("").str.startswith("snakemake --cores 2")] \
        if "command" in table else table
    if len(table) < 20 or len(odd) or list(table.columns) != columns or len(no_command):
        print(f"claims table: {len(table)} rows, {len(odd)} without a valid verdict or reason, "
              f"columns {list(table.columns)}, {len(no_command)} without a command",
              file=sys.stderr)
        bad.append(claims)
    print("claims: " + ", ".join(f"{v} {n}" for v, n in table["verdict"].value_counts().items()))
if realisations is not None and not bad:
    import pandas as pd

    t1 = pd.read_csv(root / "tables/table1.csv")
    sd = [c for c in t1.columns if c.endswith(" sd")]
    ours = [c for c in t1.columns if c.endswith(" ours")]
    assert (t1["n_realisations"] == realisations).all(), t1["n_realisations"].tolist()
    assert {c[:-3] for c in sd} == {c[:-5] for c in ours}, (sd, ours)
    assert (t1[sd].abs() > 0).any(axis=None), "every seed-to-seed sd of Table 1 is zero"
    claims_table = pd.read_csv(claims)
    assert claims_table["n_realisations"].between(1, realisations).all()
    assert (claims_table["n_realisations"] == realisations).any()
    counts = pd.read_csv(root / "analysis/event_counts.csv")
    assert counts["seed"].astype(str).nunique() == realisations + 1  # each seed, and "all"
    print(f"ensemble: {realisations} realisations in Table 1 (sd columns {len(sd)}), claims "
          f"on all of them: {int((claims_table['n_realisations'] == realisations).sum())}")
for p in bad:
    print(f"missing or empty artefact: {p}", file=sys.stderr)
print(f"artefacts: {len(expected) - len(bad)}/{len(expected)} present and non-empty")
sys.exit(1 if bad else 0)
