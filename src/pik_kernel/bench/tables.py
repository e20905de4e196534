r"""The summary's tables: per agent and per level, for the terminal (rich) or as Markdown.

:func:`agent_table`, :func:`level_table` and :func:`to_markdown` render a
:class:`~pik_kernel.bench.summary.Summary`; the cells are the same in both forms.
"""

from __future__ import annotations

import math
from typing import Any

from pik_kernel.bench.summary import Summary, pearson

TABLE_REFERENCES = ("humans", "ssup")
NOTE = ("AUCCESS: mean ± std across levels; CI: bootstrap over runs within levels; r, p: "
        "Pearson correlation of per-level AUCCESS with humans'; s/attempt, s/run: median "
        "decision time per attempt and time per run (seconds).")
PUBLISHED_NOTE = (" Published: Allen, Smith & Tenenbaum (2020), data of virtual-tools-backbone, "
                  "over the same levels.")


def note(s: Summary) -> str:
    r"""The tables' note; it cites the published figures only when the summary has some."""
    return NOTE + (PUBLISHED_NOTE if s.reference else "")


def fmt(x: float | None, digits: int = 1) -> str:
    r"""A number for a table cell: ``digits`` decimals, ``"–"`` for None or NaN."""
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "–"
    return f"{x:.{digits}f}"


def agent_cells(s: Summary) -> tuple[list[str], list[list[str]]]:
    r"""Header and rows of the per-agent table (then the published references, as rows).

    Args:
        s: the summary.

    Returns:
        ``(head, rows)`` of strings.
    """
    pct = f"{round(s.ci * 100)}% CI"
    head = ["agent", "levels", "runs", "AUCCESS", pct, "solved", "r humans", "p",
            "s/attempt", "s/run"]
    rows = []
    for r in s.rows:
        runs = str(r.runs_min) if r.runs_min == r.runs_max else f"{r.runs_min}–{r.runs_max}"
        rows.append([r.agent, str(r.n_levels), runs,
                     f"{fmt(r.auccess_mean)} ± {fmt(r.auccess_std)}",
                     f"[{fmt(r.ci_low)}, {fmt(r.ci_high)}]", f"{r.solve_rate:.0%}",
                     fmt(r.pearson_r, 2), "–" if r.pearson_p is None else f"{r.pearson_p:.2g}",
                     fmt(r.median_decision_time, 3), fmt(r.median_run_time, 2)])
    humans = s.reference.get("humans", {})
    means = s.reference_means()
    for src in TABLE_REFERENCES:
        if src not in means:
            continue
        m, sd, n = means[src]
        lv = [lvl for lvl in s.levels if lvl in s.reference[src] and lvl in humans]
        r_h, p_h = (None, None) if src == "humans" else pearson(
            [s.reference[src][x] for x in lv], [humans[x] for x in lv])
        rows.append([f"{src} (published)", str(n), "", f"{fmt(m)} ± {fmt(sd)}", "", "",
                     fmt(r_h, 2), "–" if p_h is None else f"{p_h:.2g}", "", ""])
    return head, rows


def level_cells(s: Summary) -> tuple[list[str], list[list[str]]]:
    r"""Header and rows of the per-level table: each agent's AUCCESS and the published figures.

    Args:
        s: the summary.

    Returns:
        ``(head, rows)`` of strings.
    """
    refs = [src for src in TABLE_REFERENCES if src in s.reference]
    head = ["level", *s.agents, *[f"{src} (published)" for src in refs]]
    rows = []
    for lvl in s.levels:
        cells = [lvl]
        for a in s.agents:
            st = s.per_level[a].get(lvl)
            cells.append("–" if st is None else f"{st.auccess:.1f} (n={st.n_runs})")
        cells += [fmt(s.reference[src].get(lvl)) for src in refs]
        rows.append(cells)
    return head, rows


def rich_table(title: str, head: list[str], rows: list[list[str]],
               caption: str | None = None) -> Any:
    r"""A right-aligned table (the first column left-aligned) for the terminal.

    Args:
        title: the title above.
        head: column names.
        rows: cells.
        caption: a note below.

    Returns:
        A :class:`rich.table.Table`.
    """
    from rich import box
    from rich.table import Table

    t = Table(title=title, caption=caption, box=box.SIMPLE_HEAD)
    for i, h in enumerate(head):
        t.add_column(h, justify="left" if i == 0 else "right")
    for r in rows:
        t.add_row(*r)
    return t


def markdown_table(head: list[str], rows: list[list[str]]) -> str:
    r"""A GitHub Markdown table (the first column left-aligned, the others right-aligned).

    Args:
        head: column names.
        rows: cells.

    Returns:
        The table's lines.
    """
    lines = ["| " + " | ".join(head) + " |",
             "|" + "|".join([":---"] + ["---:"] * (len(head) - 1)) + "|"]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines)


def agent_table(s: Summary) -> Any:
    r"""The per-agent table of ``s`` as a :class:`rich.table.Table`."""
    return rich_table(f"AUCCESS (K={s.max_attempts}), mean over levels", *agent_cells(s),
                      caption=note(s))


def level_table(s: Summary) -> Any:
    r"""The per-level AUCCESS table of ``s`` as a :class:`rich.table.Table`."""
    return rich_table(f"AUCCESS per level (K={s.max_attempts})", *level_cells(s))


def to_markdown(s: Summary) -> str:
    r"""Both tables of ``s`` as GitHub Markdown, with headings and the note."""
    pct = round(s.ci * 100)
    return "\n".join([
        f"## AUCCESS (K = {s.max_attempts}), mean over levels", "",
        markdown_table(*agent_cells(s)), "", note(s).replace("CI:", f"{pct}% CI:"), "",
        "## AUCCESS per level", "", markdown_table(*level_cells(s)), "",
    ])
