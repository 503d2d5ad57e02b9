"""Tests of vrdemo.reasoner.plots: valid images, written atomically."""
import os

import numpy as np
import pytest

from vrdemo.reasoner.evaluate import Evaluation, evaluate_channels
from vrdemo.reasoner.rules import load_rules
from vrdemo.reasoner.plots import activity_colors, confusion_caption, plot_confusion, plot_evaluation, plot_timeline

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
N = None


def _evaluation(recordings=1):
    """31 frames on the left hand, 6 of them of no activity in truth and prediction (left out of
    the report's confusion), and 31 on the two-hand channel, 10 of them left out."""
    t = ["Reach"] * 10 + ["Take"] * 8 + ["PinInHole"] * 5 + [N] * 2 + [N] * 6
    p = ["Reach"] * 9 + ["Take"] + ["Take"] * 7 + [N] + ["PinInHole"] * 4 + ["Revolve"] + ["Idle"] * 2 + [N] * 6
    both_t = [N] * 11 + ["Approach"] * 20
    both_p = [N] * 10 + ["Approach"] * 21
    return Evaluation(evaluate_channels({"left": t, "both": both_t}, {"left": p, "both": both_p}),
                      recordings, None)


def _empty():
    return Evaluation(evaluate_channels({}, {}), 0, None)


def _rows():
    n = 120
    times = np.arange(n) / 30.0
    left = ["Reach"] * 30 + ["Take"] * 40 + [N] * 20 + ["Release"] * 30
    left_p = ["Reach"] * 35 + ["Take"] * 30 + ["Idle"] * 25 + ["Release"] * 30
    both = [N] * 60 + ["Approach"] * 30 + ["PinInHole"] * 30
    rows = [("left truth", left), ("left predicted", left_p),
            ("both truth", both), ("both predicted", both[5:] + [N] * 5)]
    return times, rows


def _check_png(path, min_side=150):
    from matplotlib.image import imread

    with open(path, "rb") as fh:
        assert fh.read(8) == PNG_MAGIC
    img = imread(path)
    assert img.ndim == 3 and min(img.shape[:2]) >= min_side
    assert img.std() > 0.01            # not a blank canvas


def _only(folder, *names):
    assert sorted(os.listdir(folder)) == sorted(names)


def test_plot_confusion_png(tmp_path):
    out = plot_confusion(_evaluation(), tmp_path / "confusion.png", what="Test")
    assert out == tmp_path / "confusion.png"
    _check_png(out)
    _only(tmp_path, "confusion.png")


def test_plot_confusion_empty_and_str_path(tmp_path):
    path = str(tmp_path / "empty.png")
    plot_confusion(_empty(), path)
    _check_png(path, min_side=100)


def test_plot_confusion_other_format(tmp_path):
    out = plot_confusion(_evaluation(), tmp_path / "confusion.svg")
    assert out.read_text().lstrip().startswith("<?xml")
    _only(tmp_path, "confusion.svg")


def test_plot_timeline_png(tmp_path):
    times, rows = _rows()
    out = plot_timeline(times, rows, tmp_path / "timeline.png", title="Recording 1")
    _check_png(out)
    from matplotlib.image import imread

    height, width = imread(out).shape[:2]
    assert width > height                       # a wide strip
    _only(tmp_path, "timeline.png")


def test_plot_timeline_single_frame_and_no_rows(tmp_path):
    plot_timeline([0.0], [("left truth", ["Reach"])], tmp_path / "one.png")
    _check_png(tmp_path / "one.png", min_side=100)
    plot_timeline([0.0, 0.1], [], tmp_path / "none.png")
    _check_png(tmp_path / "none.png", min_side=50)


def test_plot_timeline_bad_input_writes_nothing(tmp_path):
    times, rows = _rows()
    with pytest.raises(ValueError, match="left truth"):
        plot_timeline(times[:-1], rows, tmp_path / "t.png")
    with pytest.raises(ValueError, match="increasing"):
        plot_timeline(times[::-1], rows, tmp_path / "t.png")
    _only(tmp_path)


@pytest.mark.parametrize("which", ["confusion", "timeline"])
def test_bad_extension_leaves_no_file(tmp_path, which):
    target = tmp_path / "figure.notanimage"
    with pytest.raises(ValueError, match="format"):
        if which == "confusion":
            plot_confusion(_evaluation(), target)
        else:
            plot_timeline(*_rows(), target)
    _only(tmp_path)


