# SPDX-License-Identifier: GPL-3.0-or-later
"""One Mien session per Key datablock: the engine model built from the Key's shape-key curves, the
last good state of every channel, and the mirror between the two.

The session is what the rest of the add-on works through: operators, panels, the overlay and
the handlers use its methods and its read-only attributes (``model``, ``channels``,
``cp_channel``, ``status``, ``pending``). Whatever changes Blender's curves goes through the
writers here (show, restore_good, sync_from_model, rewrite_from_good), which go through
curves.py; live enforcement (enforcement.py) decides what to write.
"""

import array
import time

import bpy

from . import compat, curves, engine, enforcement, keydiff, persistence
from .channel_state import Channel, Snap, read_snap
from .engine_load import EngineLoad
from .cp_map import CpChannels

# Up to this many keys of a channel are written one by one (cost independent of the take's
# length); more, or a changed order, and the whole channel is written in bulk.
MAX_KEYWISE_WRITE = 256


class Session:
    def __init__(self, obj, settings):
        self.object_name = obj.name
        self.key_name = obj.data.shape_keys.name
        self.settings = settings  # callable returning (policy flags, window, enabled)
        self.model = None
        self.channels = []
        self.by_name = {}
        self.by_cid = {}
        self.cp_channel = CpChannels()
        self.pending = None       # enforcement.Pending while an edit is in progress
        self.status = ""          # one line for the status bar / panel
        self.notice = ""          # what the last repair did unasked, for the status bar once
        self.conflict = {}        # last conflict (mien_conflict_json)
        self.build_error = ""
        self.busy = False         # inside process(): the writes it makes are not new edits
        self.timings = []         # seconds spent per processed update (for the benchmark)
        self.last_state = None    # mien_state_json of the model as the Key holds it
        self.state_refs = None    # (CPs, channel indices) last_state names, found on first use
        self.state_writes = 0     # serialisations by save_state (tests read it)
        self.version = 0          # bumped whenever the good state changes (for drawing caches)
        self.key_memo = curves.KeyMemo()  # the keys last read, while Blender's memory holds them
        self.unfinished = False   # finish_build() has work left
        self._memo_left = []      # channels whose curves finish_build() has still to note
        self.build()

    # ------------------------------------------------------------------ Blender access
    @property
    def key(self):
        return bpy.data.shape_keys.get(self.key_name)

    def resolve(self):
        """Re-resolve F-curves by name (references die on undo, redo and load)."""
        key = self.key
        if key is None:
            raise RuntimeError("shape-key datablock %r no longer exists" % self.key_name)
        paths = curves.shape_key_curves(key)
        for ch in self.channels:
            ch.fcurve = paths.get(ch.path)
        return key

    def policy(self):
        flags, window, _enabled = self.settings()
        return flags, window

    # ------------------------------------------------------------------ building
    def _new_model(self):
        """A model with one empty engine channel per channel of the session."""
        render = bpy.context.scene.render
        model = engine.Model(fps=render.fps / (render.fps_base or 1.0))
        for ch in self.channels:
            ch.cid = model.channel_add(ch.name, ch.vmin, ch.vmax,
                                       curves.neutral_value(ch.vmin, ch.vmax))
        self.model = model
        self.by_cid = {ch.cid: i for i, ch in enumerate(self.channels)}
        self.cp_channel = CpChannels()

    def _take_keys(self, loaded, firsts=None):
        """The model's CPs of the channels `loaded` ([(index, snap)]) become the snaps' keys, in
        one engine call (nothing is loaded when it fails); each snap is its channel's good state.
        `firsts`: what that call returned when it was made already (EngineLoad)."""
        if firsts is None:
            firsts = self.model.channels_set_keys([self.channels[i].cid for i, _ in loaded],
                                                  [snap.co for _, snap in loaded])
        for (i, snap), first in zip(loaded, firsts):
            n = len(snap.co) // 2
            snap.renumber(range(first, first + n))
            self.channels[i].show_good(snap)
            self.cp_channel.set_range(i, first, n)
        self.state_refs = None  # the channels' CPs are new

    def _take_keys_one_by_one(self, loaded):
        """What the build does when the engine refuses the channels loaded together: each channel
        alone, sorted by time first where Blender holds it unsorted, so that only the channels
        that cannot be loaded stay out. Returns their errors."""
        errors = []
        for i, snap in loaded:
            ch = self.channels[i]
            if not keydiff.is_sorted_times(snap.co):
                ch.fcurve.update()  # sorts the keys (and recalculates handles)
                snap = read_snap(ch.fcurve, (), with_selection=False)
            try:
                self._take_keys([(i, snap)])
            except engine.MienError as e:
                ch.error = e.message
                errors.append("%s: %s" % (ch.name, e.message))
        return errors

    def reload_channel(self, i):
        """Load channel i again from its F-curve as build() does (its keys get new CPs)."""
        self._take_keys([(i, read_snap(self.channels[i].fcurve, ()))])

    def _restore_state(self, text, what):
        try:
            self.model.state_restore(str(text))
        except engine.MienError as e:
            self._state_restored(what, e)
            return
        self._state_restored(what, None)

    def _state_restored(self, what, error):
        """After mien_state_restore (`error`: what it raised): show the channels it changed."""
        if error is not None:
            self.build_error = "; ".join(x for x in (self.build_error, "%s: %s" % (what, error.message)) if x)
            return
        for cid in self.model.changed_channels():  # it moves no key; pairing may add some
            self.sync_from_model(self.by_cid[cid])

    def build(self):
        """Create the model from the Key's curves and restore the saved state. The engine loads
        the keys and restores the state on a worker thread while this one reads the handles."""
        key = self.key
        if key is None:
            raise RuntimeError("object %r has no shape keys" % self.object_name)
        self.channels = [Channel(kb.name, float(kb.slider_min), float(kb.slider_max))
                         for kb in curves.channel_blocks(key)]
        self.by_name = {ch.name: i for i, ch in enumerate(self.channels)}
        self.pending = None
        self._new_model()
        self.resolve()
        curved = [i for i, ch in enumerate(self.channels) if ch.fcurve is not None]
        cos = [curves.read_co(self.channels[i].fcurve) for i in curved]
        text = persistence.saved_state(key)
        load = EngineLoad(self.model, [self.channels[i].cid for i in curved], cos, text)
        load.start()
        try:
            handles = [curves.read_handles(self.channels[i].fcurve) for i in curved]
        finally:
            load.join()
        load.raise_unexpected()
        loaded = [(i, Snap((), co, hl, hr, None)) for i, co, (hl, hr) in zip(curved, cos, handles)]
        what = "saved Mien state could not be restored"
        if load.firsts is not None:
            self._take_keys(loaded, load.firsts)
            self.build_error = ""
            if text is not None:
                self._state_restored(what, load.restore_error)
        else:
            self.build_error = "; ".join(self._take_keys_one_by_one(loaded))
            if text is not None:
                self._restore_state(text, what)
        self.last_state = self.model.state_json()
        self.version += 1
        self.unfinished = True
        self._memo_left = curved[::-1]

    def finish_build(self, budget=0.008):
        """What a build leaves for Blender's idle moments (a timer), so that switching
        enforcement on does not wait for it: the key memo of every curve (a read and a copy of
        its key memory, 50 ms at 52 x 7652 keys), which lets the first update find the changed
        curve without reading every key; and the engine's work buffers, which its first edit on
        a thread grows to the model's size (15-25 ms there), grown by an edit begun and
        cancelled. A slice at a time, so that no idle moment is a pause: curves until `budget`
        seconds are spent, then the buffers in a call of their own unless the budget is left.
        Returns whether work is left. An update before the end reads the curves not noted yet."""
        if not self.unfinished or self.pending is not None:
            return False
        self.resolve()
        start = time.perf_counter()
        while self._memo_left:
            ch = self.channels[self._memo_left.pop()]
            if ch.fcurve is not None:
                self.key_memo.read_co(ch.fcurve)
            if time.perf_counter() - start > budget:
                return True
        self.unfinished = False
        cp = next((ch.good.ids[0] for ch in self.channels if ch.good is not None and ch.good.n), None)
        try:
            if cp is not None:
                self.model.drag_begin([cp], *self.policy()).cancel()
        except engine.MienError:
            pass  # no room for that key: the first drag grows the buffers
        return False

    def rollback(self):
        """Roll the model back to the good snapshots and the last saved state (after a change
        of several steps failed part way)."""
        self._new_model()
        self._take_keys([(i, ch.good) for i, ch in enumerate(self.channels) if ch.good is not None])
        if self.last_state:
            self._restore_state(self.last_state, "state could not be restored after a rollback")

    def save_state(self, cps=None, channels=None):
        """Store mien_state_json on the Key (saved with the .blend, restored by undo). After an
        edit of keys, `cps` (CPs moved, inserted or removed) and `channels` (indices of channels
        whose CPs may have changed in any way) say what it touched: the state names CPs only
        by channel and time, so when it names none of those it is the text on the Key already
        and is not serialised again."""
        key = self.key
        if key is None:
            return
        if (cps is not None or channels is not None) and self._state_unchanged(key, cps, channels):
            return
        self.last_state = self.model.state_json()
        self.state_refs = None
        self.state_writes += 1
        persistence.store_state(key, self.last_state)

    def state_saved(self, text):
        """The Key holds `text`, which is the model's state (after undo or redo: the CPs it
        names may have other ids now)."""
        self.last_state = text
        self.state_refs = None

    def _state_unchanged(self, key, cps, channels):
        if self.last_state is None or persistence.saved_state(key) != self.last_state:
            return False
        if self.state_refs is None:
            self.state_refs = persistence.state_cps(self.last_state, self.model, self.by_name,
                                                    self.channels)
        if self.state_refs is None:
            return False
        named_cps, named_channels = self.state_refs
        return not (named_cps.intersection(cps or ()) or named_channels.intersection(channels or ()))

    # ------------------------------------------------------------------ writing keys
    def show(self, i, order, pos):
        """Show channel i: slots in `order` (CP ids by array index), CPs in `pos` at the given
        (t, v), all others at their good positions; handles move with their keys."""
        ch = self.channels[i]
        touch = set(pos) | ch.diff
        if keydiff.same_ids(order, ch.shown.ids) and len(touch) <= MAX_KEYWISE_WRITE:
            self._show_keywise(ch, touch, pos)
        else:
            self._show_bulk(ch, order, pos)
        ch.diff = set(pos)

    def _show_keywise(self, ch, touch, pos):
        """Few keys to touch in an unchanged order: key by key (cost independent of the take)."""
        g, shown = ch.good, ch.shown
        where, gi = shown.index, g.index
        kp = ch.fcurve.keyframe_points
        shown.own_arrays()
        co, hl, hr = shown.co, shown.hl, shown.hr
        shown._digest = None
        for cp in touch:
            j = where.get(cp)
            k = gi.get(cp)
            if j is None or k is None:
                continue
            gt, gv = g.co[2 * k], g.co[2 * k + 1]
            t, v = pos.get(cp, (gt, gv))
            dt, dv = t - gt, v - gv
            co[2 * j], co[2 * j + 1] = t, v
            hl[2 * j], hl[2 * j + 1] = g.hl[2 * k] + dt, g.hl[2 * k + 1] + dv
            hr[2 * j], hr[2 * j + 1] = g.hr[2 * k] + dt, g.hr[2 * k + 1] + dv
            curves.write_key(kp, j, co, hl, hr)

    def _show_bulk(self, ch, order, pos):
        """The whole channel in bulk: the good keys laid out in `order`, then `pos` applied."""
        g, shown = ch.good, ch.shown
        co, hl, hr = array.array("f", g.co), array.array("f", g.hl), array.array("f", g.hr)
        if keydiff.same_ids(order, g.ids):
            order = g.ids
            where = g.index
        else:
            gi = g.index
            f, l = keydiff.diff_span(array.array("q", order), array.array("q", g.ids))
            for j in range(f, l):
                k = gi[order[j]]
                co[2 * j], co[2 * j + 1] = g.co[2 * k], g.co[2 * k + 1]
                hl[2 * j], hl[2 * j + 1] = g.hl[2 * k], g.hl[2 * k + 1]
                hr[2 * j], hr[2 * j + 1] = g.hr[2 * k], g.hr[2 * k + 1]
            order = list(order)
            where = {}
            for cp in pos:
                k = gi.get(cp)
                if k is not None:
                    where[cp] = k if order[k] == cp else order.index(cp)
        for cp, (t, v) in pos.items():
            j = where.get(cp)
            if j is None:
                continue
            dt, dv = t - co[2 * j], v - co[2 * j + 1]
            co[2 * j], co[2 * j + 1] = t, v
            hl[2 * j] += dt
            hl[2 * j + 1] += dv
            hr[2 * j] += dt
            hr[2 * j + 1] += dv
        curves.write_keys(ch.fcurve, co, hl, hr)
        if shown.ids is not order:
            shown.renumber(order)
        shown.co, shown.hl, shown.hr = co, hl, hr
        shown._digest = None

    def restore_good(self, i, order=None):
        ch = self.channels[i]
        if ch.good is None:
            return
        self.show(i, order if order is not None else ch.good.ids, {})

    def _ensure_fcurve(self, i):
        ch = self.channels[i]
        if ch.fcurve is None:
            ch.fcurve = compat.new_fcurve(self.key, ch.path)
        return ch.fcurve

    def sync_from_model(self, i):
        """Make channel i in Blender equal the model's CPs (after inserts, removes, repairs):
        keys the model lacks are removed, keys it adds are inserted (Blender gives them their
        handles), and every key is put at its exact place with its handles moved along. Only
        the keys that differ are touched; the others are compared at C speed."""
        ch = self.channels[i]
        ids, ts, vs = self.model.channel_get_cps(ch.cid)
        if not ids and ch.fcurve is None:
            ch.show_good(None)
            self.cp_channel.drop_channel(i)
            return
        fc = self._ensure_fcurve(i)
        want = curves.floats(2 * len(ids))  # as Blender will hold them
        want[0::2], want[1::2] = array.array("f", ts), array.array("f", vs)
        co = curves.read_co(fc)
        old = ch.good
        if old is not None and keydiff.same(co, want) and keydiff.same(co, old.co) \
                and keydiff.same_ids(ids, old.ids):
            ch.show_good(old)  # nothing of this channel changed (a partner of a changed channel)
            return
        blender_only, model_only, _revalued = keydiff.time_diff(want, co)
        if blender_only or model_only:
            self._match_keys(fc, old, co, ids, ts, vs, blender_only, model_only)
            co = curves.read_co(fc)
        hl, hr = curves.read_handles(fc)
        if len(co) != len(want):
            curves.resize(fc, len(ids))  # slot by slot, as a last resort
            co, _sel, hl, hr = curves.read_fcurve(fc, with_selection=False)
        slots = keydiff.differing_items(co, want, 2)  # slot j holds CP ids[j]
        for j in slots:
            t, v = want[2 * j], want[2 * j + 1]
            dt, dv = t - co[2 * j], v - co[2 * j + 1]
            co[2 * j], co[2 * j + 1] = t, v
            hl[2 * j] += dt
            hl[2 * j + 1] += dv
            hr[2 * j] += dt
            hr[2 * j + 1] += dv
        self.cp_channel.set_channel(i, ids)
        if not slots:
            ch.show_good(Snap(ids, co, hl, hr, curves.read_sel(fc)))
            return
        curves.write_keys(fc, co, hl, hr)
        fc.update()  # automatic handles follow their keys
        ch.show_good(read_snap(fc, ids))

    @staticmethod
    def _match_keys(fc, old, co, ids, ts, vs, blender_only, model_only):
        """Remove the keys (slots of co) whose time the model lacks and insert the CPs (indices
        of ids) Blender lacks, but a CP the model moved in time keeps its key: the key at its
        old time stays (with its handles) and is moved by the slot pass after."""
        where = old.index if old is not None else {}
        old_times = set()
        for j in model_only:
            k = where.get(ids[j])
            if k is not None:
                old_times.add(old.co[2 * k])
        curves.remove_key_slots(fc, [j for j in blender_only if co[2 * j] not in old_times])
        moved_from = old_times.intersection(co[2 * j] for j in blender_only)
        for j in model_only:
            k = where.get(ids[j])
            if k is None or old.co[2 * k] not in moved_from:
                curves.insert_key(fc, ts[j], vs[j])
        fc.update()

    def sync_all_from_model(self):
        """After the model changed as a whole (requirements loaded, an expression inserted, a
        state restored, which may add CPs): bring Blender in line."""
        for i, ch in enumerate(self.channels):
            ids, ts, vs = self.model.channel_get_cps(ch.cid)
            g = ch.good
            unchanged = g is not None and keydiff.same_keys(ts, vs, g.co)
            if unchanged:
                if not keydiff.same_ids(ids, g.ids):
                    g.renumber(ids)
                    ch.show_good(g)
                    self.cp_channel.set_channel(i, ids)
                continue
            if ids or g is not None:
                self.sync_from_model(i)

    def rewrite_from_good(self, i):
        """Put channel i back exactly as the good snapshot (after a failed insert or delete)."""
        ch = self.channels[i]
        g = ch.good
        if g is None:
            if ch.fcurve is not None:
                compat.remove_fcurve(self.key, ch.fcurve)
                ch.fcurve = None
            ch.show_good(None)
            return
        fc = self._ensure_fcurve(i)
        inserted, deleted, _revalued = keydiff.time_diff(g.co, curves.read_co(fc))
        curves.remove_key_slots(fc, inserted)
        for j in deleted:
            curves.insert_key(fc, g.co[2 * j], g.co[2 * j + 1], free_handles=True)
        curves.write_keys(fc, g.co, g.hl, g.hr, g.sel)  # sorted by time, as g is
        ch.show_good(g)

    def sort_channel(self, i):
        """Sort channel i's keys by time (a clamped key left them out of order) and take the
        sorted curve as the good state."""
        ch = self.channels[i]
        ch.fcurve.update()
        ids, _ts, _vs = self.model.channel_get_cps(ch.cid)
        ch.show_good(read_snap(ch.fcurve, ids))

    # ------------------------------------------------------------------ operations
    def model_changed(self):
        """After a change of the model as a whole (requirements, an expression, a local
        constraint): show it in Blender, and save it."""
        self.sync_all_from_model()
        self.version += 1
        self.save_state()

    def apply_edit(self, edit):
        """Commit a pending engine edit (mien_solve) and write its changes."""
        changes = edit.changes()
        chans = sorted({self.cp_channel[cp] for cp in changes if cp in self.cp_channel})
        edit.commit()
        for i in chans:
            self.sync_from_model(i)
        self.version += 1
        self.save_state(cps=changes)
        return changes

    def selected_cps(self, selected_curves=False):
        """Selected keys of all mapped channels, as CP ids (in channel, time order).
        selected_curves: of the selected F-curves only (an editor selects the curve of every
        key it selects; reading one flag per curve is far cheaper than every key's)."""
        out = []
        self.resolve()
        for ch in self.channels:
            if ch.fcurve is None or ch.shown is None or (selected_curves and not ch.fcurve.select):
                continue
            sel = curves.read_sel(ch.fcurve)
            if len(sel) != ch.shown.n:
                continue
            out.extend(ch.shown.ids[j] for j in keydiff.selected_indices(sel))
        return out

    def select_keys(self, i, sel):
        """Select exactly the keys of channel i flagged in sel (a list of bools)."""
        ch = self.channels[i]
        curves.select_keys(ch.fcurve, sel)
        ch.good.sel = array.array("b", [1 if x else 0 for x in sel])
        ch.shown.sel = array.array("b", ch.good.sel)

    def channel_of_cp(self, cp):
        return self.channels[self.cp_channel[cp]]

    # ------------------------------------------------------------------ live enforcement
    def process(self, full=False):
        """Look at what changed since the last good state and enforce the requirements."""
        enforcement.process(self, full)

    def commit_pending(self, sort=False):
        enforcement.commit_pending(self, sort)

    def cancel_pending(self):
        enforcement.cancel_pending(self)

    def forget_pending(self):
        """Drop the edit in progress in the engine without touching Blender's curves."""
        if self.pending is not None:
            self.pending.edit.cancel()
            self.pending = None

    def poll_transform_end(self):
        return enforcement.poll_transform_end(self)

    def finish_transform(self):
        return enforcement.finish_transform(self)
