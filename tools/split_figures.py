"""Cut the documentation's wide multi-panel figures into pieces that are readable at page width.

    python -m tools.split_figures      # rewrite docs/figures/*_<agent>.png from the wide PNGs

The benchmark's trace figure (one column per controller) becomes one PNG per controller; the
robustness map (one heat map per controller in a row, and a colour bar) is laid out again in
two columns. The pixels are the figures' own: columns are cut where the background is white.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

FIGURES = Path(__file__).resolve().parents[1] / "docs" / "figures"
AGENTS = ("pid", "cascade", "ppo_position", "ppo_residual_position", "sac_residual_position")


def column_breaks(img: np.ndarray, min_gap: int = 6) -> list[tuple[int, int]]:
    """(start, end) of the runs of all-white pixel columns at least ``min_gap`` wide."""
    white: list[bool] = np.asarray((img[..., :3] > 0.99).all(axis=2).all(axis=0)).tolist()
    runs, start = [], None
    for i, w in enumerate(white):
        if w and start is None:
            start = i
        elif not w and start is not None:
            if i - start >= min_gap:
                runs.append((start, i))
            start = None
    if start is not None and len(white) - start >= min_gap:
        runs.append((start, len(white)))
    return runs


def panels(img: np.ndarray, n: int) -> list[np.ndarray]:
    """The n panels of a row of plots, cut in the middle of the n - 1 widest inner white gaps
    (narrower gaps sit between tick labels and axes)."""
    inner = [(a, b) for a, b in column_breaks(img) if a > 0 and b < img.shape[1]]
    if len(inner) < n - 1:
        raise ValueError(f"found {len(inner) + 1} panels, expected {n}")
    widest = sorted(inner, key=lambda g: g[1] - g[0], reverse=True)[: n - 1]
    edges = [0, *sorted((a + b) // 2 for a, b in widest), img.shape[1]]
    return [img[:, edges[i] : edges[i + 1]] for i in range(n)]


def grid(pieces: list[np.ndarray], ncols: int) -> np.ndarray:
    """Pieces laid out row by row on a white canvas, each cell as large as the largest piece."""
    h = max(p.shape[0] for p in pieces)
    w = max(p.shape[1] for p in pieces)
    rows = -(-len(pieces) // ncols)
    canvas = np.ones((rows * h, ncols * w, pieces[0].shape[2]), dtype=pieces[0].dtype)
    for k, p in enumerate(pieces):
        r, c = divmod(k, ncols)
        y, x = r * h + (h - p.shape[0]) // 2, c * w + (w - p.shape[1]) // 2
        canvas[y : y + p.shape[0], x : x + p.shape[1]] = p
    return canvas


def split_trace(src: Path, out_dir: Path) -> list[Path]:
    """benchmark_trace_sine_hard.png -> benchmark_trace_sine_hard_<agent>.png, one per column."""
    import matplotlib.image as mpimg

    img = mpimg.imread(src)
    written = []
    for agent, piece in zip(AGENTS, panels(img, len(AGENTS))):
        path = out_dir / f"{src.stem}_{agent}.png"
        mpimg.imsave(path, piece)
        written.append(path)
    return written


def regrid_map(src: Path, out: Path) -> Path:
    """robustness_shipped_rmse.png (5 heat maps and a colour bar in a row) -> two columns."""
    import matplotlib.image as mpimg

    img = mpimg.imread(src)
    gaps = [g for g in column_breaks(img) if g[0] > 0 and g[1] < img.shape[1]]
    widest = max(gaps, key=lambda g: g[1] - g[0])  # between the last heat map and the colour bar
    maps = panels(img[:, : widest[0]], len(AGENTS))
    bar = img[:, widest[1] - 10 :]
    mpimg.imsave(out, grid([*maps, bar], ncols=2))
    return out


@dataclass
class Args:
    """Cut the wide benchmark figures for the docs' page width."""

    figures: str | None = None
    """figures folder (default: the checkout's docs/figures)"""


def main(argv: list[str] | None = None) -> int:
    from pneumatic_gym import cli

    args = cli.parse(Args, argv, description=__doc__, prog="python -m tools.split_figures")
    figures = Path(args.figures) if args.figures else FIGURES
    for path in split_trace(figures / "benchmark_trace_sine_hard.png", figures):
        print(path)
    print(regrid_map(figures / "robustness_shipped_rmse.png", figures / "robustness_shipped_rmse_grid.png"))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
