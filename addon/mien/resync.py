# SPDX-License-Identifier: GPL-3.0-or-later
"""Keeping a session across Blender's undo and redo.

Undo and redo replace the Key's curves and its state property (persistence.py) with those of an
undo step, and kill every F-curve reference. Building the session again from them costs a whole
take's load, every channel posed again. Instead the keys that differ from the session's good
state are taken back into the model as they are: removed, inserted and moved with every other
key held (all the protections of a blocking policy), so each call is a check of a state the
model knew rather than a repair; a channel those calls cannot make exactly equal to Blender's
keys is loaded again whole (mien_channel_set_cps, as Session.build() loads every channel). The
result is kept only when it is what a build would give: the same shape keys with the same
slider ranges, every touched channel's CPs equal to its keys, and the model's state
(mien_state_json, which names the keys of local constraints and expression actions by channel
and frame) equal to the text on the Key. Otherwise the session is dropped and the next use
builds it from scratch.

Nothing here writes a curve: Blender's undo restored them exactly, and they stay so.
"""

import json

from . import curves, engine, keydiff, persistence
from .channel_state import read_snap

# A bound on the keys taken back one engine call each (an undone Repair of a whole take can
# change every key): beyond it the session is built again.
MAX_CHANGED_KEYS = 100000
# Keys of one channel removed and inserted one engine call each; a channel with more is loaded
# again whole (one mien_channel_set_cps costs about as much as a few dozen removes).
MAX_KEYS_REINSERTED = 32
HOLD_ALL = engine.BLOCK_KEEP_TIMING | engine.BLOCK_KEEP_VALUES
reloaded = []  # channels the last undo or redo loaded again whole (tests and benchmarks read it)


def _same_channels(s, key):
    """The Key has the session's channels, in its order, with the same slider ranges."""
    blocks = curves.channel_blocks(key)
    return len(blocks) == len(s.channels) and all(
        kb.name == ch.name and float(kb.slider_min) == ch.vmin and float(kb.slider_max) == ch.vmax
        for kb, ch in zip(blocks, s.channels))


def read_keys(s):
    """Every channel's keys as Blender has them: co arrays, None where there is no F-curve."""
    s.resolve()
    return [None if ch.fcurve is None else s.key_memo.read_co(ch.fcurve) for ch in s.channels]


def changed_channels(s, cos):
    """{channel index: co} of the channels whose keys cos differ from the good state, or None
    when the difference is not one of keys (a curve appeared or went away)."""
    changed = {}
    for i, (ch, co) in enumerate(zip(s.channels, cos)):
        g = ch.good
        if co is None or g is None:
            if (co is None) != (g is None):
                return None
            continue
        if not keydiff.same(co, g.co):
            if not keydiff.is_sorted_times(co):
                return None  # build() would sort it first (FCurve.update): let it
            changed[i] = co
    return changed


def _difference(g, co):
    """(removed CPs, inserted (t, v), moved {cp: (t, v)}) from good snapshot g to keys co."""
    if len(co) == len(g.co):
        moved = {g.ids[j]: (co[2 * j], co[2 * j + 1]) for j in keydiff.index_moves(g.co, co)}
        return [], [], moved
    ins, rem, revalued = keydiff.time_diff(g.co, co)
    moved = {g.ids[a]: (co[2 * b], co[2 * b + 1]) for a, b in revalued}
    return [g.ids[j] for j in rem], [(co[2 * j], co[2 * j + 1]) for j in ins], moved


def _edit_model(s, changed):
    """The differences as engine calls with everything else held: the moved keys set where they
    are (one mien_change, which keeps them the same CPs); those it could not put exactly there
    (it rounds a value onto the grid, and a capture's values lie between) and the keys gone are
    removed, and they and the new keys inserted in time order. Returns the channels the engine
    changed (partners of paired requirements included); raises engine.MienError."""
    touched = set(changed)
    diffs = {i: _difference(s.channels[i].good, co) for i, co in changed.items()}
    moved = {cp: tv for _rem, _ins, m in diffs.values() for cp, tv in m.items()}

    def engine_changed():
        touched.update(s.by_cid[c] for c in s.model.changed_channels() if c in s.by_cid)

    if moved:
        cps = list(moved)
        try:
            s.model.change(cps, [float(moved[c][0]) for c in cps],
                           [float(moved[c][1]) for c in cps], HOLD_ALL)
            engine_changed()
        except engine.MienError:
            pass  # nothing changed: every moved key is taken out and put back below
    for i, (removed, inserted, moves) in diffs.items():
        cid = s.channels[i].cid
        off = {cp: tv for cp, tv in moves.items()
               if tuple(keydiff.f32(x) for x in s.model.cp_get(cp)) != tuple(tv)}
        if len(removed) + len(off) + len(inserted) > MAX_KEYS_REINSERTED:
            continue  # left different: _take_back loads it again
        for cp in removed + list(off):
            s.model.cp_remove(cp, HOLD_ALL)
            engine_changed()
        for t, v in sorted(inserted + list(off.values())):
            s.model.cp_insert(cid, float(t), float(v), HOLD_ALL)
            engine_changed()
    return touched


