# SPDX-License-Identifier: GPL-3.0-or-later
"""Live enforcement: what an update of the Key's curves was (a drag, a typed or scripted move, an
inserted or deleted key), its repair by the engine and the edit's life until it is committed,
cancelled or undone.

A drag is a Pending edit (mien_drag_begin) updated on every mouse move from the grabbed keys
alone and committed once its transform has been confirmed; a one-shot change is committed at
once. An edit with no acceptable repair shows the last good state and says why (paper 3.5).
Every function takes the Session (session.py); keys are read through curves.py and written
through the session's methods.
"""

import array
import json
import os
import time

import bpy

from . import curves, engine, inserts, keydiff, notices, persistence
from .keydiff import TIME_TOL, VALUE_TOL, near

DEBUG = bool(os.environ.get("MIEN_DEBUG"))

class Pending:
    """An edit in progress (a drag, or a move typed or scripted), repaired from the good state."""

    def __init__(self, edit, grabbed, start, stop_at_boundary, channels):
        self.edit = edit
        self.grabbed = grabbed          # CP ids, in the order given to mien_drag_begin
        self.start = start              # {cp: (t, v)} before the edit
        self.stop_at_boundary = stop_at_boundary  # a drag: keys stop at the feasible boundary
        self.channels = channels        # indices of channels holding grabbed keys
        self.grab_set = set(grabbed)
        self.dirty = set()              # channels written with a result differing from good
        self.result = {}                # {cp: (t, v)} last written
        self.reached = 1.0
        self.bands = None
        self._statuses = None
        self.statuses_stale = True      # mien_edit_status is read when the overlay draws
        self.by_channel = {}            # channel index -> grabbed CPs in it
        self.op_marker = None
        self.failed = False             # the last update had no acceptable repair
        self.explained = None           # _explain's answer, kept for the same grabbed keys

    @property
    def statuses(self):
        """{cp: (time status, value status)} of the last update, read on demand (the overlay):
        the handler itself does not pay for it on every mouse move."""
        if self.statuses_stale and self.edit.alive:
            try:
                self._statuses = self.edit.statuses()
            except engine.MienError as e:
                print("Mien: the edit's key statuses could not be read: %s" % e.message)
                self._statuses = None
            self.statuses_stale = False
        return self._statuses


def operator_marker():
    """Identity of the last finished operator: changes when a transform confirms. None where
    there is no window manager (a script run without one)."""
    wm = bpy.context.window_manager
    if wm is None:
        return None
    ops = wm.operators
    return (len(ops), ops[-1].as_pointer() if len(ops) else 0)


def process(s, full=False):
    """Look at what changed since the last good state and enforce the requirements."""
    if s.busy:
        return
    s.busy = True
    t0 = time.perf_counter()
    try:
        handled = False
        if s.pending is not None and not full:
            p = s.pending
            # The transform already finished (its operator was registered) yet this update
            # still moves the grabbed keys: the last mouse move and the confirming click
            # were handled in one pass of the event loop, so Blender pushed the "Move" undo
            # step before this repair. Remember the repair for redo, as for one-shot edits.
            marker = operator_marker()
            late = (p.op_marker is not None and marker is not None and marker != p.op_marker)
            before = [] if late else None  # the digest's parts of what Blender shows, unrepaired
            chans = set(p.channels) | set(p.dirty)
            # the F-curve references resolved when the drag began stay valid while it runs
            # (undo, redo and load drop the session); a removed curve raises ReferenceError
            try:
                handled = _continue_pending(s, before)
            except ReferenceError:
                handled = False
            if DEBUG:
                print("mien: late=%s handled=%s marker=%s/%s" % (late, handled, marker, p.op_marker))
            if handled and late and before:
                if s.pending is not None:
                    chans |= set(s.pending.dirty)
                if _memory_parts(s) != before:
                    # the grabbed keys only moved: the session's own record of what it wrote
                    moved = [(ch.path, ch.shown.copy()) for ch in (s.channels[i] for i in sorted(chans))
                             if ch.fcurve is not None and ch.shown is not None]
                    persistence.remember_repair(s.key, persistence.digest_of_parts(before), (), moved)
        if not handled:
            s.resolve()
            _full_scan(s)
    finally:
        s.busy = False
        s.timings.append(time.perf_counter() - t0)
        if DEBUG:
            print("mien: %.2f ms pending=%s %s" % (1000 * s.timings[-1],
                  s.pending is not None, s.status))
        if len(s.timings) > 100000:
            del s.timings[:50000]


