"""The experiment report: ``report.md`` and ``report.html`` with tables and plots.

:func:`write_report` puts the per-path statistics beside seed 001's Table 2 (robot trials),
checks seed 001's pattern on them claim by claim (:mod:`hds_pbd.experiment.pattern`),
draws the success rate (with its Wilson 95 % interval) and the execution times per path,
the force and formation timelines of one logged trial per path, and links the picture of
graph A with the selected paths, the execution diagram's SVG and each Meshcat replay.

The Markdown and the HTML come from one list of blocks (headings, paragraphs, tables,
images), so the two always say the same; the HTML needs no Markdown package.
"""

from __future__ import annotations

import html
import math
import re
import shutil
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from hds_pbd.experiment.paper import PAPER_TABLE_2, PaperRow, paper_row
from hds_pbd.experiment.pattern import pattern_checks
from hds_pbd.experiment.stats import summarise
from hds_pbd.fmt import plural
from hds_pbd.safeio import atomic_path, atomic_write, write_text_atomic

# --------------------------------------------------------------------------- blocks


@dataclass(frozen=True)
class _Heading:
    level: int
    text: str


@dataclass(frozen=True)
class _Para:
    text: str  # inline Markdown: [text](href) and `code` only


@dataclass(frozen=True)
class _Table:
    header: tuple[str, ...]
    rows: tuple[tuple[str, ...], ...]
    align: str = ""  # one of "l"/"r" per column; default: first left, others right


@dataclass(frozen=True)
class _Image:
    alt: str
    src: str


def _md(blocks: Sequence[Any]) -> str:
    out: list[str] = []
    for b in blocks:
        if isinstance(b, _Heading):
            out.append("#" * b.level + " " + b.text)
        elif isinstance(b, _Para):
            out.append(b.text)
        elif isinstance(b, _Image):
            out.append(f"![{b.alt}]({b.src})")
        elif isinstance(b, _Table):
            align = b.align or "l" + "r" * (len(b.header) - 1)
            out.append("| " + " | ".join(_cell_md(h) for h in b.header) + " |")
            out.append("|" + "|".join("---:" if a == "r" else ":---" for a in align) + "|")
            for row in b.rows:
                out.append("| " + " | ".join(_cell_md(c) for c in row) + " |")
        out.append("")
    return "\n".join(out)


def _cell_md(text: str) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


_LINK = re.compile(r"\[([^\]]+)\]\(([^)\s]+)\)")
_CODE = re.compile(r"`([^`]+)`")


def _inline_html(text: str) -> str:
    out = html.escape(text, quote=False)
    out = _CODE.sub(lambda m: f"<code>{m.group(1)}</code>", out)
    return _LINK.sub(lambda m: f'<a href="{html.escape(m.group(2))}">{m.group(1)}</a>', out)


_CSS = """
body { font-family: sans-serif; max-width: 72rem; margin: 2rem auto; padding: 0 1rem;
       color: #222; }
table { border-collapse: collapse; margin: 1rem 0; font-size: 0.85rem; }
th, td { border: 1px solid #ccc; padding: 0.25rem 0.5rem; }
th { background: #f2f2f2; }
td.r, th.r { text-align: right; }
img { max-width: 100%; }
code { background: #f5f5f5; padding: 0 0.2rem; }
"""


def _html(blocks: Sequence[Any], title: str) -> str:
    out = [
        "<!DOCTYPE html>",
        '<html lang="en"><head><meta charset="utf-8">',
        f"<title>{html.escape(title)}</title><style>{_CSS}</style></head><body>",
    ]
    for b in blocks:
        if isinstance(b, _Heading):
            out.append(f"<h{b.level}>{_inline_html(b.text)}</h{b.level}>")
        elif isinstance(b, _Para):
            out.append(f"<p>{_inline_html(b.text)}</p>")
        elif isinstance(b, _Image):
            out.append(f'<p><img src="{html.escape(b.src)}" alt="{html.escape(b.alt)}"></p>')
        elif isinstance(b, _Table):
            align = b.align or "l" + "r" * (len(b.header) - 1)
            out.append("<table><thead><tr>")
            out.extend(f'<th class="{a}">{_inline_html(h)}</th>' for h, a in zip(b.header, align))
            out.append("</tr></thead><tbody>")
            for row in b.rows:
                cells = "".join(
                    f'<td class="{a}">{_inline_html(str(c))}</td>' for c, a in zip(row, align)
                )
                out.append(f"<tr>{cells}</tr>")
            out.append("</tbody></table>")
    out.append("</body></html>")
    return "\n".join(out) + "\n"