def test_missing_folder_leaves_no_file(tmp_path):
    (tmp_path / "afile").write_text("x")
    with pytest.raises(OSError):
        plot_confusion(_evaluation(), tmp_path / "afile" / "c.png")
    with pytest.raises(OSError):
        plot_timeline(*_rows(), tmp_path / "nowhere" / "t.png")
    _only(tmp_path, "afile")


@pytest.mark.skipif(not hasattr(os, "geteuid") or os.geteuid() == 0,
                    reason="root can write to read-only folders")
def test_read_only_folder_leaves_no_file(tmp_path):
    folder = tmp_path / "ro"
    folder.mkdir()
    folder.chmod(0o500)
    try:
        with pytest.raises(OSError):
            plot_confusion(_evaluation(), folder / "c.png")
        _only(folder)
    finally:
        folder.chmod(0o700)


def test_failure_while_writing_keeps_old_file_and_removes_temp(tmp_path, monkeypatch):
    target = tmp_path / "c.png"
    target.write_bytes(b"old")

    def broken_replace(src, dst):
        raise OSError("disk full")

    from vrdemo.reasoner import atomic
    monkeypatch.setattr(atomic.os, "replace", broken_replace)
    with pytest.raises(OSError, match="disk full"):
        plot_confusion(_evaluation(), target)
    assert target.read_bytes() == b"old"
    _only(tmp_path, "c.png")


def test_failure_inside_savefig_removes_temp(tmp_path, monkeypatch):
    from matplotlib.figure import Figure

    def broken_savefig(self, *args, **kwargs):
        args[0].write(b"partial")
        raise RuntimeError("renderer failed")

    monkeypatch.setattr(Figure, "savefig", broken_savefig)
    with pytest.raises(RuntimeError):
        plot_timeline(*_rows(), tmp_path / "t.png")
    _only(tmp_path)


def test_overwrite_existing(tmp_path):
    target = tmp_path / "c.png"
    target.write_bytes(b"old")
    plot_confusion(_evaluation(), target)
    _check_png(target)
    _only(tmp_path, "c.png")


def test_activity_colors_stable_and_distinct():
    a = activity_colors(["Take", "Reach"])
    b = activity_colors(list(load_rules().report_order) + ["Zoom", "Apple", None])
    assert a["Take"] == b["Take"] and a["Reach"] == b["Reach"]
    named = [v for k, v in b.items() if k is not None]
    assert len(set(named)) == len(named)
    assert b[None] == "#f2f2f2"


def _figure_of(monkeypatch, draw):
    """The figure a plot function saves (its save_figure captured)."""
    import vrdemo.reasoner.plots as plots
    got = []
    monkeypatch.setattr(plots, "save_figure", lambda fig, path, fmt=None: got.append(fig) or path)
    draw()
    (fig,) = got
    return fig


def test_colours_come_from_the_rules(tmp_path):
    from vrdemo.reasoner.rules import load_rules
    rules = load_rules()
    c = activity_colors(["PutSomethingSomewhere", "Take", "Idle", "Zoom", "Apple", None], rules)
    for name in ("PutSomethingSomewhere", "Take", "Idle"):
        assert c[name] == rules.colour(name).lower() != ""
    # labels without a colour take the next palette colours, in order
    assert (c["Apple"], c["Zoom"]) == ("#aec7e8", "#ffbb78")
    (tmp_path / "mine.yaml").write_text(
        "activities:\n  - name: Hover\n    colour: '#123456'\n"
        "    when: {Moving: NotMove, ObjectInHand: Something, ObjectActedOn: Something, HandState: Open}\n"
        "  - name: Wave\n"
        "    when: {Moving: Move, ObjectInHand: Something, ObjectActedOn: Something, HandState: Open}\n")
    mine = load_rules([tmp_path])
    c = activity_colors(["Wave", "Hover", "Zoom"], mine)
    assert c["Hover"] == "#123456" and c["Wave"] == "#aec7e8" and c["Zoom"] == "#ffbb78"