def _continue_pending(s, found_parts=None):
    """Fast path during a drag: only the grabbed keys are read, at the array slots they held
    after the last move, so a mouse move costs the same however long the take is. When a
    grabbed slot no longer holds a selected key (Blender re-sorted the array as a key passed
    a neighbour), that channel is read whole and matched by selection and snapshot. Returns
    False when the change is not a continuation of the pending edit. found_parts: a list that
    gets the parts of persistence.digest_key() for the keys as found, before any is written."""
    p = s.pending
    targets = {}
    orders = {}
    found = {}  # channel -> its keys as Blender shows them now
    any_change = False
    for i in p.channels:
        ch = s.channels[i]
        fc = ch.fcurve
        if fc is None:
            return False
        shown = ch.shown
        kp = fc.keyframe_points
        if len(kp) != shown.n:
            return False
        got = {}
        where = shown.index
        for cp in p.by_channel.get(i, ()):
            tv = curves.read_key(kp, where[cp])
            if tv is None:  # re-sorted: another key is in that slot now
                got = None
                break
            got[cp] = tv
        if got is not None:
            co = array.array("f", shown.co) if found_parts is not None else None
            for cp, tv in got.items():
                j = where[cp]
                if tv[0] != shown.co[2 * j] or tv[1] != shown.co[2 * j + 1]:
                    any_change = True
                targets[cp] = tv
                if co is not None:
                    co[2 * j], co[2 * j + 1] = tv
            if co is not None:
                found[i] = (co, None)
            continue
        co, sel, _hl, _hr = curves.read_fcurve(fc, with_handles=False)
        if found_parts is not None:
            found[i] = (co, sel)
        if not keydiff.same(co, shown.co):
            any_change = True
        m = keydiff.match_move(shown.ids, shown.co, co, sel)
        if m is None:
            return False
        ids, _moved = m
        for j in keydiff.selected_indices(sel):
            cp = ids[j]
            if cp not in p.grab_set:
                return False
            targets[cp] = (co[2 * j], co[2 * j + 1])
        if not keydiff.same_ids(ids, shown.ids):
            orders[i] = ids
    if not any_change:
        return False  # something else changed (or a confirm): look at everything
    if any(cp not in targets for cp in p.grabbed):
        return False
    if found_parts is not None:
        found_parts.extend(_memory_parts(s, found))
    if all(targets[cp] == p.start[cp] for cp in p.grabbed) and not orders:
        # every grabbed key is back where it started: a cancelled transform (Blender puts
        # the grabbed keys back, not the repaired ones) or a drag back to the start point.
        # Show the good state and end the edit; a further move starts a new one.
        cancel_pending(s)
        s.status = "Mien: edit cancelled, the last good state is shown"
        return True
    _drag_to(s, targets, orders)
    return True


