"""Render once, composite many: render layers -> augmented SR300 samples.

compositor.py   `composite(layers, seed=, bank=)`: textures, skin, background, sensor model
bank.py         the augmentation bank (textures, skins, RGB-D backgrounds), cached
labels.py       labels read off pixels (joint visibility)
_kernel.py      compiled (numba) per-pixel loops; `SYNTHHANDS_COMPOSITOR_KERNEL=numba|numpy`
synthetic.py    numpy ray-cast render layers and banks (demos, tests, benchmarks without Blender)
sheet.py        contact sheets of composites
cli.py          `synthhands composite`
"""
