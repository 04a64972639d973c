# SPDX-License-Identifier: GPL-3.0-or-later
"""Mien: keeps facial shape-key animation inside declared requirements while you edit it.

Constraint-based facial animation after Zs. Ruttkay (CWI INS-R9907, 1999). The engine is libmien
(C++, loaded with ctypes by engine.py); this package is the Blender side. docs/design.md says
which module holds what.
"""

bl_info = {
    "name": "Mien",
    "author": "Mien contributors",
    "version": (0, 1, 0),
    "blender": (3, 4, 0),
    "location": "Graph Editor / Dope Sheet > Sidebar > Mien",
    "description": "Keeps shape-key animation inside declared requirements while you move, "
                   "insert and delete keys; checks and repairs takes",
    "doc_url": "",
    "category": "Animation",
}

if "bpy" in locals():
    import importlib
    for _m in ("engine", "compat", "curves", "keydiff", "persistence", "inserts", "enforcement",
               "session", "sessions", "checking", "local_constraints", "handlers", "props", "ops",
               "ui", "overlay", "lipsync", "lipsync_ops", "lipsync_ui", "lipsync_overlay",
               "selection", "selection_profiles", "selection_ops"):
        if _m in locals():
            importlib.reload(locals()[_m])

import bpy  # noqa: E402

from . import engine  # noqa: E402
from . import (compat, curves, keydiff, persistence, inserts, enforcement,  # noqa: E402,F401
               session, sessions, checking, local_constraints, handlers, props, ops, ui, overlay,
               selection, selection_ops)
from . import lipsync, lipsync_ops, lipsync_ui, lipsync_overlay  # noqa: E402,F401

_modules = (props, ops, ui, selection_ops, overlay, handlers, lipsync_ops, lipsync_ui, lipsync_overlay)


def register():
    if not engine.load():
        # The add-on still registers: the panel shows this message and a Reload button.
        print("Mien: " + engine.load_error())
    else:
        print("Mien: libmien %s loaded from %s" % (engine.version_string(), engine.library_path()))
    for m in _modules:
        m.register()


def unregister():
    for m in reversed(_modules):
        m.unregister()
