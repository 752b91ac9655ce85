"""The one switch between the compiled (numba) kernels and their numpy reference paths.

`SYNTHHANDS_COMPOSITOR_KERNEL=numba` (the default) or `numpy`, read at every call (`enabled`), so
a test or a benchmark can switch within one process. It selects the compositor's kernels
(`generator.compositing._kernel`), the sensor model's and the layers' finiteness check
(`generator.dataset._finite`); it lives here, on the ground floor, so that the data contract can
read it without importing the compositor (or numba).
"""

from __future__ import annotations

import os

ENV = "SYNTHHANDS_COMPOSITOR_KERNEL"
"""Environment variable that selects the path: `numba` (default) or `numpy`."""


_READ: dict[str | None, bool] = {}  # the variable's raw values seen -> the path they select


def enabled() -> bool:
    """True when the compiled kernels run (`SYNTHHANDS_COMPOSITOR_KERNEL`, default numba). A
    composite asks about 40 times: the parse of each raw value is kept."""
    raw = os.environ.get(ENV)
    if raw in _READ:
        return _READ[raw]
    value = ("numba" if raw is None else raw).strip().lower()
    if value not in ("numba", "numpy"):
        raise ValueError(f"{ENV}={value!r}: expected 'numba' or 'numpy'")
    _READ[raw] = value == "numba"
    return _READ[raw]
