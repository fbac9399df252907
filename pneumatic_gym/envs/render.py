"""Rendering: a cylinder drawing (chambers coloured by pressure, rod, reference marker) above
a plot of the last half second. Matplotlib with persistent artists; in "rgb_array" mode the
static parts (axes, ticks, legend) are drawn once and each frame restores that background and
draws only the moving artists (blitting); the text labels are static and only the numbers are
redrawn: about 4 ms a frame on this machine instead of ~20 ms for a full redraw."""

from __future__ import annotations

from collections import deque
from typing import Any

import numpy as np

from .. import layout as L

RENDER_FPS = 50.0
"""Target rate of drawn frames [1/s of simulated time]: the env draws every
k = round(1 / (RENDER_FPS control_dt_s)) steps."""
RENDER_MODES = ("human", "rgb_array", "rgb_array_list")
"""Render modes of the single env (the batched env renders "rgb_array")."""


def frame_rate(control_dt_s: float) -> tuple[int, float]:
    """(k, fps): a frame every k control steps plays in real time at fps = 1 / (k control_dt_s)."""
    k = max(1, int(round(1.0 / (RENDER_FPS * control_dt_s))))
    return k, 1.0 / (k * control_dt_s)


def video_fps(render_mode: str | None, control_dt_s: float) -> float:
    """``metadata["render_fps"]``: the frames a recorder gets per simulated second.

    Gymnasium's ``RecordVideo``, SB3's ``VecVideoRecorder`` (so rl_zoo3's ``record_video``)
    and the vector ``HumanRendering`` call ``render()`` once per step in "rgb_array" mode, so
    the video is real time at 1 / control_dt_s (the frame is redrawn only every k steps, see
    :class:`FrameCache`). "rgb_array_list" and "human" produce a frame every k steps.
    """
    return 1.0 / control_dt_s if render_mode == "rgb_array" else frame_rate(control_dt_s)[1]


class FrameCache:
    """The "rgb_array" frame of one env row, redrawn every ``every`` steps and at a new episode.

    A recorder takes a frame per step; drawing one costs some milliseconds, a step some
    microseconds. In between redraws ``get`` returns the same read-only array, so the
    recorder's list holds one array per ``every`` frames (a 2 s episode: 101, not 2001).
    """

    def __init__(self, every: int):
        self.every = every
        self.frame: np.ndarray | None = None
        self.age = 0

    def reset(self) -> None:
        self.frame = None

    def tick(self) -> None:
        self.age += 1

    def get(self, draw) -> np.ndarray:
        if self.frame is None or self.age >= self.every:
            frame = draw()
            frame.flags.writeable = False  # shared by the frames until the next redraw
            self.frame, self.age = frame, 0
        return self.frame


HISTORY_S = 0.5
ROD_LENGTH = 2.2  # drawn rod length in half-strokes: the tip always leaves the barrel
MARK_HALF_HEIGHT = 1.2
"""Reference marker and contact wall reach this far above and below the axis (the barrel: 1.05)."""
TEXT_Y = 1.3
"""Bottom of the status text: above the marker and the wall, which sweep the whole width."""


class Trace:
    """The last HISTORY_S of x [m], ref [SI], force [N], p1, p2 [Pa] for the plot."""

    def __init__(self, dt_s: float):
        n = max(2, int(round(HISTORY_S / dt_s)))
        self.dt_s = dt_s
        self.rows: deque[tuple[float, ...]] = deque(maxlen=n)

    def push(self, x, ref, force, p1, p2):
        self.rows.append((x, ref, force, p1, p2))

    def array(self) -> np.ndarray:
        return np.asarray(self.rows)


