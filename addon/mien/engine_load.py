# SPDX-License-Identifier: GPL-3.0-or-later
"""The engine's part of building a session, on a worker thread, so that Blender's reading of
the curves and the engine's loading overlap (no bpy here: the thread touches no Blender data)."""

import threading

from . import engine


class EngineLoad(threading.Thread):
    """Every channel's keys in one change (mien_channels_set_keys), then the saved state. The
    engine's calls let go of Python's lock (ctypes), so the main thread reads the handles from
    Blender meanwhile (a fifth of a build on a long take). Results: `firsts` (None when the
    engine refused the keys: `load_error`), `restore_error`; a bug is raised again on the main
    thread by raise_unexpected()."""

    def __init__(self, model, cids, cos, state_text):
        super().__init__(name="mien-build", daemon=True)
        self.model, self.cids, self.cos, self.state_text = model, cids, cos, state_text
        self.firsts = None
        self.load_error = self.restore_error = None
        self._unexpected = None

    def run(self):
        try:
            self.firsts = self.model.channels_set_keys(self.cids, self.cos)
            if self.state_text is not None:
                self.model.state_restore(self.state_text)
        except engine.MienError as e:
            if self.firsts is None:
                self.load_error = e
            else:
                self.restore_error = e
        except BaseException as e:  # a bug: raised again on the main thread
            self._unexpected = e

    def raise_unexpected(self):
        if self._unexpected is not None:
            raise self._unexpected
