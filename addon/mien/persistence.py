# SPDX-License-Identifier: GPL-3.0-or-later
"""Mien's state in the .blend and across undo and redo.

The engine's state (requirements, their posed flags, expressions, actions, local constraints:
mien_state_json) is an ID property of the Key, so it is saved with the file and Blender's undo
brings it back with the curves. Loading a file drops the sessions; the next use builds them
again from the curves and this property. Undo and redo keep a session when its model can take
the restored keys back and then has this state (resync.py), and drop it otherwise.

Redo needs one more thing. A one-shot edit (a typed value, an inserted or deleted key, a script)
is repaired after Blender pushed its undo step, so that step holds the unrepaired curves and a
redo would bring them back. Mien remembers, per unrepaired state, what its repair made of it,
and the redo handler shows the repair again.
"""

import json

from . import compat, curves

STATE_PROPERTY = "mien_state"  # ID property on the Key: mien_state_json, saved in the .blend

MAX_REDO_REPAIRS = 64
_redo_repairs = {}  # (Key name, digest of the unrepaired curves) -> (curves, state) repaired


def saved_state(key):
    """The state text stored on the Key, or None."""
    text = key.get(STATE_PROPERTY)
    return str(text) if text else None


def store_state(key, text):
    if key.get(STATE_PROPERTY) != text:
        key[STATE_PROPERTY] = text


def state_references(text):
    """The (channel name, time) of every CP a saved state names: the keys its local
    constraints, expression actions and local requirements of texts are bound to."""
    doc = json.loads(text)
    groups = [entry.get("cps") or () for part in ("locals", "actions") for entry in doc.get(part, ())]
    groups += [cps or () for t in doc.get("texts", ()) for cps in t.get("local_cps", ())]
    return {(ref["channel"], float(ref["time"])) for cps in groups for ref in cps}


def state_cps(text, model, by_name, channels):
    """(CP ids, channel indices) of the CPs the state `text` names, or None when one of them is
    not in `model`. The engine writes each CP's time exactly (a JSON double), so they are
    found by equality."""
    refs = state_references(text)
    named_channels = {by_name.get(name) for name, _t in refs}
    if None in named_channels:
        return None
    at = {}
    for i in named_channels:
        ids, ts, _vs = model.channel_get_cps(channels[i].cid)
        at.update(((channels[i].name, t), cp) for cp, t in zip(ids, ts))
    named_cps = {at.get(ref) for ref in refs}
    if None in named_cps:
        return None
    return named_cps, named_channels


def digest_key(key):
    """Identity of the Key's key positions (not selection): to recognise a state on redo."""
    paths = curves.shape_key_curves(key)
    fcs = (paths.get(curves.data_path(kb.name)) for kb in curves.channel_blocks(key))
    return digest_of(None if fc is None else curves.read_co(fc) for fc in fcs)


def digest_of(cos):
    """digest_key() from the keys already read: one co array per channel, None for no curve."""
    return digest_of_parts(co_digest(co) for co in cos)


def co_digest(co):
    """One channel's part of digest_of() (None: no curve); a session keeps it per snapshot."""
    return hash(b"-" if co is None else co.tobytes())


def digest_of_parts(parts):
    return hash(tuple(parts))


def remember_repair(key, before_digest, fcurves=(), moved=()):
    """The Key's curves as a repair left them, for the state `before_digest`: `fcurves` read
    whole from Blender; `moved`, (data path, Snap) of curves whose keys the repair only moved,
    as the session wrote them (no read: a drag's first move does this, over long curves). A
    redo writes those keys' positions and handles back over the same keys, whose
    interpolation and handle types the undo step already holds."""
    if before_digest is None:
        return
    whole = {fc.data_path: curves.read_full(fc) for fc in fcurves}
    _redo_repairs[(key.name, before_digest)] = (whole, dict(moved), key.get(STATE_PROPERTY))
    while len(_redo_repairs) > MAX_REDO_REPAIRS:
        _redo_repairs.pop(next(iter(_redo_repairs)))


def reapply_repair(key, digest=None):
    """After redo: if this state is one Mien had repaired, show the repair again. digest: the
    state's digest_key(), when the keys have been read already."""
    if not any(name == key.name for name, _digest in _redo_repairs):
        return False
    hit = _redo_repairs.get((key.name, digest_key(key) if digest is None else digest))
    if hit is None:
        return False
    whole, moved, state = hit
    targets = {path: compat.find_fcurve(key, path) for path in moved}
    if any(fc is None or len(fc.keyframe_points) != moved[path].n for path, fc in targets.items()):
        return False  # not the keys the repair moved: nothing is written
    for path, d in whole.items():
        fc = compat.find_fcurve(key, path) or compat.new_fcurve(key, path)
        curves.write_full(fc, d)  # exactly as remembered: no FCurve.update()
    for path, snap in moved.items():
        curves.write_keys(targets[path], snap.co, snap.hl, snap.hr, snap.sel)
    if state is not None:
        key[STATE_PROPERTY] = state
    print("Mien: redo brought back an edit Mien had repaired; the repair is shown again")
    return True
