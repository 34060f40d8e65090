"""summary.png and summary-maps.png: the four Table-I metrics per planner with error bars,
per map set and per map (matplotlib, no display needed)."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from .metrics import summarize

METRICS = (("collision_rate", "collision rate"), ("success_rate", "success rate"),
           ("time_to_goal", "time-to-goal (s)"), ("decelerations", "# decelerations"))


def plot_groups(groups: dict[tuple, list[dict]], path: Path, title: str) -> Path:
    """Bars (mean ± standard error) of each metric: one cluster per place (map set or map), one
    bar per planner (with its settings) inside it.  ``groups``: (place, planner, settings) ->
    drive rows."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    places = sorted({k[0] for k in groups})
    series = sorted({k[1:] for k in groups})
    width = 0.8 / max(len(series), 1)
    fig, axes = plt.subplots(1, 4, figsize=(4.2 * 4, 3.8 + 0.1 * len(places)))
    for ax, (metric, label) in zip(axes, METRICS):
        for j, (planner, settings) in enumerate(series):
            stats = [summarize(groups[(p, planner, settings)])[metric] if (p, planner, settings) in groups else None
                     for p in places]
            means = [s.mean if s and s.n else np.nan for s in stats]
            errs = [s.se if s and s.n else 0.0 for s in stats]
            x = np.arange(len(places)) + (j - (len(series) - 1) / 2) * width
            name = planner if not settings else f"{planner} ({settings})"
            ax.bar(x, means, width, yerr=errs, capsize=2, label=name)
        ax.set_xticks(np.arange(len(places)), places, rotation=45 if len(places) > 3 else 0, ha="right")
        ax.set_title(label)
        if metric.endswith("rate"):
            ax.set_ylim(0, 1)
    axes[0].legend(fontsize=7, loc="upper left")
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path
