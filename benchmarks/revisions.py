"""An older revision of this repository as a code tree, for the benchmarks' `--against REV`."""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
MANIFEST = "assets_manifest.yaml"


def export(rev: str, dest: Path, paths: tuple[str, ...] = ()) -> Path:
    """Git revision `rev` (only `paths` when given, and the asset manifest at its root: the
    generator's asset store reads it there) extracted into `dest` (created); returns it."""
    dest.mkdir(parents=True, exist_ok=True)
    if paths and MANIFEST not in paths and _in_revision(rev, MANIFEST):
        paths = (*paths, MANIFEST)
    archive = subprocess.run(["git", "archive", rev, *paths], cwd=REPO, capture_output=True, check=True)
    subprocess.run(["tar", "-x", "-C", str(dest)], input=archive.stdout, check=True)
    return dest


def _in_revision(rev: str, path: str) -> bool:
    found = subprocess.run(["git", "cat-file", "-e", f"{rev}:{path}"], cwd=REPO, capture_output=True)
    return found.returncode == 0


def require_tree(tree: str, *modules) -> None:
    """Exit unless every module (a package object) was imported from the code tree `tree`: a
    `--against` worker must measure the revision it was started for, not this checkout."""
    for module in modules:
        if not Path(module.__file__).resolve().is_relative_to(Path(tree).resolve()):
            raise SystemExit(f"worker for {tree} imported {module.__name__} from {module.__file__}")


def side_by_side_cpus(round_index: int) -> tuple[int, int] | None:
    """The CPUs of two processes timed side by side in round `round_index`: this process's first
    two, the order swapped on odd rounds, so that both meet the same host load and each CPU as
    often (an even number of rounds). None with fewer than two CPUs."""
    cores = sorted(os.sched_getaffinity(0))[:2]
    if len(cores) < 2:
        return None
    return (cores[0], cores[1]) if round_index % 2 == 0 else (cores[1], cores[0])


def pin_side_by_side(pids: list[int], round_index: int) -> bool:
    """Pin two running processes (`pids`) to `side_by_side_cpus(round_index)`, one each. False,
    and nothing pinned, with fewer than two CPUs: the caller then times them one at a time."""
    cpus = side_by_side_cpus(round_index)
    if cpus is None or len(pids) != 2:
        return False
    for pid, cpu in zip(pids, cpus):
        os.sched_setaffinity(pid, {cpu})
    return True


def one_round(names: list, ask, answer, side_by_side: bool) -> None:
    """One round of requests to `--against` workers, in the order of `names`: ask(name) sends a
    worker its request, answer(name) reads its reply. Side by side, every worker is asked before
    any answer is read, so that they run at the same time; else one after another."""
    if side_by_side:
        for name in names:
            ask(name)
        for name in names:
            answer(name)
        return
    for name in names:
        ask(name)
        answer(name)
