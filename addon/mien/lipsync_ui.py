# SPDX-License-Identifier: GPL-3.0-or-later
"""The Lip-Sync sub-panel: the tracks loaded on the active Key, each with its source, set and
cues, a Remove button, and Load Track."""

import os

import bpy

from . import engine, lipsync, sessions, ui


class MIEN_PT_lipsync(ui._SessionPanel, bpy.types.Panel):
    bl_label = "Lip-Sync"
    bl_idname = "MIEN_PT_lipsync_graph"
    bl_options = {'DEFAULT_CLOSED'}

    @classmethod
    def poll(cls, context):
        return engine.available() and sessions.get_session(context, create=False) is not None

    def draw(self, context):
        layout = self.layout
        layout.operator("mien.lipsync_load", icon='SPEAKER')
        s = sessions.get_session(context, create=False)
        for t in lipsync.tracks(s.key if s else None):
            box = layout.box()
            row = box.row()
            row.label(text=os.path.basename(t["track"]), icon='SOUND')
            op = row.operator("mien.lipsync_remove", text="", icon='X')
            op.origin = t["origin"]
            counts = t.get("counts", {})
            box.label(text="storyboard: %s" % t["set"])
            box.label(text="%s, from frame %g: %d visemes, %d rests, %d dropped" % (
                t["format"], t["start_frame"], counts.get("kept", 0), counts.get("rest", 0),
                counts.get("dropped", 0)))
            if t.get("choice"):
                box.label(text="variant: seed %d" % t.get("seed", 0))


classes = (MIEN_PT_lipsync, ui._dopesheet_variant(MIEN_PT_lipsync))

register, unregister = bpy.utils.register_classes_factory(classes)
