# SPDX-License-Identifier: GPL-3.0-or-later
"""Copy, paste, scaling and repetition of selections (paper 3.6), the parts without bpy: the
clipboard file another Blender reads, the pivots of a scale, the modal factor, the reports.
The engine does the work (mien_selection_copy, _paste, _scale, mien_expression_repeat)."""

import json
import math
import os
import tempfile

CLIPBOARD_NAME = "mien-clipboard.json"
MODAL_PIXELS_PER_DOUBLING = 200.0  # mouse travel that doubles (or halves) the factor


class ClipboardError(Exception):
    """The clipboard file is missing or is not a Mien clip; the message says which and where."""


def clipboard_path(temp_dir=""):
    """The clipboard file in Blender's temporary folder (the preference, or the system's when
    that is empty): the same for every Blender of this user, so a paste in another one finds it."""
    return os.path.join(temp_dir or tempfile.gettempdir(), CLIPBOARD_NAME)


def write_clip(path, clip, source=""):
    """Write a clip (mien_selection_copy's dict) atomically; `source` names where it came from."""
    data = dict(clip)
    if source:
        data["source"] = source
    tmp = path + ".tmp"
    with open(tmp, "w", encoding="utf-8") as f:
        json.dump(data, f)
    os.replace(tmp, path)


def read_clip(path):
    """The clip in the file as JSON text, after checking that it is one."""
    try:
        with open(path, encoding="utf-8") as f:
            text = f.read()
    except FileNotFoundError:
        raise ClipboardError("%s: nothing copied yet (copy keys with Mien first)" % path) from None
    except OSError as e:
        raise ClipboardError("%s: cannot read the clipboard (%s)" % (path, e.strerror)) from None
    try:
        data = json.loads(text)
    except ValueError as e:
        raise ClipboardError("%s:%d: not JSON (%s)" % (path, e.lineno, e.msg)) from None
    if not isinstance(data, dict) or "mien_clip" not in data:
        raise ClipboardError("%s: not a Mien clip (no \"mien_clip\" field)" % path)
    return text


def clip_summary(clip):
    """"6 keys of 2 channels (eyeBlinkLeft, eyeBlinkRight), 1 expression action"."""
    chans = clip.get("channels", [])
    n = sum(len(c.get("keys", [])) for c in chans)
    names = ", ".join(c.get("name", "?") for c in chans)
    acts = len(clip.get("actions", []))
    return "%d key%s of %d channel%s (%s)%s" % (
        n, "" if n == 1 else "s", len(chans), "" if len(chans) == 1 else "s", names,
        ", %d expression action%s" % (acts, "" if acts == 1 else "s") if acts else "")


def paste_summary(result):
    pairs = ", ".join("%s to %s" % (c["from"], c["to"]) if c["from"] != c["to"] else c["to"]
                      for c in result.get("channels", []))
    n = sum(len(c.get("cps", [])) for c in result.get("channels", []))
    text = "Pasted %d key%s (%s)" % (n, "" if n == 1 else "s", pairs)
    if result.get("actions"):
        text += ", %d expression action%s kept" % (len(result["actions"]),
                                                   "" if len(result["actions"]) == 1 else "s")
    if result.get("dropped"):
        text += "; pasted as plain keys: " + "; ".join(result["dropped"])
    return text


def profile_table(rows):
    """{channel: (min, neutral, max)} from (channel, min, neutral, max) rows."""
    return {name: (float(lo), float(mid), float(hi)) for name, lo, mid, hi in rows}


def with_source_profiles(clip, table):
    """The clip (mien_selection_copy's dict) with the profiles of the channels in `table`
    replaced, so a paste elsewhere maps from them."""
    for ch in clip.get("channels", []):
        if ch.get("name") in table:
            ch["min"], ch["neutral"], ch["max"] = table[ch["name"]]
    return clip


def paste_profiles(table):
    """mien_selection_paste's profiles for the target channels in `table` (None: none)."""
    return {"target": {name: list(p) for name, p in table.items()}} if table else None


def time_pivot(kind, times, current_frame):
    """Where a time scale is centred: 'FIRST' key, 'CURRENT' frame or the selection's 'CENTER'."""
    if kind == 'CURRENT' or not times:
        return float(current_frame)
    if kind == 'CENTER':
        return 0.5 * (min(times) + max(times))
    return float(min(times))


def duration_factor(times, target_duration):
    """The time factor that gives the selection `target_duration` frames; None if it has none."""
    if not times or target_duration <= 0:
        return None
    span = max(times) - min(times)
    return target_duration / span if span > 0 else None


def modal_factor(start_x, x, lo, hi):
    """The factor a horizontal mouse move asks for, and whether it was held at the feasible
    range [lo, hi]: moving right doubles it every MODAL_PIXELS_PER_DOUBLING pixels, left halves."""
    want = 2.0 ** ((x - start_x) / MODAL_PIXELS_PER_DOUBLING)
    got = min(max(want, lo), hi)
    return got, not math.isclose(got, want)


def modal_header(axis, factor, lo, hi, held):
    edge = "  [at the boundary]" if held else ""
    return ("Mien scale %s: x%.3f   feasible x%.3f .. x%.3f%s   (T time, V value, click or Enter "
            "to apply, Esc to cancel)" % (axis, factor, lo, hi, edge))
