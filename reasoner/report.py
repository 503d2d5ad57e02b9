"""What a reasoned recording is shown as: report lines, the timeline table, the segments document.

The command line prints these; a program that calls
:func:`vrdemo.reasoner.pipeline.reason` itself can print or store them the
same way.
"""
from __future__ import annotations

import json

from .atomic import atomic_write
from .segments import segments_to_dicts

__all__ = ["report_lines", "timeline_table", "segments_document", "write_json"]


def report_lines(res) -> list[str]:
    """How much of the recording was read: frames labelled, skipped (with reasons), truncation,
    joins derived where it logs no snap events, joins derived and withdrawn, unknown fields."""
    rep = res.report
    lines = [f"{res.source}: {rep.frames:,} frames labelled"
             + (f", {len(rep.skipped)} skipped" if rep.skipped else "")
             + (", last line truncated (ignored)" if rep.truncated else "")]
    for s in rep.skipped[:10]:
        lines.append(f"  skipped line {s.line}: {s.reason}")
    if len(rep.skipped) > 10:
        lines.append(f"  ... and {len(rep.skipped) - 10} more skipped frames")
    derived = sum(1 for s in getattr(res, "snaps", ()) if s.get("derived"))
    if derived:
        lines.append(f"  {derived} join{'' if derived == 1 else 's'} derived from the connector mechanism: "
                     "the recording has no snap events")
    withdrawn = res.withdrawn
    if withdrawn:
        first = next((s for s in res.snaps if not s.get("derived")), None)
        when = f" at t = {first['t']:.3f} s" if first else ""
        n = len(withdrawn)
        lines.append(f"  {n} derived join{'' if n == 1 else 's'} withdrawn: the recording's first snap event"
                     f"{when} says it logs its own snaps ({', '.join(' + '.join(s['connectors']) for s in withdrawn)})")
    if rep.unknown_fields:
        lines.append(f"  warning: unknown fields kept for the user and ignored: "
                     f"{', '.join(sorted(rep.unknown_fields))}")
    return lines


def timeline_table(res) -> str:
    """The segments of a result as an aligned text table (channel, activity, times, frames, objects)."""
    rows = [("channel", "activity", "start s", "end s", "frames", "objects")]
    for s in res.segments:
        if s.channel == "both":
            objs = " + ".join(o for o in s.objects if o)
        else:
            parts = []
            if s.object_in_hand:
                parts.append(f"holds {s.object_in_hand}")
            if s.object_acted_on:
                parts.append(f"at {s.object_acted_on}")
            objs = ", ".join(parts)
        rows.append((s.channel, s.activity, f"{s.t_start:.3f}", f"{s.t_end:.3f}", str(s.frames), objs))
    widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]))]
    out = []
    for k, r in enumerate(rows):
        out.append("  ".join(c.ljust(w) if i in (0, 1, 5) else c.rjust(w)
                             for i, (c, w) in enumerate(zip(r, widths))).rstrip())
        if k == 0:
            out.append("  ".join("-" * w for w in widths))
    return "\n".join(out)


def segments_document(res, path) -> dict:
    """The segments JSON document: the recording, frames, skipped lines, truncation, segments, snaps
    and the derived joins withdrawn."""
    return {"recording": str(path), "frames": res.frames,
            "skipped": [{"line": s.line, "reason": s.reason} for s in res.report.skipped],
            "truncated": res.report.truncated,
            "segments": segments_to_dicts(res.segments), "snaps": res.snaps,
            "withdrawn_snaps": list(res.withdrawn)}


def write_json(path, obj) -> None:
    """``obj`` as indented JSON, written whole or not at all."""
    with atomic_write(path) as f:
        json.dump(obj, f, indent=1)
        f.write("\n")