def _full_scan(s):
    key = s.key
    fcs = curves.shape_key_curves(key)
    cur = {}
    changed = []
    for i, ch in enumerate(s.channels):
        fc = fcs.get(ch.path)
        ch.fcurve = fc
        if fc is None:
            if ch.good is not None and ch.good.n:
                changed.append(i)  # the F-curve was deleted
                cur[i] = None
            continue
        co = s.key_memo.read_co(fc)  # an unchanged curve costs a compare of its memory
        ref = ch.shown if ch.shown is not None else None
        if ref is None:
            if len(co):
                changed.append(i)  # a new F-curve (first key on a slider)
                cur[i] = (co, curves.read_sel(fc))
            continue
        if len(co) != len(ref.co) or not keydiff.same(co, ref.co):
            changed.append(i)
            cur[i] = (co, curves.read_sel(fc))
    if s.pending is not None:
        if not changed:
            return  # the confirm of a drag, or an unrelated update
        commit_pending(s)
        # the shown state is now the good state; compare against it
    if not changed:
        return
    _edit(s, changed, cur)



def _edit(s, changed, cur):
    moves = {}        # cp -> (t, v)
    orders = {}
    selection_move = True
    structural = []   # channels whose key count changed (insert / delete)
    for i in changed:
        ch = s.channels[i]
        c = cur.get(i)
        g = ch.good
        if c is None or g is None or len(c[0]) != len(g.co):
            structural.append(i)
            continue
        co, sel = c
        m = keydiff.match_move(g.ids, g.co, co, sel)
        sel_idx = keydiff.selected_indices(sel)
        if m is not None and m[1]:
            ids, _moved = m
            grabbed_here = [ids[j] for j in sel_idx]
            for j in sel_idx:
                moves[ids[j]] = (co[2 * j], co[2 * j + 1])
            orders[i] = ids
            if not grabbed_here:
                selection_move = False
        else:
            idx = keydiff.index_moves(g.co, co)
            for j in idx:
                moves[g.ids[j]] = (co[2 * j], co[2 * j + 1])
            orders[i] = g.ids
            selection_move = False
    if structural or moves:
        # A one-shot edit (typed value, inserted or deleted key, script): Blender already
        # pushed its undo step with the unrepaired state. (For the first move of a drag the
        # record is harmless: redo of a Move brings back the repaired state anyway.)
        key = s.key
        pre = _memory_parts(s, cur)
        if structural:
            inserts.insert_and_delete(s, structural, cur, moves)
        else:
            _begin(s, moves, orders, stop_at_boundary=selection_move)
        post = _memory_parts(s)
        if post != pre:
            touched = [ch for i, ch in enumerate(s.channels)
                       if ch.fcurve is not None and (i in changed or pre[i] != post[i])]
            # Keys only moved: the session's own record of what it wrote (reading the curves
            # whole again would cost the first move of a drag over long curves most of its time).
            moved = [] if structural else [(ch.path, ch.shown.copy()) for ch in touched if ch.shown is not None]
            read = [ch.fcurve for ch in touched if structural or ch.shown is None]
            persistence.remember_repair(key, persistence.digest_of_parts(pre), read, moved)


def _memory_parts(s, cur=None):
    """Per channel, the part of persistence.digest_key() it would read from Blender, taken from
    what this session knows Blender shows (cur: channels just read) without reading any
    F-curve; a snapshot's part is kept with it, so only the channels read cost anything."""
    parts = []
    for i, ch in enumerate(s.channels):
        if ch.fcurve is None:
            parts.append(persistence.co_digest(None))
        elif cur is not None and cur.get(i) is not None:
            parts.append(persistence.co_digest(cur[i][0]))
        elif ch.shown is not None:
            parts.append(ch.shown.digest())
        else:
            parts.append(persistence.co_digest(curves.floats(0)))
    return parts


