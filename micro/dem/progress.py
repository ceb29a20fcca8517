"""Progress display: a tqdm bar over steps with simulated time, steps/s and stress readings.

``enabled=False`` (quiet mode) makes every call a no-op.
"""

from __future__ import annotations

import time


class Progress:
    def __init__(self, steps: int, dt: float, enabled: bool = True):
        self.enabled = enabled
        self.dt = dt
        self.bar = None
        self.t0 = time.perf_counter()
        self.done = 0
        if enabled:
            from tqdm import tqdm
            self.bar = tqdm(total=steps, unit="step", dynamic_ncols=True)

    def update(self, steps: int, row: dict | None) -> None:
        if self.bar is None:
            return
        self.done += steps
        self.bar.update(steps)
        if row is not None:
            rate = self.done / max(time.perf_counter() - self.t0, 1e-9)
            info = {"t": f"{row['time']:.3e}s", "steps/s": f"{rate:.3g}"}
            for key in ("stress_yy", "stress_xy", "wall1_normal_stress", "wall1_shear_stress"):
                if key in row:
                    info[key.replace("_stress", "")] = f"{row[key]:.3g}Pa"
            self.bar.set_postfix(info, refresh=False)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
