# SPDX-License-Identifier: GPL-3.0-or-later
"""Check and Repair of a session's animation: what the operators of the same names do.

Check sends every animated channel's curve to the engine (one mien_check_curves call; curves.py
says what is taken between the keys, by the rule mien-check's export follows too) and lists the
engine's violations in the scene's settings; a listed violation can be jumped to. Repair asks
the engine for the closest animation meeting every posed requirement (mien_solve_keeping) and
applies it, or only lists what it would change.
"""

import json

import bpy

from . import curves, engine, keydiff
from .progress import progress

VIEW_MARGIN = 30.0  # frames shown around a violation when jumping to it


def checked_channels(s):
    """Indices of the session's channels that have an F-curve (after s.resolve())."""
    return [i for i, ch in enumerate(s.channels) if ch.fcurve is not None]


def sample_between_keys(s, channels):
    """Send the curves of these channels between their keys to the engine: the next check
    reports each exact Bezier peak and each sampled value outside its range. A channel whose
    curve cannot leave the straight lines between its keys has its earlier samples removed."""
    batch = []
    for i in channels:
        ch = s.channels[i]
        if ch.fcurve is None or ch.good is None or ch.good.n < 2:
            continue
        b = curves.BetweenKeys(ch.fcurve)
        batch.append((ch.cid, b.co, b.handle_left, b.handle_right, b.interpolation, b.samples))
    s.model.check_curves(batch)


def _number(x):
    """A measured value or bound of the report: null (not a finite number) is shown as 0."""
    return 0.0 if x is None else float(x)


def fill_violations(props, report):
    """The engine's check report into the scene's violation list (the panel and jump use it)."""
    props.violations.clear()
    for v in report.get("violations", []):
        item = props.violations.add()
        item.requirement = str(v.get("requirement", ""))
        item.source = str(v.get("source", ""))
        item.set_name = str(v.get("set", ""))
        item.scope = str(v.get("scope", ""))
        item.kind = str(v.get("kind", ""))
        item.channels = ", ".join(str(c) for c in v.get("channels", []))
        frames = v.get("frames", [])
        item.frames = ", ".join("%g" % f for f in frames[:6]) + (" ..." if len(frames) > 6 else "")
        item.frames_json = json.dumps(frames)
        item.cps_json = json.dumps(v.get("cps", []))
        item.measured = _number(v.get("measured"))
        allowed = v.get("allowed") or [None, None]
        item.allowed_lo, item.allowed_hi = _number(allowed[0]), _number(allowed[1])
    props.checked = int(report.get("checked", 0))
    props.violations_index = -1


def run_check(s, props):
    """Check the whole animation now and list the violations; returns the engine's report."""
    with progress(3) as step:
        s.resolve()
        sample_between_keys(s, checked_channels(s))
        step(1)
        report = s.model.check()
        step(2)
        fill_violations(props, report)
    return report


def check_summary(report):
    n = len(report.get("violations", []))
    return n, "%d violation%s (%d constraints checked)" % (n, "" if n == 1 else "s",
                                                          report.get("checked", 0))


# ---------------------------------------------------------------------- jump to a violation
def _violation_selection(s, cps, names, frames):
    """Per channel with keys: (index, its keys' selection, the channel is involved)."""
    wanted_channels = {s.cp_channel[cp] for cp in cps if cp in s.cp_channel}
    fs = {keydiff.f32(f) for f in frames}
    out = []
    for i, ch in enumerate(s.channels):
        if ch.fcurve is None or ch.good is None:
            continue
        sel = [cp in cps for cp in ch.good.ids]
        if not cps and ch.name in names and frames:
            sel = [x or ch.good.co[2 * j] in fs for j, x in enumerate(sel)]
        out.append((i, sel, any(sel) or i in wanted_channels))
    return out