# --------------------------------------------------------------------------- numbers


def _f(value: Any, digits: int = 2) -> str:
    if value is None or (isinstance(value, float) and math.isnan(value)) or value is pd.NA:
        return "-"
    return f"{float(value):.{digits}f}"


def _pm(mean: Any, std: Any, digits: int = 2) -> str:
    if _f(mean) == "-":
        return "-"
    if _f(std) == "-":
        return _f(mean, digits)
    return f"{_f(mean, digits)} ± {_f(std, digits)}"


def _events(path: str) -> str:
    return str(len(path.split("-")) - 1) if path else "-"


# --------------------------------------------------------------------------- plots


def _pyplot() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def plot_success_rates(
    summary: pd.DataFrame, out: str | Path, table: Sequence[PaperRow] = PAPER_TABLE_2
) -> Path:
    """Bars of the success rate per path with Wilson 95 % intervals; the paper's as diamonds."""
    plt = _pyplot()
    names = list(summary["path_name"])
    rate = summary["success_rate"].to_numpy(dtype=float)
    low = np.clip(rate - summary["ci_low"].to_numpy(dtype=float), 0.0, None)
    high = np.clip(summary["ci_high"].to_numpy(dtype=float) - rate, 0.0, None)
    fig, ax = plt.subplots(figsize=(1.2 * len(names) + 2.5, 3.6), dpi=130)
    x = range(len(names))
    ax.bar(x, rate, color="#9ecae1", edgecolor="0.3", label="simulation")
    ax.errorbar(x, rate, yerr=[low, high], fmt="none", ecolor="0.2", capsize=4, label="95 % CI")
    paper = [(k, paper_row(n, table)) for k, n in enumerate(names)]
    px = [k for k, r in paper if r is not None]
    py = [r.successes / r.trials for _, r in paper if r is not None]
    if px:
        ax.plot(px, py, "D", color="#d62728", label="seed 001, Table 2 (robot)")
    ax.set_xticks(list(x), names)
    ax.set_ylim(0, 1.05)
    ax.set_ylabel("success rate")
    ax.legend(fontsize=7, loc="lower right")
    fig.tight_layout()
    return _save(fig, out)


def plot_execution_times(
    results: pd.DataFrame,
    names: Sequence[str],
    out: str | Path,
    table: Sequence[PaperRow] = PAPER_TABLE_2,
) -> Path:
    """Box plot of successful trials' execution times per path, every trial as a dot."""
    plt = _pyplot()
    import numpy as np

    counted = results[~results["infra_failure"].astype(bool)]
    fig, ax = plt.subplots(figsize=(1.2 * len(names) + 2.5, 3.6), dpi=130)
    ok_times = []
    for k, name in enumerate(names):
        rows = counted[counted["path_name"] == name]
        t = rows["execution_time"].to_numpy(dtype=float)
        ok = rows["success"].astype(bool).to_numpy()
        ok_times.append(t[ok & np.isfinite(t)])
        jitter = np.random.default_rng(k).uniform(-0.15, 0.15, len(t))
        ax.plot(k + jitter[ok], t[ok], "o", ms=3, color="#1f77b4", alpha=0.7)
        ax.plot(k + jitter[~ok], t[~ok], "x", ms=4, color="#7f7f7f", alpha=0.8)
    if any(len(t) for t in ok_times):
        ax.boxplot(
            [t if len(t) else [np.nan] for t in ok_times],
            positions=list(range(len(names))),
            widths=0.5,
            showfliers=False,
        )
    paper = [(k, paper_row(n, table)) for k, n in enumerate(names)]
    px = [k for k, r in paper if r is not None]
    if px:
        ax.plot(
            px,
            [r.exec_time for _, r in paper if r is not None],
            "D",
            color="#d62728",
            label="seed 001, Table 2 (robot, mean)",
        )
    ax.plot([], [], "o", ms=3, color="#1f77b4", label="successful trial")
    ax.plot([], [], "x", ms=4, color="#7f7f7f", label="failed trial")
    ax.set_xticks(range(len(names)), list(names))
    ax.set_ylabel("execution time, s")
    ax.legend(fontsize=7)
    fig.tight_layout()
    return _save(fig, out)


