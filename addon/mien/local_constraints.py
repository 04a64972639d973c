# SPDX-License-Identifier: GPL-3.0-or-later
"""Local constraints made from the selected keys (paper 3.4: a one-time constraint between
particular keys): the kinds offered, which keys they take and in what order, and the current
value of the constrained quantity (the range the dialog starts from)."""

from . import engine

KINDS = [
    ('SAME_TIME', "Same Time", "All selected keys at the same time", engine.LOCAL_SAME_TIME),
    ('TIME_DIFF', "Time Gap", "The second key (in time) follows the first by a gap in the range",
     engine.LOCAL_TIME_DIFF),
    ('VALUE_RATIO', "Value Ratio", "Value of the second key divided by the first, in the range",
     engine.LOCAL_VALUE_RATIO),
    ('VALUE_DIFF', "Value Difference", "Value of the second key minus the first, in the range",
     engine.LOCAL_VALUE_DIFF),
    ('TIME_RANGE', "Time Range", "The key's time in the range (frames)", engine.LOCAL_TIME_RANGE),
    ('VALUE_RANGE', "Value Range", "The key's value in the range", engine.LOCAL_VALUE_RANGE),
    ('SPEED', "Speed", "Value change per frame between two keys, in the range", engine.LOCAL_SPEED),
    ('DURATION_RATIO', "Duration Ratio",
     "(t1 - t0) / (t3 - t2) of four keys in time order, in the range", engine.LOCAL_DURATION_RATIO),
]
KIND_CODE = {k[0]: k[3] for k in KINDS}


def _measure_points(kind, pts):
    """Current value of the constrained quantity for keys [(t, v)] in order."""
    if kind == 'TIME_DIFF':
        return pts[1][0] - pts[0][0]
    if kind == 'VALUE_DIFF':
        return pts[1][1] - pts[0][1]
    if kind == 'VALUE_RATIO':
        return pts[1][1] / pts[0][1] if pts[0][1] else None
    if kind == 'TIME_RANGE':
        return pts[0][0]
    if kind == 'VALUE_RANGE':
        return pts[0][1]
    if kind == 'SPEED':
        dt = pts[1][0] - pts[0][0]
        return (pts[1][1] - pts[0][1]) / dt if dt else None
    if kind == 'DURATION_RATIO':
        d = pts[3][0] - pts[2][0]
        return (pts[1][0] - pts[0][0]) / d if d else None
    return None


def selected_points(s):
    """The selected keys as ((t, v), channel index, CP id), in time order, then channel order."""
    return sorted(((s.channel_of_cp(c).good.pos(c), s.cp_channel[c], c) for c in s.selected_cps()),
                  key=lambda x: (x[0][0], x[1]))


def measure(kind, pts):
    """The quantity `kind` constrains, for exactly as many keys as it takes; else None."""
    arity = engine.LOCAL_ARITY[KIND_CODE[kind]]
    if arity <= 0 or len(pts) != arity:
        return None
    return _measure_points(kind, [p[0] for p in pts])


def selection_problem(kind, n):
    """Why n selected keys do not fit `kind` ('' when they do)."""
    arity = engine.LOCAL_ARITY[KIND_CODE[kind]]
    if (arity > 0 and n != arity) or (arity < 0 and n < 2):
        return "%s needs %s selected keys, %d are selected" % (
            kind.replace("_", " ").title(), arity if arity > 0 else "two or more", n)
    return ""


def default_name(s, kind, pts):
    return "%s %s" % (kind.replace("_", " ").lower(), ",".join(s.channels[p[1]].name for p in pts[:2]))
