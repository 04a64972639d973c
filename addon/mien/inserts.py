# SPDX-License-Identifier: GPL-3.0-or-later
"""Keys inserted or deleted under live enforcement (keyframe_insert, I over a slider, X in an
editor): each becomes mien_cp_insert or mien_cp_remove with the blocking policy, the keys the
engine moves in repair are written back, and when any step has no acceptable repair the model is
rolled back and every channel is shown exactly as it was (paper 3.5)."""

from . import curves, engine, keydiff
from .keydiff import TIME_TOL, VALUE_TOL, near


def _plan(s, chans, cur):
    """Per channel: (index, [(t, v) inserted], [CP ids removed]), found by key time."""
    plan = []
    for i in chans:
        g = s.channels[i].good
        c = cur.get(i)
        gco = g.co if g is not None else curves.floats(0)
        cco = c[0] if c is not None else curves.floats(0)
        ins, rem, _revalued = keydiff.time_diff(gco, cco)
        plan.append((i, [(cco[2 * j], cco[2 * j + 1]) for j in ins],
                     [g.ids[j] for j in rem] if g is not None else []))
    return plan


def _changed_channels(s):
    return {s.by_cid[c] for c in s.model.changed_channels() if c in s.by_cid}


def _apply(s, plan, moves, flags, window):
    """The plan in the engine, then the moved keys (one mien_change); returns the channels
    touched. Raises engine.MienError when a step fails (the model is then part way)."""
    touched = {i for i, _ins, _rem in plan}
    for i, ins, rem in plan:
        for cp in rem:
            s.model.cp_remove(cp, flags, window)
            touched.update(_changed_channels(s))
        for t, v in ins:
            cp = s.model.cp_insert(s.channels[i].cid, float(t), float(v), flags, window)
            touched.update(_changed_channels(s))
            nt, nv = s.model.cp_get(cp)
            if not near(nt, t, TIME_TOL) or not near(nv, v, VALUE_TOL):
                # the engine found room for it elsewhere; the animator put it here
                raise engine.ConflictError(
                    "mien_cp_insert", engine.ERROR_CONFLICT,
                    "the new key cannot stay at frame %g, value %g" % (t, v),
                    {"message": "the new key at frame %g cannot stay where it was put" % t,
                     "requirements": s.model.conflict().get("requirements", [])})
    if moves:
        cps = list(moves)
        s.model.change(cps, [float(moves[c][0]) for c in cps],
                       [float(moves[c][1]) for c in cps], flags, window)
        touched.update(_changed_channels(s))
    return touched


def insert_and_delete(s, chans, cur, moves):
    """Channels `chans` gained or lost keys (cur: {index: (co, sel)} as Blender has them now,
    None for a deleted curve); `moves` {cp: (t, v)} are keys moved in the same update."""
    flags, window = s.policy()
    plan = _plan(s, chans, cur)
    try:
        touched = _apply(s, plan, moves, flags, window)
    except engine.MienError as e:
        conflict = e.conflict if isinstance(e, engine.ConflictError) else {"message": e.message}
        s.rollback()
        for i in chans:
            s.rewrite_from_good(i)
        s.conflict = conflict or {"message": e.message}
        names = ", ".join(s.conflict.get("requirements", []))
        s.status = "Mien: no acceptable repair%s; the last good state is kept" % (
            (" — conflicting: " + names) if names else (": " + e.message))
        return
    for i in sorted(touched):
        s.sync_from_model(i)
    s.version += 1
    s.status = "Mien: %s" % ", ".join(
        "%s %+d key%s" % (s.channels[i].name, len(ins) - len(rem),
                          "" if abs(len(ins) - len(rem)) == 1 else "s")
        for i, ins, rem in plan)
    s.save_state(channels=touched)
