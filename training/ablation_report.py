"""The report of an ablation run (training/ablations.py): results.md, results.csv, the PCK plots.

Every row compares variants the paper compares, on our held-out test set (rows 6-8 of the paper
were on EgoDexter; here on our test set and test sequences, and on EgoDexter when given). A figure
is the mean over training seeds of the test-set mean, with the seeds' range; a difference counts
as "within noise" when it is smaller than the larger half-range of the two (with one seed there is
no range and the sign decides, said so).
"""

from __future__ import annotations

import csv
import shutil
from pathlib import Path

import numpy as np

PAPER_ORDER = "paper's ordering"


def _values(evals: list[dict], *keys) -> list[float]:
    out = []
    for m in evals:
        v = m
        for k in keys:
            v = v.get(k) if isinstance(v, dict) else None
            if v is None:
                break
        if isinstance(v, int | float):
            out.append(float(v))
    return out


def _fig(values: list[float], unit: str) -> str:
    if not values:
        return "-"
    m = float(np.mean(values))
    if len(values) == 1:
        return f"{m:.2f} {unit}"
    return f"{m:.2f} {unit} ({min(values):.2f}-{max(values):.2f})"


def _verdict(better: list[float], worse: list[float], lower_is_better: bool = True) -> str:
    """Whether `better` beats `worse` (the paper's claim) on our figures."""
    if not better or not worse:
        return "not measured"
    a, b = float(np.mean(better)), float(np.mean(worse))
    noise = max((max(v) - min(v)) / 2 for v in (better, worse))
    d = (b - a) if lower_is_better else (a - b)
    note = "" if len(better) > 1 and len(worse) > 1 else " (one seed: no spread)"
    if len(better) > 1 and abs(d) <= noise:
        return "within noise"
    return ("holds" if d > 0 else "does not hold") + note


def _tracking(evals: list[dict], setting: str) -> list[float]:
    """Fingertip 3D error (mm) of one fit setting of `eval-tracker --ablation` runs, per seed."""
    out = []
    for m in evals:
        v = m.get(setting, {}).get("overall", {}).get("tips_3d_mm")
        if v is not None:
            out.append(float(v))
    return out


def _pair(n, experiment, paper, claimed, other, unit, labels=None) -> dict:
    """A row comparing two figures; the paper claims `claimed` beats (is lower than) `other`.
    labels: the order to print them in ("claimed first" by default)."""
    a, b = (claimed, other) if labels is None else labels
    return dict(
        n=n,
        experiment=experiment,
        ours=f"{_fig(a, unit)} vs {_fig(b, unit)}",
        paper=paper,
        verdict=_verdict(claimed, other),
    )


