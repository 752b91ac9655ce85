"""The one switch between the compiled (numba) kernels and their numpy reference paths.

`SYNTHHANDS_COMPOSITOR_KERNEL=numba` (the default) or `numpy`, read at every call (`enabled`;
once per composite: `pinned`), so a test or a benchmark can switch within one process. It
selects the compositor's kernels (`generator.compositing._kernel`), the sensor model's and the
layers' finiteness check (`generator.dataset._finite`); it lives here, on the ground floor, so
that the data contract can read it without importing the compositor (or numba).
"""

from __future__ import annotations

import contextlib
import contextvars
import os

ENV = "SYNTHHANDS_COMPOSITOR_KERNEL"
"""Environment variable that selects the path: `numba` (default) or `numpy`."""


_PINNED: contextvars.ContextVar[bool | None] = contextvars.ContextVar("synthhands_kernel", default=None)


def enabled() -> bool:
    """True when the compiled kernels run (`SYNTHHANDS_COMPOSITOR_KERNEL`, default numba); inside
    `pinned()`, what the variable said on entry."""
    pin = _PINNED.get()
    return _read() if pin is None else pin


def _read() -> bool:
    value = os.environ.get(ENV, "numba").strip().lower()
    if value not in ("numba", "numpy"):
        raise ValueError(f"{ENV}={value!r}: expected 'numba' or 'numpy'")
    return value == "numba"


@contextlib.contextmanager
def pinned():
    """Read the variable once for a block (a composite asks about 40 times; each read of the
    environment costs 2-3 us, an unset variable more: a KeyError inside `os.environ.get`). Per
    thread (a context variable); nested blocks keep the outer one's value."""
    if _PINNED.get() is not None:
        yield
        return
    token = _PINNED.set(_read())
    try:
        yield
    finally:
        _PINNED.reset(token)
