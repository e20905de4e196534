r"""Benchmark figures (matplotlib on the Agg canvas, PNG; pyplot and its backend untouched).

- :func:`plot_success_curves`: fraction of runs solved within ``k`` attempts, ``k = 1..K``,
  averaged over levels, per agent, with the published humans' and SSUP curves over the same
  levels (computed from the packaged counts of the original data).
- :func:`plot_level_auccess`: per-level AUCCESS bars for each agent beside the published humans
  and SSUP figures.
- :func:`write_plots`: both, into a folder.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from pik_kernel.bench.summary import Summary, summarise
from pik_kernel.published import reference_curves

REFERENCE_STYLE = {
    "humans": {"label": "humans (published)", "color": "black", "linestyle": "--"},
    "ssup": {"label": "SSUP (published)", "color": "0.55", "linestyle": ":"},
    "dqn": {"label": "DQN (published)", "color": "0.75", "linestyle": "-."},
}
SUCCESS_CURVES_PNG = "success_curves.png"
LEVEL_AUCCESS_PNG = "level_auccess.png"


def _as_summary(results: Summary | Iterable[Mapping[str, Any]]) -> Summary:
    return results if isinstance(results, Summary) else summarise(results, n_boot=0)


def plot_success_curves(results: Summary | Iterable[Mapping[str, Any]], out: str | Path,
                        reference: Sequence[str] = ("humans", "ssup"), dpi: int = 150) -> Path:
    r"""Success rate against attempts, averaged over levels, per agent (and published curves).

    Each agent's curve is the mean over the levels it ran of the per-level fraction solved within
    ``k`` attempts. A published curve is averaged over the same levels as the first agent (only
    levels with published data; left out if there are none, e.g. for variations, or if
    ``K > 10``).

    Args:
        results: a :class:`~pik_kernel.bench.summary.Summary` or result records.
        out: PNG path.
        reference: published sources to draw (``"humans"``, ``"ssup"``, ``"dqn"``).
        dpi: resolution.

    Returns:
        The path written.
    """
    s = _as_summary(results)
    k = np.arange(1, s.max_attempts + 1)
    fig, ax = _figure((6.4, 4.4))
    for a in s.agents:
        curves = np.array([st.curve for st in s.per_level[a].values()])
        ax.plot(k, curves.mean(axis=0), marker="o", ms=4, lw=2,
                label=f"{a} ({len(curves)} levels)")
    levels = list(s.per_level[s.agents[0]]) if s.agents else []
    if s.max_attempts <= 10:
        for src in reference:
            ref = reference_curves(src, s.max_attempts)
            lv = [x for x in levels if x in ref]
            if lv:
                style = REFERENCE_STYLE.get(src, {"label": f"{src} (published)"})
                ax.plot(k, np.mean([ref[x] for x in lv], axis=0), lw=1.8,
                        **{**style, "label": f"{src}, published ({len(lv)} levels)"})
    ax.set_xlabel("attempts")
    ax.set_ylabel("fraction solved within k attempts")
    ax.set_xticks(k)
    ax.set_ylim(0, 1)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="lower right")
    ax.set_title("Success against attempts (mean over levels)")
    return _save(fig, out, dpi)


def plot_level_auccess(results: Summary | Iterable[Mapping[str, Any]], out: str | Path,
                       reference: Sequence[str] = ("humans", "ssup"), dpi: int = 150) -> Path:
    r"""Per-level AUCCESS bars: each agent beside the published humans and SSUP figures.

    Args:
        results: a :class:`~pik_kernel.bench.summary.Summary` or result records.
        out: PNG path.
        reference: published sources to draw beside the agents.
        dpi: resolution.

    Returns:
        The path written.
    """
    s = _as_summary(results)
    refs = [src for src in reference if src in s.reference
            and any(lvl in s.reference[src] for lvl in s.levels)]
    series = [(a, [s.per_level[a][x].auccess if x in s.per_level[a] else np.nan
                   for x in s.levels], {}) for a in s.agents]
    for src in refs:
        style = REFERENCE_STYLE.get(src, {"label": f"{src} (published)"})
        series.append((style["label"], [s.reference[src].get(x, np.nan) for x in s.levels],
                       {"color": style.get("color"), "hatch": "//" if src == "ssup" else None,
                        "edgecolor": "white" if src == "ssup" else None}))
    n = len(series)
    width = 0.8 / max(n, 1)
    x = np.arange(len(s.levels))
    fig, ax = _figure((max(6.4, 0.55 * len(s.levels) * max(n, 2) / 2 + 2), 4.6))
    for i, (name, vals, kw) in enumerate(series):
        kw = {k: v for k, v in kw.items() if v is not None}
        ax.bar(x - 0.4 + width * (i + 0.5), vals, width, label=name, **kw)
    ax.set_xticks(x)
    ax.set_xticklabels(s.levels, rotation=60, ha="right", fontsize=8)
    ax.set_ylabel(f"AUCCESS (K={s.max_attempts})")
    ax.set_ylim(0, 100)
    ax.grid(axis="y", alpha=0.3)
    ax.legend(fontsize=8, ncol=min(n, 4), loc="upper center", bbox_to_anchor=(0.5, 1.16))
    return _save(fig, out, dpi)


def write_plots(results: Summary | Iterable[Mapping[str, Any]], out_dir: str | Path,
                reference: Sequence[str] = ("humans", "ssup")) -> list[Path]:
    r"""Write ``success_curves.png`` and ``level_auccess.png`` into ``out_dir``.

    Args:
        results: a :class:`~pik_kernel.bench.summary.Summary` or result records.
        out_dir: folder (created if missing).
        reference: published sources to draw.

    Returns:
        The two paths written.
    """
    s = _as_summary(results)
    out_dir = Path(out_dir)
    return [plot_success_curves(s, out_dir / SUCCESS_CURVES_PNG, reference),
            plot_level_auccess(s, out_dir / LEVEL_AUCCESS_PNG, reference)]


def _figure(size: tuple[float, float]) -> tuple[Figure, Any]:
    r"""A figure on the Agg canvas (no pyplot: the global backend is left alone)."""
    fig = Figure(figsize=size)
    FigureCanvasAgg(fig)
    return fig, fig.subplots()


def _save(fig: Figure, out: str | Path, dpi: int) -> Path:
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(out, dpi=dpi)
    return out
