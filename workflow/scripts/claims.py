"""Snakemake wrapper for the claims rule (logic in packings.analysis.claims)."""

import sys
from pathlib import Path

from packings.analysis import claims
from packings.workflow.notes import claim_commands, cost_notes, paper_preset, preset_file

sm = snakemake  # noqa: F821
with open(sm.log[0], "w") as log:
    sys.stderr = log
    config = dict(sm.params.config)
    notes = cost_notes(config, paper_preset(sm.params.paper_preset))
    results = Path(sm.output.csv).parent.parent  # results/<preset>/claims/claims.csv
    commands = claim_commands(config, preset_file(config))
    table = claims.claims_table(claims.load_inputs(config, str(results), notes),
                                commands=commands)
    table.to_csv(sm.output.csv, index=False)
    Path(sm.output.md).write_text(claims.claims_markdown(table, config))
    for path in sm.output.captions:
        Path(path).write_text(claims.caption_rst(table, Path(path).stem))
    counts = table["verdict"].value_counts().to_dict()
    print(f"claims: {len(table)} rows {counts}; wrote {list(sm.output)}", file=log)