def plot_timeline(log_dir: str | Path, out: str | Path, title: str = "") -> Path | None:
    """Support forces and the recognised formation against time, from ``timeline.csv``.

    Returns ``None`` when ``log_dir`` has no ``timeline.csv``. Events from ``events.csv``
    (where present, and at most 200) are drawn as vertical lines.
    """
    log_dir = Path(log_dir)
    if not (log_dir / "timeline.csv").is_file():
        return None
    tl = pd.read_csv(log_dir / "timeline.csv", dtype={"formation": str})
    plt = _pyplot()
    fig, (top, bottom) = plt.subplots(
        2, 1, sharex=True, figsize=(8, 4.8), dpi=130, height_ratios=(3, 2)
    )
    # The load cells' forces: the spindle's fl_x ... fr_y, another task's f_<cell>_x, _y.
    forces = [c for c in tl.columns if c[:3] in ("fl_", "fr_") or c.startswith("f_")]
    cells = list(dict.fromkeys(c[:-2] for c in forces))
    colours = ("#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b")
    for col in forces:
        colour = colours[cells.index(col[:-2]) % len(colours)]
        style = "-" if col.endswith("_x") else "--"
        top.plot(tl["t"], tl[col], style, color=colour, lw=1, label=col)
    top.set_ylabel("load cell force, N")
    top.legend(fontsize=7, ncol=4, loc="upper left")
    if "formation" in tl:
        labels = list(dict.fromkeys(tl["formation"].astype(str)))
        level = tl["formation"].astype(str).map({s: k for k, s in enumerate(labels)})
        bottom.step(tl["t"], level, where="post", color="0.2", lw=1.2)
        bottom.set_yticks(range(len(labels)), labels, fontsize=7)
    bottom.set_ylabel("formation")
    bottom.set_xlabel("t, s")
    if (log_dir / "events.csv").is_file():
        ev = pd.read_csv(log_dir / "events.csv")
        times = list(ev.get("time", []))
        for t in times if len(times) <= 200 else []:  # a chattering run: the steps say it
            for ax in (top, bottom):
                ax.axvline(float(t), color="0.8", lw=0.6, zorder=0)
    if title:
        top.set_title(title, fontsize=9)
    fig.tight_layout()
    return _save(fig, out)


def _save(fig: Any, out: str | Path) -> Path:
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(out) as tmp:
        fig.savefig(tmp, format=out.suffix.lstrip(".").lower() or "png")
    import matplotlib.pyplot as plt

    plt.close(fig)
    return out


# --------------------------------------------------------------------------- the report


def _copy_in(src: str | Path, out_dir: Path, name: str) -> str:
    """Copy ``src`` to ``out_dir / name`` (unless it is that file); its relative path."""
    src = Path(src)
    dst = out_dir / name
    dst.parent.mkdir(parents=True, exist_ok=True)
    if src.resolve() != dst.resolve():
        with atomic_path(dst) as tmp:
            shutil.copyfile(src, tmp)
    return dst.relative_to(out_dir).as_posix()