def _with_neighbours(ch, sel):
    """sel and the keys within VIEW_MARGIN frames of the selected ones (to frame the view)."""
    times = ch.good.co[0::2]
    chosen = [t for t, x in zip(times, sel) if x]
    if not chosen:
        return list(sel)
    lo, hi = min(chosen) - VIEW_MARGIN, max(chosen) + VIEW_MARGIN
    return [x or lo <= t <= hi for t, x in zip(times, sel)]


def jump_to_violation(context, s, item):
    """Go to the violation's first frame and select exactly its keys in the Graph Editor."""
    frames = json.loads(item.frames_json or "[]")
    if frames:
        context.scene.frame_set(int(round(min(frames))))
    if s is None:
        return
    s.resolve()
    cps = set(json.loads(item.cps_json or "[]"))
    names = [c.strip() for c in item.channels.split(",") if c.strip()]
    chosen = _violation_selection(s, cps, names, frames)
    for i, sel, involved in chosen:
        ch = s.channels[i]
        ch.fcurve.select = involved
        curves.select_keys(ch.fcurve, _with_neighbours(ch, sel))
    if chosen:
        frame_selected_keys(context)
    for i, sel, _involved in chosen:  # the selection the user gets: exactly the violation's keys
        s.select_keys(i, sel)


def frame_selected_keys(context):
    """Scroll and zoom every Graph Editor onto the selected keys: on a long take the violation
    would otherwise be a few pixels of a zoomed-out view. True if some editor was framed."""
    framed = False
    for win in context.window_manager.windows:
        for area in win.screen.areas:
            if area.type != 'GRAPH_EDITOR':
                continue
            region = next((r for r in area.regions if r.type == 'WINDOW'), None)
            if region is None:
                continue
            try:
                with context.temp_override(window=win, area=area, region=region):
                    bpy.ops.graph.view_selected()
                framed = True
            except RuntimeError as e:  # e.g. no window in background mode
                print("Mien: could not frame the violation: %s" % e)
    return framed


# ---------------------------------------------------------------------- repair
REPAIR_KEEP = engine.BLOCK_KEEP_TIMING | engine.BLOCK_KEEP_VALUES | engine.BLOCK_LEFT_TO_RIGHT


def _repair_lines(s, changes):
    """{channel index: [keys changed, largest time change, largest value change]}."""
    lines = {}
    for cp, (t, v) in changes.items():
        i = s.cp_channel.get(cp)
        if i is None:
            continue
        t0, v0 = s.channels[i].good.pos(cp)
        ln = lines.setdefault(i, [0, 0.0, 0.0])
        ln[0] += 1
        ln[1] = max(ln[1], abs(t - t0))
        ln[2] = max(ln[2], abs(v - v0))
    return lines


def repair(s, props, flags, frame, dry_run):
    """Repair the animation (or, dry_run, only list what would change) keeping what the policy
    flags protect (Keep Timing, Keep Values, Left to Right from `frame`); the summary goes
    into props. Raises engine.MienError (a ConflictError when nothing meets the requirements)."""
    with progress(2) as step:
        edit = s.model.solve_keeping(flags & REPAIR_KEEP, float(frame))
        step(1)
        try:
            return _repair_with(s, props, edit, dry_run)
        finally:
            edit.cancel()


def _repair_with(s, props, edit, dry_run):
    """The summary of a repair found (dry_run), or the repair written."""
    changes = edit.changes()
    lines = _repair_lines(s, changes)
    props.repair_lines.clear()
    for i in sorted(lines):
        item = props.repair_lines.add()
        item.channel = s.channels[i].name
        item.keys, item.largest_time, item.largest_value = lines[i]
    props.repair_summary = "%s %d key%s in %d channel%s" % (
        "Repair would change" if dry_run else "Repair changed", len(changes),
        "" if len(changes) == 1 else "s", len(lines), "" if len(lines) == 1 else "s")
    if not dry_run:
        s.apply_edit(edit)
        props.violations.clear()
        props.checked = -1
    return props.repair_summary
