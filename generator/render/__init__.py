"""Rendering a scene spec with headless Blender, from the generator's side.

    launcher.py   the one way Blender jobs are started (subprocess, environment, errors)
    exr.py        the render job's EXRs -> numpy layers (`generator.dataset.layers`), previews
    demo.py       the demo scene (tests, benchmarks, `synthhands render --demo`)
    cli.py        `synthhands render`
The job itself lives in `blender_scenes/` (it runs inside Blender).
"""
