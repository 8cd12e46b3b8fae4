"""`snakemake --lint` allowing one lint only: "Specify a conda environment or container".

granflow's rules run in the project's own virtual environment (setup.sh installs it, with
LIGGGHTS), not in per-rule conda environments or containers, so that lint is expected on
every rule (docs/explanation/how-it-works.md says why). Any other lint, or a workflow that does not
parse, fails: exit status 1 and the offending lines.

    .venv/bin/python .ci/snakemake_lint.py [snakemake args...]
"""

from __future__ import annotations

import re
import subprocess
import sys

ALLOWED = ("Specify a conda environment or container for each rule.",)
_ITEM = re.compile(r"^\s+\* (.+?):?\s*$")
_SECTION = re.compile(r"^Lints for (rule|snakefile) ")


def disallowed(text: str) -> list[str]:
    """The lints in ``snakemake --lint`` text output other than ALLOWED, with their section."""
    out, section = [], ""
    for line in text.splitlines():
        if _SECTION.match(line):
            section = line.rstrip(":")
        elif (m := _ITEM.match(line)) and m.group(1).rstrip(":") not in ALLOWED:
            out.append(f"{section}: {m.group(1)}")
    return out


def main(argv: list[str]) -> int:
    cmd = [sys.executable, "-m", "snakemake", "--lint", *argv]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    text = proc.stdout + proc.stderr
    bad = disallowed(text)
    if proc.returncode != 0 and not re.search(r"^Lints for ", text, re.M):
        print(text[-3000:])
        print("snakemake --lint failed without lints (the workflow does not parse?)")
        return 1
    for line in bad:
        print("lint:", line)
    if bad:
        return 1
    print("snakemake --lint: only the conda/container lint")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