class Renderer:
    def __init__(self, spec, mode: str):
        if mode == "rgb_array":
            from matplotlib.backends.backend_agg import FigureCanvasAgg
            from matplotlib.figure import Figure

            self.fig = Figure(figsize=(6.4, 4.8), dpi=75)
            FigureCanvasAgg(self.fig)
        else:
            import matplotlib.pyplot as plt

            # on a non-interactive backend (headless, Agg) the window simply does not appear
            plt.ion()
            self.fig = plt.figure(figsize=(6.4, 4.8))
        self.mode = mode
        self.spec = spec
        nom = spec.nominal_params
        self.half = 0.5 * nom.stroke_m
        self.p_top = 1.2 * nom.supply_pressure_pa
        self.p_atm = nom.ambient_pressure_pa
        self.force = spec.task == "force"
        self._build()
        self._dynamic = (
            [self.ch1, self.ch2, self.piston, self.rod]
            + ([self.wall] if self.force else [])
            + [self.ref_mark, self.txt, self.l_y, self.l_r]
        )
        self._background = None
        if mode == "rgb_array":
            for a in self._dynamic:
                a.set_animated(True)

    def _build(self):
        from matplotlib.patches import Rectangle

        h = self.half
        ax = self.ax_cyl = self.fig.add_axes([0.06, 0.62, 0.9, 0.33])
        ax.set_xlim(-h * 1.15, h * 3.4)
        ax.set_ylim(-1.6, 1.6)
        ax.set_axis_off()
        ax.add_patch(Rectangle((-h * 1.05, -1.05), 2.1 * h, 2.1, fill=False, lw=2))  # barrel
        self.ch1 = ax.add_patch(Rectangle((-h, -1), h, 2, color="C0"))
        self.ch2 = ax.add_patch(Rectangle((0, -1), h, 2, color="C0"))
        self.piston = ax.add_patch(Rectangle((-0.03 * h, -1), 0.06 * h, 2, color="0.2"))
        self.rod = ax.add_patch(Rectangle((0, -0.25), ROD_LENGTH * h, 0.5, color="0.5"))
        m = MARK_HALF_HEIGHT
        (self.ref_mark,) = ax.plot([0, 0], [-m, m], "r-", lw=2, solid_capstyle="butt")
        if self.force:
            self.wall = ax.add_patch(Rectangle((0, -m), 0.12 * h, 2 * m, color="C2", alpha=0.6))
        # the labels are static (drawn once into the background); only the numbers are redrawn:
        # glyph rendering is most of a frame's cost
        self.label = ax.text(-h * 1.1, TEXT_Y, "p1/p2, x, v:", fontsize=9, va="bottom")
        self.txt = ax.text(-h * 0.45, TEXT_Y, "", fontsize=9, va="bottom")
        ax2 = self.ax_hist = self.fig.add_axes([0.12, 0.1, 0.84, 0.44])
        (self.l_y,) = ax2.plot([], [], "C0-", label="force [N]" if self.force else "x [mm]")
        (self.l_r,) = ax2.plot([], [], "r--", label="reference")
        ax2.set_xlim(-HISTORY_S, 0)
        ax2.set_xlabel("t − now [s]")
        ax2.legend(loc="upper left", fontsize=8)
        if self.force:
            ax2.set_ylim(-2, self.spec.force_range_n[1] * 1.3)
        else:
            ax2.set_ylim(-h * 1100, h * 1100)

    def _colour(self, p):
        u = float(np.clip((p - self.p_atm) / (self.p_top - self.p_atm), 0, 1))
        return (u, 0.3 * (1 - u), 1 - u)

    def draw(self, state, trace: Trace, params):
        h = self.half
        x = state[L.X]
        self.ch1.set_width(h + x)
        self.ch2.set_x(x)
        self.ch2.set_width(h - x)
        self.ch1.set_color(self._colour(state[L.P1]))
        self.ch2.set_color(self._colour(state[L.P2]))
        self.piston.set_x(x - 0.03 * h)
        self.rod.set_x(x)
        rows = trace.array()
        ref = rows[-1, 1]
        if self.force:
            xc = params.contact_position_m + ROD_LENGTH * h  # wall sits at the rod tip's contact point
            self.wall.set_x(xc)
            self.ref_mark.set_xdata([xc, xc])
            y, r = rows[:, 2], rows[:, 1]
        else:
            self.ref_mark.set_xdata([ref, ref])
            y, r = rows[:, 0] * 1e3, rows[:, 1] * 1e3
        t = (np.arange(len(rows)) - (len(rows) - 1)) * trace.dt_s
        self.l_y.set_data(t, y)
        self.l_r.set_data(t, r)
        self.txt.set_text(f"{state[L.P1] / 1e5:.2f}/{state[L.P2] / 1e5:.2f} bar {x * 1e3:.1f} mm {state[L.V]:.2f} m/s")
        canvas: Any = self.fig.canvas  # Agg canvas: blitting and buffer_rgba
        if self.mode == "human":
            canvas.draw()
            canvas.flush_events()
            return None
        if self._background is None:  # animated artists are left out of a full draw
            canvas.draw()
            self._background = canvas.copy_from_bbox(self.fig.bbox)
        canvas.restore_region(self._background)
        for a in self._dynamic:
            a.axes.draw_artist(a)
        return np.asarray(canvas.buffer_rgba())[..., :3].copy()

    def close(self):
        if self.mode == "human":
            import matplotlib.pyplot as plt

            plt.close(self.fig)
        self.fig = None