def _take_back(s, changed):
    """Make the model's CPs of the changed channels Blender's keys: by edits where they give
    exactly those keys, by a reload of the channel where not (named in `reloaded`)."""
    del reloaded[:]
    try:
        touched = _edit_model(s, changed)
    except engine.MienError:
        touched = set(range(len(s.channels)))  # part way: any channel may differ now
    for i in sorted(touched):
        ch = s.channels[i]
        if ch.fcurve is None:
            continue
        co = changed.get(i)
        if co is None:
            co = curves.read_co(ch.fcurve)
        ids, ts, vs = s.model.channel_get_cps(ch.cid)
        if keydiff.same_keys(ts, vs, co):
            if ch.good is not None and keydiff.same_ids(ids, ch.good.ids) and keydiff.same(co, ch.good.co):
                continue
            ch.show_good(read_snap(ch.fcurve, ids))
            s.cp_channel.set_channel(i, ids)
        else:
            s.reload_channel(i)
            reloaded.append(ch.name)


def _without_posed(doc):
    """A parsed state with every posed flag taken out (what posing or withdrawing changes)."""
    out = dict(doc)
    out["texts"] = [{k: v for k, v in t.items() if k != "posed"} for t in doc.get("texts", ())]
    for part in ("locals", "actions"):
        out[part] = [{k: v for k, v in e.items() if k != "posed"} for e in doc.get(part, ())]
    return out


def _text_requirements(model):
    """{origin: [requirement ids in load order]} of the model's live requirements."""
    out = {}
    for r in model.requirements().get("requirements", []):
        out.setdefault(r.get("origin"), []).append(r["id"])
    return {origin: sorted(ids) for origin, ids in out.items()}


def _pose_as_saved(s, text):
    """When the saved state differs from the model's only in which requirements of its texts
    are posed (a set posed or withdrawn), pose and withdraw them so (no CP moves). False when
    the difference is another (the state is then restored whole after the keys)."""
    try:
        have, want = json.loads(s.last_state), json.loads(text)
    except (TypeError, ValueError):
        return False
    if _without_posed(have) != _without_posed(want) or have.get("locals") != want.get("locals") \
            or have.get("actions") != want.get("actions"):
        return False
    ids = _text_requirements(s.model)
    flips = []
    for old, new in zip(have["texts"], want["texts"]):
        if old.get("posed") == new.get("posed"):
            continue
        live = [p for p in old.get("posed", ()) if p is not None]
        mine = ids.get(old.get("origin"), [])
        if len(live) != len(mine) or len(old["posed"]) != len(new.get("posed", ())):
            return False  # requirements of this origin that are not the text's own
        at = iter(mine)
        for was, now in zip(old["posed"], new["posed"]):
            if (was is None) != (now is None):
                return False
            rid = next(at) if was is not None else None
            if was != now:
                flips.append((rid, now))
    for rid, posed in flips:
        engine.requirement_posed(s.model, rid, posed)
    return True


def after_undo(s, redo=False):
    """Bring session s in line with the curves and state Blender's undo or redo restored (with
    redo, after showing a repair remembered for it again: persistence.py). True when the
    session is kept (then it is exactly what a build would give); False when it must be built
    again (its model may then be part way and must not be used)."""
    s.forget_pending()
    key = s.key
    if key is None:
        return False
    if not _same_channels(s, key):
        if redo:
            persistence.reapply_repair(key)
        return False
    cos = read_keys(s)
    if redo and persistence.reapply_repair(key, persistence.digest_of(cos)):
        cos = read_keys(s)
    text = persistence.saved_state(key)
    if text is None:
        return False  # the step is older than any saved state: only a build knows it
    changed = changed_channels(s, cos)
    if changed is None or sum(len(co) // 2 for co in changed.values()) > MAX_CHANGED_KEYS:
        return False
    for i, ch in enumerate(s.channels):
        if i not in changed and ch.good is not None:
            ch.show_good(ch.good)  # an edit dropped part way showed other keys
    # a change of the requirements: their pose flags before the keys (the keys Blender brought
    # back were accepted under the flags it brought back), the rest after them (the state
    # names its CPs by frame)
    requirements = text != s.last_state
    if requirements and _pose_as_saved(s, text):
        requirements = False
    _take_back(s, changed)
    # the Key's state is the model's (a reload drops the local constraints on the channel's
    # keys, a key taken out and put back those on it: the state names them by frame)
    state = s.model.state_json()
    if state != text and requirements:
        s.model.state_restore(text)  # on the model's CPs: no channel is loaded again
        state = s.model.state_json()
    if state != text:
        return False
    s.state_saved(text)
    s.version += 1
    s.status = ""
    return True
