# SPDX-License-Identifier: GPL-3.0-or-later
"""What a repair did that the animator did not ask for, in one line for the status bar: keys
moved beyond the grabbed keys' neighbours and the requirements they were moved for, and the old
violations an edit kept (Keep Violations). Read from the pending edit and the model before the
edit is committed."""

import bisect

from . import engine, keydiff


def requirement_names(model):
    """{requirement id: name} of the model's requirements, from one read of them."""
    return {r.get("id"): r.get("name", "") for r in model.requirements().get("requirements", [])}


def _joined(names, ids, at_most=3):
    names = [names.get(i) or "requirement %d" % i for i in ids]
    return ", ".join(names[:at_most]) + (" and %d more" % (len(names) - at_most)
                                         if len(names) > at_most else "")


def _window_keys(s, p, window):
    """CPs of the grabbed keys' channels within `window` frames of a grabbed key."""
    out = []
    for i in p.channels:
        good = s.channels[i].good
        times = good.co[0::2]
        for cp in p.by_channel.get(i, ()):
            t = p.start[cp][0]
            lo, hi = bisect.bisect_left(times, t - window), bisect.bisect_right(times, t + window)
            out.extend(good.ids[lo:hi])
    return out


def repair_notice(s, p):
    """What the pending edit's repair did that the animator did not ask for, in one line ('' when
    nothing): keys moved beyond the grabbed keys' neighbours with the requirements they were
    moved for (said to be broken there before the edit when they were), and, when violations
    are kept, the requirements already broken next to the edit and left so. Called with the
    model still at the state before the edit."""
    extra = keydiff.beyond_neighbours(p.result, p.grab_set, s.cp_channel,
                                      lambda i: (s.channels[i].good.ids, s.channels[i].good.index))
    parts = []
    names = {}
    if extra:
        cps = [cp for i in sorted(extra) for cp in extra[i]]
        broken_before = s.model.cp_requirements(cps, violated=True)
        why = broken_before or s.model.cp_requirements(cps)
        names = requirement_names(s.model) if why else names
        where = ", ".join("%d key%s in %s" % (len(extra[i]), "" if len(extra[i]) == 1 else "s",
                                              s.channels[i].name) for i in sorted(extra))
        parts.append("also moved %s%s%s" % (where, " to meet " + _joined(names, why) if why else "",
                                          " (broken there before this edit)" if broken_before else ""))
    flags, window = s.policy()
    if flags & engine.BLOCK_KEEP_VIOLATIONS:
        kept = s.model.cp_requirements(_window_keys(s, p, window), violated=True)
        if kept:
            names = names or requirement_names(s.model)
            parts.append("left %s broken as before (Keep Violations; Check lists where)" % _joined(names, kept))
    return ("Mien " + "; ".join(parts)) if parts else ""
