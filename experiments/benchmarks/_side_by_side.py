"""What the benchmarks that compare versions share: a run of this script in a child process
(another checkout's ``src`` first on ``PYTHONPATH``) that prints its figures as one JSON line,
and the markdown table of the runs side by side (one column a version, one cell a row's figure
for each round)."""

from __future__ import annotations

import json
import os
import subprocess
from typing import Any, Callable, Mapping, Sequence


def run_json(cmd: Sequence[str], src: str | None = None) -> dict[str, Any]:
    """Run ``cmd`` (with ``src`` first on ``PYTHONPATH`` when given) and return the JSON object
    on the last line of its standard output.

    Raises:
        subprocess.CalledProcessError: the run failed.
    """
    env = dict(os.environ)
    if src:
        rest = [d for d in env.get("PYTHONPATH", "").split(os.pathsep) if d]
        env["PYTHONPATH"] = os.pathsep.join([os.path.abspath(src)] + rest)
    p = subprocess.run(list(cmd), stdout=subprocess.PIPE, text=True, check=True, env=env)
    return json.loads(p.stdout.strip().splitlines()[-1])


def print_table(runs: Mapping[str, Sequence[Mapping[str, Any]]],
                rows: Sequence[tuple[str, Callable[[Mapping[str, Any]], str]]]) -> None:
    """The runs side by side: a column per label, a row per ``(name, cell)``, the rounds' cells
    joined with ``;``."""
    print("| | " + " | ".join(runs) + " |")
    print("|---" * (len(runs) + 1) + "|")
    for name, cell in rows:
        print(f"| {name} | " + " | ".join("; ".join(cell(f) for f in fs) for fs in runs.values()) + " |")
