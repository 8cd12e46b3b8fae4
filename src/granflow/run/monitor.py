"""Watching a LIGGGHTS run as it goes: its progress, and a watchdog that stops a blow-up.

Both read the thermo lines LIGGGHTS prints (``step atoms ke v2max zmax zmin [cpu]``).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Callable

from granflow.engine.liggghts_run import LiggghtsError
from granflow.model.scene import G, Scene
from granflow.reduce.scaling import velocity_scale


@dataclass
class Progress:
    """Prints the run's progress at most every ``every`` seconds of wall time.

    Rates come from LIGGGHTS' own clock when the thermo line carries it (``cpu``: loop
    seconds of the current ``run`` command, reset by each one), so that output arriving in
    bursts through a pipe cannot distort them; else from the arrival times of the lines.
    """

    label: str
    log: Callable[[str], None]
    scene: Scene
    every: float = 30.0
    step0: int | None = None
    wall0: float = field(default_factory=time.monotonic)
    last_print: float = 0.0
    target_time: float = 0.0
    t_offset: float = 0.0
    stage: str = ""
    last_step: int = 0
    #: LIGGGHTS loop seconds of the stage's finished run commands, and the last cpu value
    loop_base: float = 0.0
    last_cpu: float = 0.0

    def start(self, stage: str, t_offset: float, target_time: float) -> None:
        self.stage, self.t_offset, self.target_time = stage, t_offset, target_time
        self.step0 = None
        self.wall0 = time.monotonic()
        self.loop_base = self.last_cpu = 0.0

    def thermo(self, step: int, cpu: float | None = None) -> None:
        if cpu is not None:
            if cpu < self.last_cpu:  # a new run command restarts LIGGGHTS' loop clock
                self.loop_base += self.last_cpu
            self.last_cpu = cpu
        if self.step0 is None:  # rates count from the first thermo line, after start-up
            self.step0 = step
            self.wall0 = time.monotonic()
            self.loop0 = self.loop_base + (cpu or 0.0)
            return
        self.last_step = step
        now = time.monotonic()
        if now - self.last_print < self.every:
            return
        self.last_print = now
        done = step - self.step0
        if cpu is not None:
            elapsed = self.loop_base + cpu - self.loop0
        else:
            elapsed = now - self.wall0
        t_sim = self.t_offset + done * self.scene.dt
        head = (f"[{self.label}] {self.stage}: t = {t_sim:.3f} s of at most "
                f"{self.target_time:.3f} s simulated, ")
        if done <= 0 or elapsed <= 0.0:  # no step measured yet: no rate, so no time left
            self.log(head + "no step measured yet")
            return
        rate = done / elapsed
        left = max(self.target_time - t_sim, 0.0) / self.scene.dt / rate
        self.log(head + f"{rate:,.0f} steps/s, time left <= {left:,.0f} s")


class Watchdog:
    """Reads LIGGGHTS thermo lines; stops a run whose beads blow up or escape."""

    def __init__(self, scene: Scene, progress: Progress):
        vib = scene.vibration
        # faster than free fall over the whole run is numerical, not physical
        self.v_limit = (G * max(scene.timing.max_time, 1.0) + 10 * vib.amplitude * vib.omega
                        + 10 * velocity_scale(scene.d))
        self.z_low = -0.5 * scene.d
        self.progress = progress

    def __call__(self, line: str) -> None:
        parts = line.split()  # step atoms ke v2max zmax zmin [cpu]
        if len(parts) not in (6, 7):
            return
        try:
            step, _atoms = int(parts[0]), int(parts[1])
            _ke, v2max, zmax, zmin = (float(p) for p in parts[2:6])
            cpu = float(parts[6]) if len(parts) == 7 else None
        except ValueError:
            return
        if not all(math.isfinite(v) for v in (v2max, zmax, zmin)):
            raise LiggghtsError(f"non-finite bead state at step {step} (NaN or inf)")
        if math.sqrt(max(v2max, 0.0)) > self.v_limit:
            raise LiggghtsError(
                f"energy blow-up at step {step}: a bead moves at {math.sqrt(v2max):.3g} m/s, "
                f"above the physical limit {self.v_limit:.3g} m/s; the time step is "
                "probably unstable")
        if zmin < self.z_low:
            raise LiggghtsError(f"beads escaped through the floor at step {step}: "
                                f"z_min = {zmin:.3g} m")
        self.progress.thermo(step, cpu)