def rows(evals: dict[str, list[dict]], timing: dict) -> list[dict]:
    """The table: experiment, figures (ours), paper, verdict."""

    def get(variant, *keys):
        return _values(evals.get(variant, []), *keys)

    def root(v):
        return get(v, "root_px", "mean")

    def tips(v, cond):
        return get(v, cond, "3d_tips_mm", "mean")

    trimmed, resnet = root("halnet"), root("halnet_resnet50")
    gt3, hl3 = get("jornet", "GT", "3d_all_mm", "mean"), get("jornet", "HL", "3d_all_mm", "mean")
    gt2, hl2 = get("jornet", "GT", "2d_all_px", "mean"), get("jornet", "HL", "2d_all_px", "mean")
    t = timing
    r = [
        dict(
            n=1,
            experiment="HALNet root error (test set)",
            paper="2.2 px (std 1.5 px)",
            verdict="-",
            ours=f"{_fig(trimmed, 'px')}, std {_fig(get('halnet', 'root_px', 'std'), 'px')}",
        ),
        _pair(
            2, "HALNet all-joint heatmaps vs root only", "2.2 vs 2.35 px", trimmed, root("halnet_root"), "px"
        ),
        _pair(
            3,
            "trimmed vs ResNet-50 trunk: accuracy",
            "2.2 vs 2.1 px (ResNet-50 marginally better)",
            resnet,
            trimmed,
            "px",
            labels=(trimmed, resnet),
        ),
        dict(
            n=3,
            experiment=f"trimmed vs ResNet-50 trunk: forward time ({t.get('device', '?')})",
            ours=f"HALNet {t['halnet'][0]:.1f} vs {t['halnet'][1]:.1f} ms, "
            f"JORNet {t['jornet'][0]:.1f} vs {t['jornet'][1]:.1f} ms",
            paper="HALNet 10 vs 18 ms, JORNet 6 vs 11 ms (Titan X)",
            verdict=_verdict([t["halnet"][0]], [t["halnet"][1]]),
        ),
        _pair(
            4,
            "JORNet all joints vs light (fingertips 3D, GT crops)",
            "full better (figure)",
            tips("jornet", "GT"),
            tips("jornet_light", "GT"),
            "mm",
        ),
        _pair(
            5, "JORNet on GT vs HALNet crops (all joints, 3D)", "GT better, not substantially", gt3, hl3, "mm"
        ),
        _pair(
            5,
            "JORNet on GT vs HALNet crops (all joints, 2D)",
            "HL marginally better",
            hl2,
            gt2,
            "px",
            labels=(gt2, hl2),
        ),
        _pair(
            6,
            "two-step (HALNet + JORNet) vs single CNN (fingertips 3D)",
            "two-step better (EgoDexter, figure)",
            tips("jornet", "HL"),
            tips("single_cnn", "full frame"),
            "mm",
        ),
        _pair(7, "RGB-D vs depth only: HALNet root", "RGB-D better", trimmed, root("halnet_depth"), "px"),
        _pair(
            7,
            "RGB-D vs depth only: two-step fingertips 3D",
            "RGB-D better (EgoDexter, figure)",
            tips("jornet", "HL"),
            tips("jornet_depth", "HL"),
            "mm",
        ),
    ]
    for key, where in (("tracking", "test sequences"), ("tracking_egodexter", "EgoDexter")):
        runs = evals.get(key)
        if not runs:
            continue
        raw, f3, f2, full = (
            _tracking(runs, s) for s in ("no fit (raw)", "3D fit (si)", "2D fit (si)", "2D+3D fit (si)")
        )
        r.append(
            dict(
                n=8,
                experiment=f"tracking, fingertips 3D ({where}): raw / 3D / 2D / 2D+3D fit",
                ours=" / ".join(_fig(v, "mm") for v in (raw, f3, f2, full)),
                paper="2D fails, 3D close to raw, 2D+3D best (32.6 mm on EgoDexter)",
                verdict=f"2D+3D vs raw: {_verdict(full, raw)}; 2D worst: {_verdict(f3, f2)}",
            )
        )
    return r


def _duration(seconds: float) -> str:
    return f"{seconds:.0f} s" if seconds < 120 else f"{seconds / 60:.1f} min"


def write_report(cfg, out: Path, evals: dict, timing: dict, stages: dict) -> Path:
    report = Path(out) / "report"
    report.mkdir(parents=True, exist_ok=True)
    table = rows(evals, timing)
    lines = [f"# Ablations, scale `{cfg.scale}`", ""]
    if cfg.meaningless:
        lines += [
            "**The figures of this scale are meaningless** (a few iterations on a few samples): it",
            "checks that every row runs, not what the rows say.",
            "",
        ]
    lines += [
        f"Training seeds: {', '.join(map(str, cfg.seeds))}. A figure is the mean over seeds of the test-set "
        'mean, with the seeds\' range in brackets; "within noise" when a difference is smaller than '
        "that range.",
        "",
        "| # | experiment | ours | paper | paper's ordering |",
        "|---|---|---|---|---|",
    ]
    lines += [
        f"| {x['n']} | {x['experiment']} | {x['ours']} | {x['paper']} | {x['verdict']} |" for x in table
    ]
    total = sum(stages.values())
    lines += ["", f"Wall time: {_duration(total)} in all.", "", "| stage | wall time |", "|---|---|"]
    lines += [f"| {k} | {_duration(v)} |" for k, v in stages.items()]
    (report / "results.md").write_text("\n".join(lines) + "\n")
    with open(report / "results.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["row", "experiment", "ours", "paper", "verdict"])
        for x in table:
            w.writerow([x["n"], x["experiment"], x["ours"], x["paper"], x["verdict"]])
    for png in sorted((Path(out) / "eval").glob("*/*.png")):
        shutil.copy(png, report / f"{png.parent.name}_{png.name}")
    return report / "results.md"
