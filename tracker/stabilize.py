"""Root stabilisation (paper Sec. 4.1): keep HALNet's root from jumping to a spurious maximum.

A maximum is uncertain when its value is below `uncertain_peak` AND it lies further than
`jump_px` from the previous root. Then the root moves on from the previous one along the last
confident direction, by a step that fades with every uncertain frame:

    phi_t = phi_{t-1} + decay^k (phi_{c-1} - phi_{c-2}) / ||phi_{c-1} - phi_{c-2}||

with phi_{c-1}, phi_{c-2} the last two confident maxima and k the frames since the last
confident one. With fewer than two confident maxima, or when they coincide, the root stays
where it was. Pixels are at the network frame; `scale` = frame width / 320 scales jump and step.
"""

from __future__ import annotations

import numpy as np

from tracker.config import RootConfig


class RootStabilizer:
    def __init__(self, config: RootConfig | None = None, scale: float = 1.0):
        self.config = config or RootConfig()
        self.scale = float(scale)
        self.reset()

    def reset(self) -> None:
        self.previous: np.ndarray | None = None
        self.confident: list[np.ndarray] = []
        self.since_confident = 0

    def step(self, uv, peak: float) -> tuple[np.ndarray, bool]:
        """(u, v) maximum and its value -> (stabilised (u, v) float64, confident)."""
        uv = np.asarray(uv, dtype=np.float64)
        c = self.config
        uncertain = (
            self.previous is not None
            and peak < c.uncertain_peak
            and np.linalg.norm(uv - self.previous) > c.jump_px * self.scale
        )
        if not uncertain:
            self.previous = uv
            self.confident = (self.confident + [uv])[-2:]
            self.since_confident = 0
            return uv, True
        self.since_confident += 1
        out = self.previous.copy()
        if len(self.confident) == 2:
            d = self.confident[1] - self.confident[0]
            n = float(np.linalg.norm(d))
            if n > 1e-9:
                out = out + c.decay**self.since_confident * self.scale * d / n
        self.previous = out
        return out, False
