"""The one way the generator starts Blender: a job of `blender_scenes` in its own process.

Nothing imports `blender_scenes` (DESIGN.md 2): every render runs as a subprocess, isolated from
crashes and memory growth. `run_blender_job` starts

    python -m blender_scenes.MODULE ARGS...                      (the bpy wheel, the default)
    BLENDER -b --python-exit-code 1 -P blender_scenes/MODULE.py -- ARGS...   ($SYNTHHANDS_BLENDER)

with the same environment for every caller: the repository on PYTHONPATH, the caller's working
folder (so that a relative path in the job's arguments or its spec means what it means to the
caller: `synthhands build configs/demo.yaml --out data` from any folder), the test-only fault
injection removed (a kill meant for the build must not hit a
render). Threads are part of each job's input (`RenderSpec.threads`, the background job's
"threads"), decided by the caller. Output goes to a log file (kept) or is captured; a non-zero
exit or a timeout raises `BlenderJobError` with the job's last lines.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
BLENDER_ENV = "SYNTHHANDS_BLENDER"
"""Path of a Blender binary to use instead of the bpy wheel."""
FAULT_ENV = "SYNTHHANDS_FAULT"
"""The tests' fault injection of a build (`generator.pipeline.runner`); a job never inherits it."""
TAIL_LINES = 5


class BlenderJobError(RuntimeError):
    """A Blender job failed or timed out; the message names the job, its log and its last lines."""


def blender_command(module: str, args: list[str], blender: str | None = None) -> list[str]:
    """The command line of job `blender_scenes.{module}` (module docstring)."""
    blender = blender if blender is not None else os.environ.get(BLENDER_ENV, "")
    if blender:
        script = REPO / "blender_scenes" / f"{module}.py"
        return [blender, "-b", "--python-exit-code", "1", "-P", str(script), "--", *args]
    return [sys.executable, "-m", f"blender_scenes.{module}", *args]


def job_environment(base: dict | None = None) -> dict:
    env = {k: v for k, v in (os.environ if base is None else base).items() if k != FAULT_ENV}
    env["PYTHONPATH"] = str(REPO) + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
    return env


def run_blender_job(
    module: str,
    args: list[str],
    *,
    what: str,
    log: str | Path | None = None,
    timeout: float | None = None,
    env: dict | None = None,
) -> str:
    """Run one Blender job; returns its output (stdout and stderr together).

    what: names the job in errors ("render job for s000003"); log: file that keeps the output
    (created with its folder), else the output is captured in memory; env: variables to add.
    """
    cmd = blender_command(module, [str(a) for a in args])
    env = {**job_environment(), **(env or {})}
    if log is not None:
        log = Path(log)
        log.parent.mkdir(parents=True, exist_ok=True)
        out = open(log, "w")  # noqa: SIM115 - closed below, also on a timeout
    else:
        out = tempfile.TemporaryFile("w+")
    try:
        try:
            proc = subprocess.run(
                cmd, env=env, stdout=out, stderr=subprocess.STDOUT, text=True, timeout=timeout
            )
        except subprocess.TimeoutExpired:
            raise BlenderJobError(
                f"{what} ran past {timeout} s and was stopped" + (f", log {log}" if log else "")
            ) from None
        out.flush()
        text = Path(log).read_text(errors="replace") if log is not None else _read_back(out)
    finally:
        out.close()
    if proc.returncode != 0:
        tail = " | ".join(text.strip().splitlines()[-TAIL_LINES:])
        where = f", log {log}" if log is not None else ""
        raise BlenderJobError(f"{what} failed (exit {proc.returncode}){where}: {tail}")
    return text


def _read_back(f) -> str:
    f.seek(0)
    return f.read()


def run_render_job(spec_path: str | Path, extra=(), *, what: str | None = None, **kw) -> str:
    """`blender_scenes.render_job SPEC [extra...]` (its docstring gives the outputs and extra flags);
    keyword arguments as `run_blender_job`."""
    return run_blender_job(
        "render_job", [str(spec_path), *extra], what=what or f"render job {spec_path}", **kw
    )
