# SPDX-License-Identifier: GPL-3.0-or-later
"""Where Blender's events reach Mien: the depsgraph handler that enforces the requirements on
every edit of the active object's Key, the timer that commits a drag once its transform is
confirmed, undo, redo, load and save, and the status bar message of a refused edit."""

import time

import bpy
from bpy.app.handlers import persistent

from . import engine, persistence
from .sessions import (drop_sessions, all_sessions, flush, get_session, other_slots_changed,
                       resync_sessions, settings_of, tag_redraw, take_read_at_undo,
                       target_object)

_status_clear_at = [0.0]


def set_status(text, seconds=6.0):
    """Show text in every window's status bar; cleared after a while."""
    for win in bpy.context.window_manager.windows:
        win.workspace.status_text_set(text)
    _status_clear_at[0] = time.monotonic() + seconds
    if not bpy.app.timers.is_registered(_clear_status):
        bpy.app.timers.register(_clear_status, first_interval=seconds)


def _clear_status():
    if time.monotonic() < _status_clear_at[0] - 0.05:
        return _status_clear_at[0] - time.monotonic()
    for win in bpy.context.window_manager.windows:
        win.workspace.status_text_set(None)
    return None


def show_notice(s):
    """The status bar line of what the last repair did that was not asked for, once."""
    if s.notice:
        set_status(s.notice, seconds=10.0)
        print(s.notice)
        s.notice = ""


def _poll_pending():
    """Timer while an edit is pending: commit it once its transform has been confirmed."""
    busy = False
    for s in all_sessions():
        try:
            if s.poll_transform_end():
                busy = True
            show_notice(s)
        except (engine.MienError, ReferenceError, RuntimeError) as e:
            # its curves or Key are gone; the timer goes on for the other sessions
            print("Mien: the edit in progress could not be finished: %s" % e)
    if busy:
        return 0.1
    tag_redraw()
    return None


# ---------------------------------------------------------------------- handlers
@persistent
def on_depsgraph_update(scene, depsgraph):
    fresh = take_read_at_undo()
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
    if other_slots_changed(key) and s.pending is None:
        return  # the object's or mesh's own curves in the shared action moved, not the Key's
    if key.name in fresh and s.pending is None:
        return  # undo or redo's own update: its curves were just compared (resync.py)
    status_before = s.status
    s.process()
    if s.pending is not None and not bpy.app.timers.is_registered(_poll_pending):
        bpy.app.timers.register(_poll_pending, first_interval=0.1)
    if s.status and s.status != status_before and "no acceptable" in s.status:
        set_status(s.status)
        print(s.status)
    show_notice(s)
    if s.status != status_before:
        _store_conflict(s_props, s.conflict)


def _store_conflict(props, conflict):
    msg = conflict.get("message", "") if conflict else ""
    names = ", ".join(conflict.get("requirements", [])) if conflict else ""
    # ID property writes from a depsgraph handler are fine; keep them cheap
    if props.last_conflict != msg:
        props.last_conflict = msg
    if props.last_conflict_requirements != names:
        props.last_conflict_requirements = names


@persistent
def on_undo_redo(*_args):
    # F-curve references are dead; the Key's state property came back with the data
    resync_sessions()


@persistent
def on_redo(*_args):
    obj = target_object()
    if obj is not None and engine.available() and get_session(obj=obj, create=False) is None:
        persistence.reapply_repair(obj.data.shape_keys)
    resync_sessions(redo=True)  # a session shows its own repairs again


@persistent
def on_load_post(*_args):
    drop_sessions()
    if not engine.available():
        engine.load()
    if not engine.available():
        print("Mien: " + engine.load_error())
    elif not any(scene.mien.enabled for scene in bpy.data.scenes):
        engine.release_kept_memory()  # no session is to be built in this file: its blocks are not needed


@persistent
def on_save_pre(*_args):
    flush()
    for s in all_sessions():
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
    if engine.available():
        engine.release_kept_memory()  # the dropped sessions' models: nothing will reuse their blocks
