"""Orchestration of data set builds, and the tools over finished data sets.

config.py           `BuildConfig`: what `synthhands build CONFIG` makes
plan.py             a scene index -> its sampled parameters (seeded)
annotate.py         the annotation of a rendered sample (the build's one producer)
runner.py           one shard task: scenes -> render job -> composites -> shard
executors.py        run shard tasks locally, on Ray or on Slurm, with retries
build.py            `synthhands build`
validate.py, preview.py, stats.py, export_synthhands.py, export_usd.py: the data set CLIs
"""