def _begin(s, moves, orders, stop_at_boundary):
    grabbed = list(moves)
    for cp in grabbed:  # Blender shows these where the user put them: rewrite them too
        s.channels[s.cp_channel[cp]].diff.add(cp)
    start = {}
    chans = set()
    for cp in grabbed:
        i = s.cp_channel[cp]
        chans.add(i)
        start[cp] = s.channels[i].good.pos(cp)
    flags, window = s.policy()
    try:
        edit = s.model.drag_begin(grabbed, flags, window)
    except engine.ConflictError as e:
        _fail(s, e.conflict or {"message": e.message}, orders)
        return
    p = Pending(edit, grabbed, start, stop_at_boundary, sorted(chans))
    for cp in grabbed:
        p.by_channel.setdefault(s.cp_channel[cp], []).append(cp)
    p.op_marker = operator_marker()
    try:
        p.bands = edit.feasible()
    except engine.MienError as e:  # the edit goes on; only the overlay lacks its bands
        print("Mien: the feasible ranges of the grabbed keys could not be read: %s" % e.message)
        p.bands = None
    s.pending = p
    _drag_to(s, moves, orders)
    if s.pending is not None and not stop_at_boundary:
        commit_pending(s)  # a typed or scripted value: done at once


def _drag_to(s, targets, orders):
    p = s.pending
    for cp in p.grabbed:  # the transform rewrote these: they must be written again
        s.channels[s.cp_channel[cp]].diff.add(cp)
    ts = [float(targets[cp][0]) for cp in p.grabbed]
    vs = [float(targets[cp][1]) for cp in p.grabbed]
    flags = engine.DRAG_STOP_AT_BOUNDARY if p.stop_at_boundary else 0
    try:
        reached = p.edit.update(ts, vs, flags)
    except engine.ConflictError as e:
        _fail(s, e.conflict or {"message": e.message}, orders, pending=p)
        return
    changes = p.edit.changes()
    # judge from the result itself, not only from *out_reached: where did the keys get?
    wanted = [cp for cp in p.grabbed if not (near(targets[cp][0], p.start[cp][0], TIME_TOL) and
                                               near(targets[cp][1], p.start[cp][1], VALUE_TOL))]
    short = [cp for cp in wanted if not (near(changes.get(cp, p.start[cp])[0], targets[cp][0], TIME_TOL)
                                         and near(changes.get(cp, p.start[cp])[1], targets[cp][1], VALUE_TOL))]
    stuck = [cp for cp in wanted if cp not in changes]
    if p.stop_at_boundary and wanted and len(stuck) == len(wanted):
        _fail(s, _explain(s, p), orders, pending=p)
        return
    if short and reached >= 1.0:
        reached = 0.999
    if not p.stop_at_boundary:
        # all or nothing: every edited key must be where it was put (up to the grid)
        for cp in p.grabbed:
            t, v = changes.get(cp, p.start[cp])
            if not near(t, targets[cp][0], TIME_TOL) or not near(v, targets[cp][1], VALUE_TOL):
                _fail(s, {"message": "the key at frame %g cannot go to (%g, %g)" % (
                    p.start[cp][0], targets[cp][0], targets[cp][1]),
                    "requirements": _explain(s, p).get("requirements", [])},
                    orders, pending=p)
                return
    write = {}
    for cp, tv in changes.items():
        write.setdefault(s.cp_channel[cp], {})[cp] = tv
    touched = set(write) | p.dirty | set(orders)
    for i in touched:
        order = orders.get(i)
        if order is None:
            order = s.channels[i].shown.ids
        s.show(i, order, write.get(i, {}))
    p.dirty = set(write)
    p.failed = False
    p.result = changes
    p.reached = reached
    p.statuses_stale = True
    if reached < 1.0:
        c = s.model.conflict()
        s.conflict = c
        names = ", ".join(c.get("requirements", [])) if c else ""
        s.status = "Mien: stopped at the feasible boundary%s" % (
            (" (" + names + ")") if names else "")
    else:
        s.status = "Mien: repaired %d key%s" % (len(changes), "" if len(changes) == 1 else "s")


