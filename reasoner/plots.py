"""Figures of the evaluation: confusion heat map and activity timelines.

matplotlib is imported inside the functions and only its Agg canvas is used
(no pyplot, no global figure state), so importing this module is cheap and
works without a display.

Every function writes its figure to a temporary file in the folder of the
target path and renames it into place: a failed write leaves neither a
partial file nor a temporary one, and an older file at the path survives.
"""
from __future__ import annotations

from pathlib import Path
from typing import Mapping, Sequence

import numpy as np

from .atomic import atomic_write
from .evaluate import display_name, order_labels, packaged_rules, segments_of
from .rules import Rules

__all__ = ["new_figure", "plot_confusion", "confusion_caption", "CHANNEL_NAMES", "plot_timeline",
           "activity_colors", "save_figure", "timeline_rows", "plot_result_timeline", "plot_evaluation"]

_NONE_COLOR = "#f2f2f2"


def new_figure(width: float, height: float):
    """A matplotlib figure of ``width`` x ``height`` inches on its own Agg canvas (pyplot untouched)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width, height), dpi=100)
    FigureCanvasAgg(fig)
    return fig


def _check_format(fig, path: Path) -> str:
    fmt = path.suffix.lower().lstrip(".")
    supported = fig.canvas.get_supported_filetypes()
    if fmt not in supported:
        raise ValueError(f"cannot write {path}: unknown image format {path.suffix!r} "
                         f"(use one of {', '.join('.' + f for f in sorted(supported))})")
    return fmt


def save_figure(fig, path, fmt: str | None = None) -> Path:
    """Write a matplotlib figure to `path` through a temporary file in its folder.

    The temporary file is renamed into place once complete and removed if
    anything fails, so `path` is either the whole new figure or untouched.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        A figure with a canvas (e.g. Agg).
    path : str or os.PathLike
        Output file; the format follows the extension unless `fmt` is given.
    fmt : str, optional
        Format name as matplotlib knows it ("png", "svg", ...).

    Returns
    -------
    pathlib.Path
    """
    path = Path(path)
    fmt = fmt or _check_format(fig, path)
    with atomic_write(path, "wb") as fh:
        fig.savefig(fh, format=fmt, bbox_inches="tight")
    return path


def activity_colors(labels: Sequence[str | None], rules: Rules | None = None) -> dict:
    """A colour per activity: the rules' colour, stable whatever else occurs.

    An activity the rules give a colour (``Rules.colour``) has it; other
    labels take, in the rules' report order, the following colours of the
    ``tab20`` palette; ``None`` is light grey.

    Parameters
    ----------
    labels : sequence of str or None
    rules : Rules, optional
        By default the packaged rules.

    Examples
    --------
    >>> c = activity_colors(["Take", "Zoom", None])
    >>> c["Take"], c["Zoom"], c[None]
    ('#ff7f0e', '#aec7e8', '#f2f2f2')
    """
    from matplotlib import colormaps
    from matplotlib.colors import to_hex

    rules = packaged_rules() if rules is None else rules
    tab20 = colormaps["tab20"].colors
    out = {}
    extra = 0
    for label in order_labels(labels, rules.report_order):
        if label is None:
            out[None] = _NONE_COLOR
        elif rules.colour(label):
            out[label] = rules.colour(label).lower()
        else:
            out[label] = to_hex(tab20[(2 * extra + 1) % len(tab20)])
            extra += 1
    return out


#: How the caption names a channel.
CHANNEL_NAMES = {"left": "left hand", "right": "right hand", "both": "both (the two-hand channel)"}


def _listed(items: Sequence[str]) -> str:
    """``a``, ``a and b``, ``a, b and c``."""
    items = list(items)
    return items[0] if len(items) == 1 else ", ".join(items[:-1]) + " and " + items[-1]


def _recordings(n: int) -> str:
    return f"{n} recording" + ("" if n == 1 else "s")


def confusion_caption(evaluation) -> str:
    """What :func:`plot_confusion` counts, in words: the channels pooled, the frames
    and recordings, and what the ``(none)`` row holds.

    Parameters
    ----------
    evaluation : Evaluation
        From :func:`vrdemo.reasoner.evaluate.evaluate_recordings`.

    Returns
    -------
    str
    """
    rep = evaluation.report
    frames = rep.frames
    total = sum(frames.values())
    each = set(frames.values())
    channels = _listed([CHANNEL_NAMES.get(ch, ch) for ch in frames]) if frames else "no channel"
    a_channel = f" ({each.pop():,} a channel)" if len(each) == 1 and len(frames) > 1 else ""
    left = sum(rep.left_out.values())
    none = rep.no_activity().frames
    return (f"{total:,} frames of {_recordings(evaluation.recordings)}{a_channel}: the channels "
            f"{channels}, pooled. (none): the {none:,} frames whose truth names no activity on their "
            f"channel; the {left:,} of them that the prediction gives no activity too are its diagonal.")


def plot_confusion(evaluation, path, *, what: str | None = None, cmap: str = "Blues") -> Path:
    """Heat map of an evaluation's frames: rows in % of the actual activity, precision on top.

    Every frame of every channel (the hands' and the two-hand channel,
    pooled) is counted once, as :meth:`Report.every_frame
    <vrdemo.reasoner.evaluate.Report.every_frame>` counts it: rows are the
    actual activity (with its frame count), columns the inferred one, as in
    table 5 of the paper, so the diagonal is each activity's recall; each
    column's precision is written above it. ``(none)`` is no activity: its
    row holds every frame whose truth names no activity on its channel, the
    frames with no activity in the prediction too on its diagonal (the
    text report leaves these out of its matrix and counts them in its
    ``(none)`` scores). A caption under the matrix says which channels are
    pooled and how many frames and recordings are counted
    (:func:`confusion_caption`).

    Parameters
    ----------
    evaluation : Evaluation
        From :func:`vrdemo.reasoner.evaluate.evaluate_recordings`: its
        report and how many recordings it scored.
    path : str or os.PathLike
        Output file; the format follows the extension (``.png``, ``.svg``,
        ``.pdf``, ...).
    what : str, optional
        What was scored, the title's start; by default "N recordings"
        (the demo: "This demonstration").
    cmap : str, optional
        matplotlib colour map name.

    Returns
    -------
    pathlib.Path
        The path written.

    Raises
    ------
    ValueError
        If the extension is not an image format matplotlib writes.
    OSError
        If the folder is missing or not writable.
    """
    import textwrap

    conf = evaluation.report.every_frame()
    what = what or _recordings(evaluation.recordings)
    title = f"{what}: activity of every frame, rows in % (the diagonal is recall)"
    n = len(conf.labels)
    names = conf.display_names
    longest = max((len(s) for s in names), default=4)
    side = max(4.0, 0.6 * n + 0.08 * longest + 1.5)
    fig = new_figure(side + 1.2, side + 0.5)
    fmt = _check_format(fig, Path(path))
    ax = fig.add_subplot(1, 1, 1)
    ax.set_title(title)
    caption = textwrap.fill(confusion_caption(evaluation), width=int(11 * (side + 1.2)),
                            break_on_hyphens=False)
    if n == 0:
        ax.text(0.5, 0.5, "no frames", ha="center", va="center", transform=ax.transAxes)
        ax.set_axis_off()
        ax.text(0.5, -0.05, caption, ha="center", va="top", fontsize=9, transform=ax.transAxes)
        return save_figure(fig, path, fmt)
    counts = conf.counts.astype(float)
    support = conf.support
    predicted = conf.counts.sum(axis=0)
    pct = conf.percent()
    im = ax.imshow(pct, cmap=cmap, vmin=0, vmax=100, aspect="equal")
    size = 9 if n <= 10 else 7 if n <= 16 else 5
    for i in range(n):
        for j in range(n):
            v = pct[i, j]
            if v == 0:
                text = "0"
            else:
                text = f"{v:.1f}" if v < 99.95 else "100"
            ax.text(j, i, text, ha="center", va="center", fontsize=size,
                    color="white" if v > 55 else "black")
    top = ax.secondary_xaxis("top")
    top.set_xticks(range(n), [f"{100 * counts[j, j] / predicted[j]:.1f}" if predicted[j] else "-"
                              for j in range(n)], fontsize=size)
    top.set_xlabel("Precision % of the inferred activity", fontsize=size + 1)
    top.tick_params(length=0)
    ax.set_xticks(range(n), names, rotation=40, ha="right", rotation_mode="anchor")
    ax.set_yticks(range(n), [f"{nm} ({int(s)})" for nm, s in zip(names, support)])
    ax.set_xlabel("Inferred activity")
    ax.set_ylabel("Actual activity (frames)")
    ax.set_xticks(np.arange(n + 1) - 0.5, minor=True)
    ax.set_yticks(np.arange(n + 1) - 0.5, minor=True)
    ax.grid(which="minor", color="white", linewidth=1.5)
    ax.tick_params(which="minor", length=0)
    cb = fig.colorbar(im, ax=ax, fraction=0.046, pad=0.04)
    cb.set_label("% of the actual activity's frames")
    # under the tick labels and the axis label, whatever their length
    ax.annotate(caption, xy=(0.5, 0.0), xycoords=lambda renderer: ax.xaxis.get_tightbbox(renderer),
                xytext=(0, -8), textcoords="offset points", ha="center", va="top", fontsize=9)
    return save_figure(fig, path, fmt)


def plot_timeline(times: Sequence[float], rows: Sequence[tuple[str, Sequence[str | None]]],
                  path, title: str = "Activities over time", *,
                  rules: Rules | None = None,
                  colors: Mapping[str | None, str] | None = None) -> Path:
    """One horizontal band per row of frame labels, coloured by activity.

    Parameters
    ----------
    times : sequence of float
        Time of every frame in seconds, increasing.
    rows : sequence of (str, sequence)
        ``(name, labels)`` drawn top to bottom, e.g. ``("left truth", ...)``,
        ``("left predicted", ...)``; each has one label (str or ``None``) per
        frame. A thin line separates rows whose names start with a different
        word (the channel).
    path : str or os.PathLike
        Output file; the format follows the extension.
    title : str, optional
    rules : Rules, optional
        The legend's order (``report_order``) and the colours
        (:func:`activity_colors`); by default the packaged rules.
    colors : mapping, optional
        Colours by label, overriding :func:`activity_colors`.

    Returns
    -------
    pathlib.Path
        The path written; a missing or read-only folder raises
        :class:`OSError`.

    Raises
    ------
    ValueError
        If a row's length differs from `times`, the times do not increase,
        or the extension is not an image format matplotlib writes.
    """
    t = np.asarray(times, dtype=float)
    if t.ndim != 1:
        raise ValueError("times must be one-dimensional")
    if len(t) > 1 and not (np.diff(t) > 0).all():
        raise ValueError("times must be strictly increasing")
    for name, labels in rows:
        if len(labels) != len(t):
            raise ValueError(f"row {name!r} has {len(labels)} labels for {len(t)} times")
    # frame i covers [edges[i], edges[i + 1])
    step = float(np.median(np.diff(t))) if len(t) > 1 else 1.0
    edges = np.append(t, t[-1] + step) if len(t) else np.array([0.0, 1.0])

    rules = packaged_rules() if rules is None else rules
    present = {x for _, labels in rows for x in labels}
    palette = activity_colors(list(present), rules)
    if colors:
        palette.update(colors)
    height = 1.6 + 0.45 * max(len(rows), 1)
    fig = new_figure(11.0, height)
    fmt = _check_format(fig, Path(path))
    ax = fig.add_subplot(1, 1, 1)
    ax.set_title(title)

    from matplotlib.patches import Patch

    n_rows = len(rows)
    for r, (name, labels) in enumerate(rows):
        y = n_rows - 1 - r
        ax.broken_barh([(edges[0], edges[-1] - edges[0])], (y - 0.4, 0.8),
                       facecolors=_NONE_COLOR, edgecolor="none")
        by_label: dict = {}
        for label, s, e in segments_of(list(labels), background=[None]):
            by_label.setdefault(label, []).append((edges[s], edges[e] - edges[s]))
        for label, spans in by_label.items():
            ax.broken_barh(spans, (y - 0.4, 0.8), facecolors=palette[label],
                           edgecolor="none")
        if r and name.split()[:1] != rows[r - 1][0].split()[:1]:
            ax.axhline(y + 0.5, color="0.3", linewidth=0.8)
    ax.set_yticks(range(n_rows), [name for name, _ in reversed(rows)])
    ax.set_ylim(-0.6, n_rows - 0.4)
    ax.set_xlim(edges[0], edges[-1])
    ax.set_xlabel("Time (s)")
    for side in ("top", "right", "left"):
        ax.spines[side].set_visible(False)
    ax.tick_params(axis="y", length=0)

    legend = [Patch(facecolor=palette[x], label=display_name(x))
              for x in order_labels(present, rules.report_order) if x is not None]
    if None in present:
        legend.append(Patch(facecolor=_NONE_COLOR, edgecolor="0.6",
                            label="no activity"))
    if legend:
        ax.legend(handles=legend, loc="upper left", bbox_to_anchor=(1.01, 1.0),
                  frameon=False, fontsize=9, title="Activity", title_fontsize=9)
    return save_figure(fig, path, fmt)


def timeline_rows(result) -> list[tuple[str, list]]:
    """The rows of a recording's timeline: per channel its truth (if any) and its labels.

    Parameters
    ----------
    result : ReasonResult
        From :func:`vrdemo.reasoner.pipeline.reason`.

    Returns
    -------
    list of (str, list)
        ``("left truth", ...)``, ``("left predicted", ...)``, ... for each
        hand and "both"; without truth the rows are named by channel alone.
    """
    rows = []
    for ch in list(result.header.hands) + ["both"]:
        if result.truth is not None:
            rows.append((f"{ch} truth", result.truth[ch]))
        rows.append((f"{ch} predicted" if result.truth is not None else ch, result.labels(ch)))
    return rows


def plot_result_timeline(result, path, rules: Rules | None = None) -> Path:
    """The timeline of a recording's result (:func:`timeline_rows`), titled with its file name."""
    return plot_timeline(result.t, timeline_rows(result), path, title=Path(result.source).name,
                         rules=rules)


def plot_evaluation(evaluation, prefix, rules: Rules | None = None) -> tuple[Path, Path]:
    """The pictures of an evaluation: ``PREFIX_confusion.png`` and ``PREFIX_timeline.png``.

    Parameters
    ----------
    evaluation : Evaluation
        From :func:`vrdemo.reasoner.evaluate.evaluate_recordings`.
    prefix : str or os.PathLike
        A path stem; a ``.png`` suffix is dropped.
    rules : Rules, optional
        The timeline's order and colours; by default the packaged rules.

    Returns
    -------
    (pathlib.Path, pathlib.Path)
        The confusion heat map and the timeline of the last recording.
    """
    base = Path(prefix)
    stem = base.with_suffix("") if base.suffix == ".png" else base
    conf = plot_confusion(evaluation, f"{stem}_confusion.png")
    timeline = plot_result_timeline(evaluation.last, f"{stem}_timeline.png", rules)
    return conf, timeline