def test_timeline_legend_and_confusion_say_the_rules_names(tmp_path, monkeypatch):
    times, rows = _rows()
    fig = _figure_of(monkeypatch, lambda: plot_timeline(times, rows, tmp_path / "t.png"))
    legend = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    assert legend == ["Reach", "Take", "Release", "Idle", "Approach", "PinInHole", "no activity"]
    handles = fig.axes[0].get_legend().legend_handles
    assert handles[1].get_facecolor()[:3] == pytest.approx((1.0, 127 / 255, 14 / 255))    # Take's #ff7f0e
    fig = _figure_of(monkeypatch, lambda: plot_confusion(_evaluation(), tmp_path / "c.png"))
    ticks = [t.get_text() for t in fig.axes[0].get_xticklabels()]
    assert ticks == ["Reach", "Take", "Idle", "Approach", "Revolve", "PinInHole", "(none)"]


def _svg_texts(svg: str) -> list[str]:
    """The texts matplotlib writes into an SVG, each as a comment before its glyphs."""
    import re
    return re.findall(r"<!-- (.*?) -->", svg)


def test_plot_confusion_counts_every_frame_and_always_draws_precision(tmp_path):
    ev = _evaluation()
    texts = _svg_texts(plot_confusion(ev, tmp_path / "c.svg").read_text())
    assert "Precision % of the inferred activity" in texts
    # the (none) row: 8 frames on the left (2 read as Idle, 6 left out: none in truth and
    # prediction) and 11 on the two-hand channel (1 read as Approach, 10 left out): the 16 left
    # out are its right answers, 16 of 19 frames
    assert "(none) (19)" in texts and "84.2" in texts
    # (none)'s precision: 16 right of the 17 frames read as none (one Take frame read as none)
    assert "94.1" in texts
    assert ev.report.no_activity().precision == pytest.approx(16 / 17)
    assert ev.report.no_activity().recall == pytest.approx(16 / 19)
    # an activity's precision: Approach, 20 right of 21 read so; Take 7 of 8
    assert "95.2" in texts and "87.5" in texts
    # the caption names the pooled channels, the frames and the recordings
    caption = " ".join(" ".join(texts).split())
    assert "62 frames of 1 recording (31 a channel)" in caption
    assert "left hand and both (the two-hand channel), pooled" in caption
    assert "the 19 frames whose truth names no activity" in caption and "the 16 of them" in caption


def test_every_frame_adds_the_left_out_frames_to_the_none_diagonal():
    rep = _evaluation().report
    c, full = rep.confusion, rep.every_frame()
    assert full.labels == c.labels
    i = c.labels.index(N)
    assert full.counts[i, i] == c.counts[i, i] + sum(rep.left_out.values()) == 16
    assert full.total == sum(rep.frames.values()) == 62
    off = np.ones_like(c.counts, dtype=bool)
    off[i, i] = False
    assert (full.counts[off] == c.counts[off]).all()
    # all right: no (none) class in the confusion, one is added for the left-out frames
    perfect = evaluate_channels({"left": ["Reach", N, N]}, {"left": ["Reach", N, N]})
    assert perfect.confusion.labels == ("Reach",)
    assert perfect.every_frame().labels == ("Reach", N)
    assert perfect.every_frame().counts.tolist() == [[1, 0], [0, 2]]


def test_titles_say_what_was_scored(tmp_path, monkeypatch):
    fig = _figure_of(monkeypatch, lambda: plot_confusion(_evaluation(), tmp_path / "c.png",
                                                         what="This demonstration"))
    assert fig.axes[0].get_title().startswith("This demonstration: ")
    fig = _figure_of(monkeypatch, lambda: plot_confusion(_evaluation(8), tmp_path / "c.png"))
    assert fig.axes[0].get_title().startswith("8 recordings: ")
    assert "of 8 recordings" in confusion_caption(_evaluation(8))


def test_plot_evaluation_draws_the_confusion_with_plot_confusion(tmp_path, monkeypatch):
    import vrdemo.reasoner.plots as plots
    from vrdemo.reasoner.pipeline import reason
    from vrdemo.reasoner.tree import load_model
    from vrdemo.sim.examples import EXAMPLES_DIR
    from vrdemo.reasoner.evaluate import evaluate_recordings

    model = load_model(None, load_rules())
    ev = evaluate_recordings([EXAMPLES_DIR / "truss_p1.jsonl.gz"], lambda p: reason(p, model), model.rules)
    drawn = []
    real = plots.plot_confusion
    monkeypatch.setattr(plots, "plot_confusion", lambda e, path, **kw: drawn.append((e, kw)) or real(e, path, **kw))
    conf, timeline = plot_evaluation(ev, tmp_path / "e.png")
    assert drawn == [(ev, {})] and conf == tmp_path / "e_confusion.png"
    _check_png(conf)
    _check_png(timeline)
