"""Figures shared by the evaluation CLI and the experiment report (matplotlib, Agg)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from sb3_essgg.io import atomic_open  # noqa: E402
from sb3_essgg.metrics import mean_and_ci  # noqa: E402


def save_figure(fig: plt.Figure, path: Path) -> str:
    """Write ``fig`` as PNG atomically, close it; returns the file name."""
    with atomic_open(path, "wb") as fh:
        fig.savefig(fh, format="png", dpi=110, bbox_inches="tight")
    plt.close(fig)
    return Path(path).name


def steps_axis(ax: plt.Axes) -> None:
    """Env-step x axis in thousands ("20k"): full numbers overlap at 20k+ steps."""
    from matplotlib.ticker import FuncFormatter

    ax.xaxis.set_major_formatter(FuncFormatter(lambda x, _: f"{x / 1000:g}k"))


def mean_band(ax: plt.Axes, x: np.ndarray, mean: np.ndarray, se: np.ndarray, label: str,
              style: str = "-", **kwargs) -> str:
    """Plot ``mean`` with a ± ``se`` band in the same colour; returns the colour."""
    line, = ax.plot(x, mean, style, label=label, **kwargs)
    ax.fill_between(x, mean - se, mean + se, alpha=0.15, color=line.get_color())
    return line.get_color()


def finish_step_axes(axes: list[plt.Axes], ylabels: tuple[str, str], title: str,
                     ylim_first: tuple[float, float] = (0, 1.02)) -> None:
    """Labels, grid and thousands ticks of a pair of (recall, steps) plots over env steps."""
    axes[0].set(xlabel="env steps", ylabel=ylabels[0], ylim=ylim_first)
    axes[1].set(xlabel="env steps", ylabel=ylabels[1])
    for ax in axes:
        ax.grid(alpha=0.3)
        steps_axis(ax)
    axes[0].legend(fontsize=7)
    axes[0].figure.suptitle(title)


def recall_after_k(curves: dict[str, np.ndarray], title: str, path: Path) -> str:
    """Node Recall after k = 0 … K steps, one line per label with its 95 % CI band.

    :param curves: label → (episodes, K + 1) per-episode recall curves (an episode that ended
        earlier keeps its final recall). Labels with "(" in them (baselines tied to an agent)
        are dotted.
    """
    fig, ax = plt.subplots(figsize=(9, 4.5))
    for label, mat in sorted(curves.items()):
        mean, half = mean_and_ci(mat)
        k = np.arange(len(mean))
        ax.plot(k, mean, ":" if "(" in label else "-", label=f"{label} (n={len(mat)})")
        ax.fill_between(k, mean - half, mean + half, alpha=0.1)
    ax.set(xlabel="steps k", ylabel="Node Recall after k steps", title=title, ylim=(0, 1.02))
    ax.legend(fontsize=7, loc="center left", bbox_to_anchor=(1.01, 0.5))
    ax.grid(alpha=0.3)
    return save_figure(fig, path)
