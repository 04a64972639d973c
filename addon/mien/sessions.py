# SPDX-License-Identifier: GPL-3.0-or-later
"""The sessions of the open file, one per Key datablock, and the scene settings they work under.

Everything that needs the session of the active object asks get_session(); loading a file and
reloading the library drop them all (drop_sessions), and the next use builds them again from the
curves and the state saved on the Key. Undo and redo keep each session that resync.py can bring
in line with the restored curves and state, and drop the others.
"""

import bpy

from . import compat, engine, resync
from .progress import progress
from .session import Session

_sessions = {}   # Key datablock name -> Session
_messages = {}   # Key datablock name -> build error of the last attempt
_other_digests = {}  # Key datablock name -> digest of the other slots' curves of its shared action
_read_at_undo = set()  # Key datablock names: see take_read_at_undo()


def settings_of(scene):
    return getattr(scene, "mien", None)


def policy_of(scene):
    s = settings_of(scene)
    if s is None:
        return engine.BLOCK_LOCAL, 24.0, False
    flags = 0
    if s.block_local:
        flags |= engine.BLOCK_LOCAL
    if s.block_left_to_right:
        flags |= engine.BLOCK_LEFT_TO_RIGHT
    if s.block_keep_timing:
        flags |= engine.BLOCK_KEEP_TIMING
    if s.block_keep_values:
        flags |= engine.BLOCK_KEEP_VALUES
    if s.keep_violations:
        flags |= engine.BLOCK_KEEP_VIOLATIONS
    return flags, float(s.window), bool(s.enabled)


def _settings_fn():
    return policy_of(bpy.context.scene)


def target_object(context=None):
    ctx = context or bpy.context
    obj = getattr(ctx, "object", None) or getattr(ctx, "active_object", None)
    if obj is None:
        vl = getattr(ctx, "view_layer", None)
        obj = vl.objects.active if vl else None
    if obj is None or obj.type != 'MESH' or obj.data.shape_keys is None:
        return None
    return obj


def get_session(context=None, create=True, obj=None):
    """The session of the active object's Key, built on first use."""
    if not engine.available():
        return None
    obj = obj or target_object(context)
    if obj is None:
        return None
    key = obj.data.shape_keys
    s = _sessions.get(key.name)
    if s is not None:
        if bpy.data.shape_keys.get(key.name) is None:
            _sessions.pop(key.name, None)
            s = None
        else:
            return s
    if not create:
        return None
    try:
        with progress():  # reading a long take and loading it into the engine takes a while
            s = Session(obj, _settings_fn)
    except (engine.MienError, RuntimeError) as e:
        _messages[key.name] = str(e)
        return None
    _messages.pop(key.name, None)
    _sessions[key.name] = s
    if not bpy.app.timers.is_registered(_finish_builds):
        bpy.app.timers.register(_finish_builds, first_interval=0.0)
    return s


def _finish_builds():
    """Timer: a slice of what the builds left for Blender's idle moments (Session.finish_build),
    again at the next one while work is left."""
    left = False
    for name, s in list(_sessions.items()):
        try:
            left = s.finish_build() or left
        except (engine.MienError, ReferenceError, RuntimeError) as e:
            print("Mien: the session of %s could not finish its build: %s" % (name, e))
    return 0.0 if left else None


def session_error(obj):
    if obj is None or obj.data.shape_keys is None:
        return ""
    return _messages.get(obj.data.shape_keys.name, "")


def drop_sessions():
    """Forget every session and the edits in progress (Blender's curves are left as they are:
    undo, redo or a load has replaced them already)."""
    for s in _sessions.values():
        s.forget_pending()
    _sessions.clear()
    if bpy.app.timers.is_registered(_finish_builds):
        bpy.app.timers.unregister(_finish_builds)  # nothing left to finish
    _other_digests.clear()
    _read_at_undo.clear()


def _keep_matching(redo, why):
    """Keep the sessions that resync.py can bring in line with the curves and state the Keys
    hold now, drop the others."""
    for name, s in list(_sessions.items()):
        try:
            kept = resync.after_undo(s, redo)
        except (engine.MienError, ReferenceError, RuntimeError) as e:
            print("Mien: the session of %s is built again %s: %s" % (name, why, e))
            kept = False
        if not kept:
            s.forget_pending()
            del _sessions[name]
    _other_digests.clear()


def resume_sessions():
    """Enforcement switched on again: a session kept while it was off takes the curves as they
    are now (edits made meanwhile are neither repaired nor reverted; the session is kept only
    when it is then what a build would give), instead of a build that poses every requirement
    on every channel again."""
    _keep_matching(False, "as enforcement starts")
    _read_at_undo.clear()


def resync_sessions(redo=False):
    """After undo or redo: keep the sessions that match the restored data again (resync.py),
    drop the others. redo: show the repairs Mien remembered for redo again first."""
    _keep_matching(redo, "after undo")
    _read_at_undo.clear()
    _read_at_undo.update(_sessions)
    if _sessions and not bpy.app.timers.is_registered(_forget_read_at_undo):
        bpy.app.timers.register(_forget_read_at_undo, first_interval=0.0)


def take_read_at_undo():
    """The Keys whose curves undo or redo has just read whole, once: the depsgraph update that
    undo itself causes needs no comparison of every curve again. Emptied by that update, or by
    the event loop going on (a timer) when none came."""
    keys = set(_read_at_undo)
    _read_at_undo.clear()
    return keys


def _forget_read_at_undo():
    _read_at_undo.clear()
    return None  # once


def all_sessions():
    return list(_sessions.values())


def flush():
    """Commit every pending edit (before saving, checking, or from tests)."""
    for s in list(_sessions.values()):
        if s.pending is not None:
            s.process(full=True)
            s.commit_pending(sort=True)


def tag_redraw():
    wm = bpy.context.window_manager
    for win in wm.windows:
        for area in win.screen.areas:
            if area.type in {'GRAPH_EDITOR', 'DOPESHEET_EDITOR'}:
                area.tag_redraw()


def other_slots_changed(key):
    """With an action shared by the object, mesh and Key (4.4+), an edit of any of their curves
    updates the Action and the Key alike: tell the others' edits apart by their curves' digest."""
    if not compat.shared_action(key):
        _other_digests.pop(key.name, None)
        return False
    d = compat.other_slots_digest(key)
    before = _other_digests.get(key.name)
    _other_digests[key.name] = d
    return before is not None and d != before