def _slug(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", name) or "path"


@dataclass(frozen=True)
class PathStory:
    """What one path of an experiment is made of and why it was selected.

    Attributes
    ----------
    name
        The path's name (a disposition, or ``copy``).
    path
        The planned path (``"2-62-20-1"``).
    head, body
        The head and body insertion strategies it uses, named from the demonstrations
        (:func:`hds_pbd.explain.strategies_of`).
    decided
        Which cost terms selected it over the paths not taken, in numbers
        (:meth:`hds_pbd.explain.Comparison.as_text`), or why it was followed.
    """

    name: str
    path: str
    head: str
    body: str
    decided: str


def story_table(
    summary: pd.DataFrame, stories: Sequence[PathStory]
) -> tuple[tuple[str, ...], list[tuple[str, ...]]]:
    """Header and rows of the stories with each path's measured outcome."""
    by_name = {s["path_name"]: s for _, s in summary.iterrows()}
    header = ("path name", "path", "head", "body", "selected because", "seated", "exec time (s)")
    rows = []
    for st in stories:
        s = by_name.get(st.name)
        seated = f"{s['successes']}/{s['n']}" if s is not None else "-"
        time_s = _f(s["exec_time_mean"], 1) if s is not None else "-"
        rows.append((st.name, st.path, st.head, st.body, st.decided, seated, time_s))
    return header, rows


def comparison_table(
    summary: pd.DataFrame, table: Sequence[PaperRow] = PAPER_TABLE_2
) -> tuple[tuple[str, ...], list[tuple[str, ...]]]:
    """Header and rows of the table beside seed 001's Table 2."""
    header = (
        "path name",
        "weight",
        "path (simulation)",
        "events",
        "success",
        "rate [95 % CI]",
        "exec time (s)",
        "compute (s)",
        "path (seed 001)",
        "events",
        "success",
        "exec time (s)",
        "compute (s)",
    )
    rows = []
    for _, s in summary.iterrows():
        p = paper_row(s["path_name"], table)
        ours = (
            s["path_name"],
            p.weight if p else "-",
            s["path"] or "-",
            _events(s["path"]),
            f"{s['successes']}/{s['n']}",
            f"{_f(s['success_rate'])} [{_f(s['ci_low'])}, {_f(s['ci_high'])}]",
            _f(s["exec_time_mean"], 1),
            _f(s["compute_time_mean"]),
        )
        theirs = (
            (p.path, str(p.events), f"{p.successes}/{p.trials}", _f(p.exec_time, 1))
            + (_f(p.compute_time),)
            if p
            else ("-",) * 5
        )
        rows.append(ours + theirs)
    return header, rows


def detail_table(summary: pd.DataFrame) -> tuple[tuple[str, ...], list[tuple[str, ...]]]:
    """Header and rows of the per-path statistics (the columns of seed 001's Table 2 and more)."""
    header = (
        "path name",
        "n",
        "successes",
        "success rate",
        "CI low",
        "CI high",
        "exec time, successful (s)",
        "exec time, all (s)",
        "events",
        "events per planned event (median)",
        "replans",
        "restarted",
        "monitor agrees with the truth (mean over checks)",
        "compute (s)",
        "errors",
        "infra failures",
    )
    rows = [
        (
            s["path_name"],
            str(s["n"]),
            str(s["successes"]),
            _f(s["success_rate"], 3),
            _f(s["ci_low"], 3),
            _f(s["ci_high"], 3),
            _pm(s["exec_time_mean"], s["exec_time_std"]),
            _pm(s["exec_time_all_mean"], s["exec_time_all_std"]),
            _pm(s["events_mean"], s["events_std"]),
            _f(s["events_per_planned"], 2),
            _pm(s["replans_mean"], s["replans_std"]),
            f"{s['restarted']} ({_f(100 * s['restarted'] / s['n'] if s['n'] else math.nan, 0)} %)",
            _f(s["monitor_agreement_mean"], 3),
            _pm(s["compute_time_mean"], s["compute_time_std"], 3),
            str(s["errors"]),
            str(s["infra_failures"]),
        )
        for _, s in summary.iterrows()
    ]
    return header, rows


def _paper_sections(blocks: list, summary: pd.DataFrame, paper_table: Sequence[PaperRow]) -> None:
    """The sections beside seed 001's Table 2 and its pattern (the spindle's only)."""
    blocks.append(_Heading(2, "Beside seed 001's Table 2"))
    blocks.append(
        _Para(
            "Left: this simulation. Right: the robot trials of seed 001 (10 per path) for the "
            "weight that selected the path there; `copy` replays the most frequent "
            "demonstration and has no counterpart."
        )
    )
    header, rows = comparison_table(summary, paper_table)
    blocks.append(_Table(header, tuple(rows), "lllrrrrrlrrrr"))
    blocks.append(_Heading(2, "Seed 001's pattern"))
    blocks.append(
        _Para(
            "Each claim of seed 001's Table 2 on this run, against every other planned path "
            "(once per path, under the first name that planned it), then each path against "
            "copying in the area it was planned for. Differences with 95 % intervals: "
            "Welch's normal approximation for means (execution time over the successful "
            "trials, events and compute over all), Newcombe's hybrid score interval for "
            "success rates. A claim holds when the whole interval is on its side, and holds "
            "or does not hold within the noise (by the difference's sign) when the interval "
            "includes zero."
        )
    )
    checks = pattern_checks(summary, table=paper_table)
    blocks.append(
        _Table(
            ("claim", "seed 001", "this run", "verdict"),
            tuple((c.claim, c.paper, c.simulation, c.verdict) for c in checks),
            "llll",
        )
    )


def write_report(
    results: pd.DataFrame,
    out_dir: str | Path,
    *,
    paths: Mapping[str, str] | None = None,
    paper_table: Sequence[PaperRow] = PAPER_TABLE_2,
    graph_png: str | Path | None = None,
    diagram_svg: str | Path | None = None,
    trial_logs: Mapping[str, str | Path] | None = None,
    title: str = "Monte Carlo trials of the spindle insertion per disposition",
    notes: Sequence[str] = (),
    stories: Sequence[PathStory] = (),
) -> Path:
    """Write ``out_dir/report.md``, ``report.html``, ``summary.csv`` and the plots.

    Parameters
    ----------
    results
        The rows of :func:`~hds_pbd.experiment.runner.run_trials`.
    out_dir
        Where everything goes (created).
    paths
        Path name -> the planned path (``"2-62-20-1"``), for the table and the order of the
        paths; default: the names and most common planned paths in ``results``.
    paper_table
        The published rows to put beside (default: seed 001's Table 2; empty: none, and no
        pattern: another task than the spindle).
    graph_png
        A picture of graph A with the selected paths (copied in).
    diagram_svg
        The execution diagram (copied in).
    trial_logs
        Path name -> the log directory of one trial (``timeline.csv``, ``events.csv``,
        optionally ``replay.html``, which is copied in and linked).
    title
        The report's heading.
    notes
        Paragraphs put under the heading (how the experiment was run).
    stories
        What each path is made of and why it was selected (a section of its own).

    Returns
    -------
    pathlib.Path
        ``out_dir/report.md``.
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    order = list(paths) if paths else list(dict.fromkeys(results["path_name"]))
    summary = summarise(results, order)
    if paths:
        planned = summary["path"].where(summary["path"] != "", summary["path_name"].map(paths))
        summary["path"] = planned.fillna("")
    with atomic_write(out_dir / "summary.csv", newline="") as f:
        summary.to_csv(f, index=False)

    counted = results[~results["infra_failure"].astype(bool)]
    raw = (out_dir / "results.csv").is_file()
    blocks: list[Any] = [_Heading(1, title)]
    n_infra = int(results["infra_failure"].astype(bool).sum())
    blocks.append(
        _Para(
            f"{plural(len(results), 'trial')} over {plural(len(order), 'path')} "
            f"({len(counted)} counted, {plural(n_infra, 'infrastructure failure')} left out). "
            "Success rates with Wilson 95 % intervals; times are means over the successful trials. "
            + ("The raw rows are in [results.csv](results.csv), these" if raw else "These")
            + " figures in [summary.csv](summary.csv)."
        )
    )
    blocks.extend(_Para(n) for n in notes)
    if stories:
        blocks.append(_Heading(2, "Each path: its strategies, why it was selected, its outcome"))
        blocks.append(
            _Para(
                "Head and body strategies named from the demonstrations sharing the longest "
                "beginning and end with the path. 'Selected because': each path the "
                "disposition did not take (the best by its stressed term alone, the other "
                "dispositions' paths), with the weighted difference of each cost term summed "
                "along the two paths (positive: in the selected path's favour; lengths in "
                "mm), the term that gained most, and by how much the selected path won in "
                "all (its share of the selected path's cost: a small share is a near tie, "
                "which a small change to a demonstration's reading can turn)."
            )
        )
        header, rows = story_table(summary, stories)
        blocks.append(_Table(header, tuple(rows), "lllllrr"))
    if paper_table:
        _paper_sections(blocks, summary, paper_table)
    blocks.append(_Heading(2, "Per path"))
    header, rows = detail_table(summary)
    blocks.append(_Table(header, tuple(rows)))
    blocks.append(_Para("Means ± sample standard deviations over the counted trials."))

    failed = counted[~counted["success"].astype(bool)]
    if len(failed):
        blocks.append(_Heading(2, "Why trials failed"))
        reasons = failed.groupby(["path_name", "reason"], sort=False).size().reset_index()
        blocks.append(
            _Table(
                ("path name", "reason", "trials"),
                tuple(
                    (r["path_name"], r["reason"] or "-", str(r[0])) for _, r in reasons.iterrows()
                ),
                "llr",
            )
        )
    infra = results[results["infra_failure"].astype(bool)]
    if len(infra):
        blocks.append(_Heading(2, "Infrastructure failures"))
        blocks.append(
            _Table(
                ("path name", "trial", "reason"),
                tuple((r["path_name"], str(r["trial"]), r["reason"]) for _, r in infra.iterrows()),
                "lrl",
            )
        )

    if graph_png:
        blocks.append(_Heading(2, "Graph A and the selected paths"))
        blocks.append(
            _Image("graph A", _copy_in(graph_png, out_dir, "graph_a" + Path(graph_png).suffix))
        )
    blocks.append(_Heading(2, "Success rate and execution time per path"))
    plot_success_rates(summary, out_dir / "success_rate.png", paper_table)
    blocks.append(_Image("success rate per path", "success_rate.png"))
    plot_execution_times(results, order, out_dir / "execution_time.png", paper_table)
    blocks.append(_Image("execution time per path", "execution_time.png"))

    logs = dict(trial_logs or {})
    if logs:
        blocks.append(_Heading(2, "One trial per path"))
    for name in [n for n in order if n in logs] + [n for n in logs if n not in order]:
        log_dir = Path(logs[name])
        blocks.append(_Heading(3, f"{name}: {log_dir.name}"))
        png = plot_timeline(log_dir, out_dir / "timelines" / f"{_slug(name)}.png", title=name)
        if png is not None:
            blocks.append(
                _Image(f"{name}: forces and formations", png.relative_to(out_dir).as_posix())
            )
        else:
            blocks.append(_Para(f"No `timeline.csv` in `{log_dir}`."))
        if (log_dir / "events.csv").is_file():
            ev = pd.read_csv(log_dir / "events.csv", dtype=str, keep_default_na=False)
            cols = [c for c in ("time", "from", "to", "label") if c in ev.columns]
            if cols and len(ev):
                blocks.append(
                    _Table(
                        tuple(cols),
                        tuple(tuple(r[c] for c in cols) for _, r in ev.head(40).iterrows()),
                        "r" + "l" * (len(cols) - 1),
                    )
                )
        if (log_dir / "replay.html").is_file():
            rel = _copy_in(log_dir / "replay.html", out_dir, f"replays/{_slug(name)}.html")
            blocks.append(_Para(f"[Meshcat replay of this trial]({rel})"))

    if diagram_svg:
        blocks.append(_Heading(2, "The execution diagram"))
        blocks.append(_Image("execution diagram", _copy_in(diagram_svg, out_dir, "diagram.svg")))

    md = out_dir / "report.md"
    write_text_atomic(md, _md(blocks))
    write_text_atomic(out_dir / "report.html", _html(blocks, title))
    return md
