"""Fail on every Snakemake lint except the conda/container one.

No conda channel or container registry is reachable here: the pip-installed package is the
software environment. Snakemake 9.27's CLI ignores the `json` argument of --lint, so this parses
the text lints ("    * <title>:").
"""

import re
import subprocess
import sys

ALLOWED = ("Specify a conda environment or container for each rule.",)

proc = subprocess.run(
    ["snakemake", "--lint", *sys.argv[1:]], capture_output=True, text=True, check=False
)
text = proc.stdout + proc.stderr
titles = re.findall(r"^\s+\* (.+?):\s*$", text, flags=re.M)
bad = [t for t in titles if t not in ALLOWED]
if bad:
    print(text)
    print(f"workflow lint: {len(bad)} lint(s) besides the conda/container one:", file=sys.stderr)
    for t in sorted(set(bad)):
        print(f"  - {t}", file=sys.stderr)
    sys.exit(1)
if "Error" in text and not titles:
    print(text)
    sys.exit(1)
print(f"workflow lint: ok ({len(titles)} conda/container lint(s) ignored)")
