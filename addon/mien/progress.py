# SPDX-License-Identifier: GPL-3.0-or-later
"""Progress of work that can keep Blender busy for longer than a moment (building a session from
a long take, Check, Repair): Blender's progress indicator replaces the mouse cursor until the
work is done, so a frozen window reads as busy, not hung."""

import contextlib

import bpy


@contextlib.contextmanager
def progress(steps=1):
    """Yields update(step) for 0 <= step <= steps. Without a window manager (a script run
    without one) nothing is shown."""
    wm = getattr(bpy.context, "window_manager", None)
    if wm is None:
        yield lambda _step: None
        return
    wm.progress_begin(0, max(1, steps))
    try:
        yield wm.progress_update
    finally:
        wm.progress_end()
