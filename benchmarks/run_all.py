"""Run every benchmarks/bench_*.py and print one table of the figures they report.

A benchmark prints whatever it likes, plus lines `FIGURE <name> <value> <unit>`; this runner
collects those into a table. A figure with a target says so in its unit, `... (target >= 90 %)` or
`(target <= 4.5)`; the table prints the target beside the figure and whether it is met.
`make bench` calls it; pass names to run a subset (`python benchmarks/run_all.py fit render`) and
`--full` to ask each script for its full run (by default scripts get `--quick`, sized to finish
in a few minutes on 2 cores).
"""

from __future__ import annotations

import re
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent


TARGET = re.compile(r"\s*\(target (>=|<=) ([-\d.]+)[^)]*\)")


def split_target(value: str, unit: str) -> tuple[str, str, str]:
    """(unit without its target, the target as written, 'met' / 'MISSED' / '') of one figure."""
    m = TARGET.search(unit)
    if m is None:
        return unit, "", ""
    op, bound = m.group(1), float(m.group(2))
    try:
        met = float(value) >= bound if op == ">=" else float(value) <= bound
    except ValueError:
        return unit, "", ""
    return (unit[: m.start()] + unit[m.end() :]).strip(), f"{op} {m.group(2)}", "met" if met else "MISSED"


def main(argv: list[str]) -> int:
    full = "--full" in argv
    wanted = [a for a in argv if not a.startswith("--")]
    scripts = sorted(HERE.glob("bench_*.py"))
    if wanted:
        scripts = [s for s in scripts if s.stem.removeprefix("bench_") in wanted]
    rows: list[tuple[str, str, str, str]] = []
    failed = []
    for script in scripts:
        print(f"== {script.name}", flush=True)
        start = time.perf_counter()
        proc = subprocess.run(
            [sys.executable, str(script)] + ([] if full else ["--quick"]),
            cwd=HERE.parent,
            capture_output=True,
            text=True,
        )
        print(proc.stdout, end="")
        if proc.returncode != 0:
            print(proc.stderr, end="", file=sys.stderr)
            failed.append(script.name)
        for line in proc.stdout.splitlines():
            parts = line.split()
            if len(parts) >= 3 and parts[0] == "FIGURE":
                rows.append((script.stem.removeprefix("bench_"), parts[1], parts[2], " ".join(parts[3:])))
        print(f"   ({time.perf_counter() - start:.0f} s)\n", flush=True)
    if rows:
        rows = [(*r[:3], *split_target(r[2], r[3])) for r in rows]
        head = ("bench", "figure", "value", "unit", "target", "")
        w = [max(len(r[i]) for r in [head, *rows]) for i in range(5)]
        for r in [head, *rows]:
            print(f"{r[0]:<{w[0]}}  {r[1]:<{w[1]}}  {r[2]:>{w[2]}}  {r[3]:<{w[3]}}  {r[4]:<{w[4]}}  {r[5]}")
    if failed:
        print(f"\nfailed: {', '.join(failed)}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