def _explain(s, p):
    """Why the grabbed keys cannot move: the engine's last conflict, else the requirements
    whose constraints touch them."""
    c = s.model.conflict() or {}
    if c.get("requirements") and "unknown requirement" not in c.get("requirements"):
        return c
    if p.explained is not None:
        return p.explained  # the same grabbed keys: the same requirements stand in the way
    names = []
    try:
        by_id = notices.requirement_names(s.model)
        names = [by_id.get(i, "") for i in s.model.cp_requirements(p.grabbed)]
        grabbed_at = {(s.channels[s.cp_channel[cp]].name, p.start[cp][0]) for cp in p.grabbed}
        for loc in json.loads(s.model.state_json()).get("locals", []):
            if not loc.get("posed", True):
                continue
            at = {(c.get("channel"), float(c.get("time", 0))) for c in loc.get("cps", [])}
            if at & grabbed_at and loc.get("name") not in names:
                names.append(loc.get("name"))
    except engine.MienError as e:  # the conflict's own message is still given
        print("Mien: the requirements in the way could not be listed: %s" % e.message)
    p.explained = {"message": c.get("message") or "no acceptable repair for this move",
                   "requirements": [n for n in names if n] or list(c.get("requirements", []))}
    return p.explained


def _fail(s, conflict, orders, pending=None):
    """No acceptable repair: show the last good state exactly and say why."""
    for i, ch in enumerate(s.channels):
        if ch.good is None:
            continue
        if i in orders or (pending is not None and (i in pending.dirty or i in pending.channels)):
            s.restore_good(i, orders.get(i))
    if pending is not None:
        pending.dirty = set()
        pending.result = {}
        pending.reached = 0.0
        pending.failed = True
    s.conflict = conflict or {}
    names = ", ".join(s.conflict.get("requirements", []))
    s.status = "Mien: no acceptable repair%s; the last good state is kept" % (
        (" — conflicting: " + names) if names else "")


def commit_pending(s, sort=False):
    """Make the pending edit's result the good state. The shown arrays hold exactly what was
    written; with sort (no transform running any more) channels left out of time order by a
    clamped key are sorted and re-read."""
    p = s.pending
    if p is None:
        return
    s.pending = None
    if p.failed:
        # Blender shows the good state (restored); the edit's last result is not wanted
        p.edit.cancel()
        return
    try:
        notice = notices.repair_notice(s, p)  # before the commit: the model still holds the old keys
    except engine.MienError as e:  # the edit goes on; only the notice is missing
        print("Mien: what the repair changed could not be described: %s" % e.message)
        notice = ""
    try:
        p.edit.commit()
    except engine.MienError as e:
        s.status = "Mien: could not commit the edit: %s" % e.message
        s.rollback()
        return
    if notice:
        s.status = s.notice = notice
    s.version += 1
    for i in set(p.dirty) | set(p.channels):
        ch = s.channels[i]
        if ch.shown is None:
            continue
        ch.good = ch.shown.copy()
        ch.diff = set()
        if sort and ch.fcurve is not None and not keydiff.is_sorted_times(ch.good.co):
            if keydiff.same(curves.read_co(ch.fcurve), ch.shown.co):
                s.sort_channel(i)
    s.save_state(cps=p.grab_set.union(p.result))


def poll_transform_end(s):
    """Called from a timer: once the transform that made the pending edit has finished
    (a new operator was registered), commit it. True while an edit is still pending."""
    p = s.pending
    if p is None:
        return False
    marker = operator_marker()
    if marker is not None and p.op_marker is not None and marker != p.op_marker:
        return finish_transform(s)
    return True


def finish_transform(s):
    """The transform that made the pending edit has finished: commit the edit, unless its keys
    moved again after the last update (that move is enforced first). True while an edit is
    still pending."""
    p = s.pending
    if p is None:
        return False
    s.resolve()
    for i in p.channels:
        ch = s.channels[i]
        if ch.fcurve is None:
            return True
        if not keydiff.same(curves.read_co(ch.fcurve), ch.shown.co):
            process(s)
            return s.pending is not None
    commit_pending(s, sort=True)
    return False


def cancel_pending(s):
    p = s.pending
    if p is None:
        return
    s.pending = None
    for i in set(p.dirty) | set(p.channels):
        s.restore_good(i)
    p.edit.cancel()
