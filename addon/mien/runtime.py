# SPDX-License-Identifier: GPL-3.0-or-later
"""Sessions, application handlers and timers: where Blender's events reach the engine."""

import bpy
from bpy.app.handlers import persistent

from . import compat, engine
from .session import Session

_sessions = {}   # Key datablock name -> Session
_messages = {}   # Key datablock name -> build error of the last attempt
_status_clear_at = [0.0]
_other_digests = {}  # Key datablock name -> digest of the other slots' curves of its shared action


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
        s = Session(obj, _settings_fn)
    except (engine.MienError, RuntimeError) as e:
        _messages[key.name] = str(e)
        return None
    _messages.pop(key.name, None)
    _sessions[key.name] = s
    return s


def session_error(obj):
    if obj is None or obj.data.shape_keys is None:
        return ""
    return _messages.get(obj.data.shape_keys.name, "")


def drop_sessions():
    for s in _sessions.values():
        if s.pending is not None:
            try:
                s.pending.edit.cancel()
            except Exception:
                pass
            s.pending = None
    _sessions.clear()
    _other_digests.clear()


def sessions():
    return dict(_sessions)


def flush(context=None):
    """Commit every pending edit (before saving, checking, or from tests)."""
    for s in list(_sessions.values()):
        if s.pending is not None:
            s.process(full=True)
            s.commit_pending(sort=True)


def set_status(text, seconds=6.0):
    """Show text in every window's status bar; cleared after a while."""
    import time
    for win in bpy.context.window_manager.windows:
        try:
            win.workspace.status_text_set(text)
        except Exception:
            pass
    _status_clear_at[0] = time.monotonic() + seconds
    if not bpy.app.timers.is_registered(_clear_status):
        bpy.app.timers.register(_clear_status, first_interval=seconds)


def _clear_status():
    import time
    if time.monotonic() < _status_clear_at[0] - 0.05:
        return _status_clear_at[0] - time.monotonic()
    for win in bpy.context.window_manager.windows:
        try:
            win.workspace.status_text_set(None)
        except Exception:
            pass
    return None


def tag_redraw():
    wm = bpy.context.window_manager
    for win in wm.windows:
        for area in win.screen.areas:
            if area.type in {'GRAPH_EDITOR', 'DOPESHEET_EDITOR'}:
                area.tag_redraw()


def _poll_pending():
    """Timer while an edit is pending: commit it once its transform has been confirmed."""
    busy = False
    for s in list(_sessions.values()):
        try:
            if s.poll_transform_end():
                busy = True
        except Exception as e:  # never let a timer die silently in a loop
            print("Mien: %s" % e)
    if busy:
        return 0.1
    tag_redraw()
    return None


# ---------------------------------------------------------------------- handlers
@persistent
def on_depsgraph_update(scene, depsgraph):
    s_props = settings_of(scene)
    if s_props is None or not s_props.enabled or not engine.available():
        return
    obj = target_object()
    if obj is None:
        return
    key = obj.data.shape_keys
    action = key.animation_data.action if key.animation_data else None
    relevant = False
    for u in depsgraph.updates:
        idd = u.id.original if hasattr(u.id, "original") else u.id
        if idd == key or (action is not None and idd == action):
            relevant = True
            break
    if not relevant:
        return
    s = get_session(obj=obj)
    if s is None:
        return
    if _other_slots_changed(key) and s.pending is None:
        return  # the object's or mesh's own curves in the shared action moved, not the Key's
    status_before = s.status
    s.process()
    if s.pending is not None and not bpy.app.timers.is_registered(_poll_pending):
        bpy.app.timers.register(_poll_pending, first_interval=0.1)
    if s.status and s.status != status_before and "no acceptable" in s.status:
        try:
            set_status(s.status)
        except Exception:
            pass
        print(s.status)
    if s.status != status_before:
        s_props_last = s.conflict
        _store_conflict(scene, s_props_last)


def _other_slots_changed(key):
    """With an action shared by the object, mesh and Key (4.4+), an edit of any of their curves
    updates the Action and the Key alike: tell the others' edits apart by their curves' digest."""
    if not compat.shared_action(key):
        _other_digests.pop(key.name, None)
        return False
    d = compat.other_slots_digest(key)
    before = _other_digests.get(key.name)
    _other_digests[key.name] = d
    return before is not None and d != before


def _store_conflict(scene, conflict):
    props = settings_of(scene)
    if props is None:
        return
    try:
        msg = conflict.get("message", "") if conflict else ""
        names = ", ".join(conflict.get("requirements", [])) if conflict else ""
        # ID property writes from a depsgraph handler are fine; keep them cheap
        if props.last_conflict != msg:
            props.last_conflict = msg
        if props.last_conflict_requirements != names:
            props.last_conflict_requirements = names
    except Exception:
        pass


@persistent
def on_undo_redo(*_args):
    # F-curve references are dead; the Key's state property came back with the data
    drop_sessions()


@persistent
def on_redo(*_args):
    drop_sessions()
    from .session import reapply_repair
    obj = target_object()
    if obj is not None and engine.available():
        try:
            if reapply_repair(obj.data.shape_keys):
                print("Mien: redo brought back an edit Mien had repaired; the repair is shown again")
        except Exception as e:
            print("Mien: %s" % e)


@persistent
def on_load_post(*_args):
    drop_sessions()
    if not engine.available():
        engine.load()
    if not engine.available():
        print("Mien: " + engine.load_error())


@persistent
def on_save_pre(*_args):
    flush()
    for s in list(_sessions.values()):
        s.save_state()


HANDLERS = (
    ("depsgraph_update_post", on_depsgraph_update),
    ("undo_post", on_undo_redo),
    ("redo_post", on_redo),
    ("load_post", on_load_post),
    ("save_pre", on_save_pre),
)


def register():
    for name, fn in HANDLERS:
        lst = getattr(bpy.app.handlers, name)
        if fn not in lst:
            lst.append(fn)


def unregister():
    for name, fn in HANDLERS:
        lst = getattr(bpy.app.handlers, name)
        while fn in lst:
            lst.remove(fn)
    if bpy.app.timers.is_registered(_poll_pending):
        bpy.app.timers.unregister(_poll_pending)
    drop_sessions()
