"""Which groups of figures can be met together: evidence from the calibration archive.

A group's distance is the largest normalized distance of its figures (<= 1: all inside
their bands). For each pair of groups, the best max(d_A, d_B) over every evaluated
parameter set says whether any set met both; a value well above both groups' individual
bests marks a trade-off, whose Pareto front is listed.
"""

from __future__ import annotations

import numpy as np

GROUPS: dict[str, tuple[str, ...]] = {
    "speeds": ("speed_a", "speed_b", "speed_c", "speed_d"),
    "dead_time": ("dead_a", "dead_b", "dead_c", "dead_d"),
    "onset": ("onset_a", "onset_b", "onset_c", "onset_d"),
    "drop_40ms": ("drop_frac_a", "drop_frac_c", "drop_time_a", "drop_time_c"),
    "stop_30ms": ("stop_e", "stop_f", "osc_e", "osc_f"),
    "bounds": ("bounds",),
    "hit_6MPa": ("p2_peak_h",),
    "amp_ratio": ("amp_ratio",),
    "final_pos": ("final_min", "final_ratio"),
    "hit_osc": ("hit_rev", "hit_rev_more"),
}


def group_distances(dist: np.ndarray, keys: list[str]) -> dict[str, np.ndarray]:
    """{group: float[n_evals]} from per-figure distances float[n_evals, n_figures]."""
    col = {k: i for i, k in enumerate(keys)}
    return {g: dist[:, [col[k] for k in ks]].max(axis=1) for g, ks in GROUPS.items()}


def pareto(a: np.ndarray, b: np.ndarray, n: int = 8) -> list[tuple[float, float]]:
    """Up to n non-dominated (a, b) points (both minimized), sorted by a, evenly thinned."""
    order = np.lexsort((b, a))
    front, best_b = [], np.inf
    for i in order:
        if b[i] < best_b:
            front.append((float(a[i]), float(b[i])))
            best_b = b[i]
    if len(front) > n:
        front = [front[int(round(j))] for j in np.linspace(0, len(front) - 1, n)]
    return front


def tradeoff(dist: np.ndarray, keys: list[str]) -> dict:
    """Individual bests, pairwise joint bests, the best all-at-once, and the worst pair's front."""
    g = group_distances(dist, keys)
    names = list(g)
    alone = {k: float(v.min()) for k, v in g.items()}
    joint = {a: {b: float(np.maximum(g[a], g[b]).min()) for b in names} for a in names}
    all_at_once = float(np.max(np.stack(list(g.values())), axis=0).min())
    # the pair whose joint best exceeds its members' individual bests the most
    worst = max(
        ((a, b) for i, a in enumerate(names) for b in names[i + 1 :]),
        key=lambda ab: joint[ab[0]][ab[1]] - max(alone[ab[0]], alone[ab[1]]),
    )
    return dict(
        alone=alone,
        joint=joint,
        all_at_once=all_at_once,
        evaluations=int(dist.shape[0]),
        worst_pair=list(worst),
        worst_front=pareto(g[worst[0]], g[worst[1]]),
    )


def to_markdown(tr: dict) -> str:
    names = list(tr["alone"])
    lines = [
        f"Best group distance over {tr['evaluations']} evaluated sets (<= 1: every figure of the "
        "group inside its band). Diagonal: the group alone; off-diagonal: both groups at once.",
        "",
        "| | " + " | ".join(names) + " |",
        "|---" * (len(names) + 1) + "|",
    ]
    for a in names:
        lines.append(f"| {a} | " + " | ".join(f"{tr['joint'][a][b]:.2f}" for b in names) + " |")
    a, b = tr["worst_pair"]
    lines += [
        "",
        f"All groups at once: {tr['all_at_once']:.2f}.",
        "",
        f"Largest conflict: {a} vs {b}; Pareto front of (d_{a}, d_{b}):",
        "",
        f"| d_{a} | d_{b} |",
        "|---|---|",
    ]
    lines += [f"| {x:.2f} | {y:.2f} |" for x, y in tr["worst_front"]]
    return "\n".join(lines) + "\n"
