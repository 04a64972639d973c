# SPDX-License-Identifier: GPL-3.0-or-later
"""Operators of lip-sync: load a timing track, remove one (thin shells over lipsync.py)."""

import os

import bpy
from bpy.props import EnumProperty, FloatProperty, IntProperty, StringProperty

from . import engine, lipsync, sessions

TRACK_FILTER = "*.tsv;*.txt;*.json;*.xml;*.pgo;*.pg2;*.dat"


class MIEN_OT_lipsync_load(bpy.types.Operator):
    """Load a speech timing track (Rhubarb, Papagayo, Moho): insert its visemes on the active
    object's shape keys, held to the track's cues as storyboard requirements"""
    bl_idname = "mien.lipsync_load"
    bl_label = "Load Lip-Sync Track"
    bl_options = {'REGISTER', 'UNDO'}

    filepath: StringProperty(subtype='FILE_PATH')
    filter_glob: StringProperty(default=TRACK_FILTER, options={'HIDDEN'})
    mapping: StringProperty(name="Mapping", subtype='FILE_PATH',
                            description="Mapping file (TOML); empty: the shipped default")
    start_frame: FloatProperty(name="Start Frame", description="The frame the track's 0 s falls on",
                               default=float('nan'))
    choice: EnumProperty(name="Variant", items=[
        ('DEFAULT', "Default", "Each viseme's default action"),
        ('RANDOM', "Random", "Seeded random visemes: another seed gives another variant")],
        default='DEFAULT')
    seed: IntProperty(name="Seed", default=1, min=0)

    @classmethod
    def poll(cls, context):
        return engine.available() and sessions.get_session(context, create=False) is not None

    def invoke(self, context, event):
        context.window_manager.fileselect_add(self)
        return {'RUNNING_MODAL'}

    def execute(self, context):
        s = sessions.get_session(context)
        path = bpy.path.abspath(self.filepath)
        mapping = bpy.path.abspath(self.mapping) if self.mapping else lipsync.default_mapping()
        start = context.scene.frame_current if self.start_frame != self.start_frame else self.start_frame
        choice = engine.CHOICE_RANDOM if self.choice == 'RANDOM' else engine.CHOICE_DEFAULT
        try:
            summary, strip = lipsync.load_track(s, context.scene, path, mapping, start, choice,
                                                self.seed)
        except engine.MienError as e:
            self.report({'ERROR'}, e.message)
            return {'CANCELLED'}
        counts = summary["counts"]
        self.report({'INFO'}, "%s: %d visemes, %d cues dropped (minimum hold)%s" % (
            os.path.basename(path), summary["actions"], counts.get("dropped", 0),
            ", sound strip placed" if strip else ""))
        return {'FINISHED'}


class MIEN_OT_lipsync_remove(bpy.types.Operator):
    """Remove a lip-sync track: its visemes and its requirements, as one set"""
    bl_idname = "mien.lipsync_remove"
    bl_label = "Remove Lip-Sync Track"
    bl_options = {'REGISTER', 'UNDO'}

    origin: StringProperty()

    @classmethod
    def poll(cls, context):
        return engine.available() and sessions.get_session(context, create=False) is not None

    def execute(self, context):
        try:
            lipsync.remove_track(sessions.get_session(context), self.origin)
        except engine.MienError as e:
            self.report({'ERROR'}, e.message)
            return {'CANCELLED'}
        return {'FINISHED'}


classes = (MIEN_OT_lipsync_load, MIEN_OT_lipsync_remove)

register, unregister = bpy.utils.register_classes_factory(classes)
