# SPDX-License-Identifier: GPL-3.0-or-later
"""Channel profiles set in the Selection panel: per shape key of the object, the neutral,
minimum and maximum that copy and paste map values between (instead of the slider range and
rest, or a requirement file's [profile.<channel>]). Stored on the object, so they are saved in
the .blend and travel with the object."""

import bpy
from bpy.props import CollectionProperty, FloatProperty, IntProperty, StringProperty

from . import curves, selection, sessions


class MienChannelProfile(bpy.types.PropertyGroup):
    """The profile one shape key has for copy and paste."""
    # `name` (the shape key's) comes with PropertyGroup.
    minimum: FloatProperty(name="Min", description="The value the source's minimum maps to")
    neutral: FloatProperty(name="Neutral", description="The rest value; the source's maps here")
    maximum: FloatProperty(name="Max", default=1.0,
                           description="The value the source's maximum maps to")


class MIEN_UL_channel_profiles(bpy.types.UIList):
    def draw_item(self, context, layout, data, item, icon, active_data, active_propname,
                  index=0, flt_flag=0):
        row = layout.row(align=True)
        row.label(text=item.name)
        row.label(text="%.3g / %.3g / %.3g" % (item.minimum, item.neutral, item.maximum))


def _shape_keys(obj):
    key = getattr(obj.data, "shape_keys", None) if obj is not None else None
    return key.key_blocks if key is not None else {}


def _starting_profiles(context, obj):
    """{shape key: (min, neutral, max)} that copy and paste use now: a loaded requirement
    file's profile where enforcement runs on the object, else the slider range and rest."""
    s = sessions.get_session(context, create=False, obj=obj)
    if s is None:
        return {}
    return {ch.name: s.model.channel_profile(ch.cid) for ch in s.channels if ch.cid >= 0}


class MIEN_OT_profile_add(bpy.types.Operator):
    """Override the profile of the selected channels (or of the active shape key), starting from the profile they have now (a loaded requirement file's, or their slider ranges and rest values)"""
    bl_idname = "mien.profile_add"
    bl_label = "Override Profile"
    bl_options = {'REGISTER', 'UNDO'}

    channel: StringProperty(name="Channel", description="Shape key (empty: the selected channels)")

    @classmethod
    def poll(cls, context):
        return sessions.target_object(context) is not None

    def execute(self, context):
        obj = sessions.target_object(context)
        blocks = _shape_keys(obj)
        names = [self.channel] if self.channel else selected_channel_names(obj)
        if not names and obj.active_shape_key is not None and obj.active_shape_key_index > 0:
            names = [obj.active_shape_key.name]
        names = [n for n in names if n in blocks]
        if not names:
            self.report({'ERROR'}, "Select the channels (F-curves) whose profile to override")
            return {'CANCELLED'}
        have = {p.name for p in obj.mien_profiles}
        now = _starting_profiles(context, obj)
        for n in names:
            if n in have:
                continue
            kb = blocks[n]
            p = obj.mien_profiles.add()
            p.name = n
            if n in now:
                p.minimum, p.neutral, p.maximum = now[n]
            else:
                p.minimum, p.maximum = kb.slider_min, kb.slider_max
                p.neutral = curves.neutral_value(kb.slider_min, kb.slider_max)
        obj.mien_profiles_index = len(obj.mien_profiles) - 1
        return {'FINISHED'}


class MIEN_OT_profile_remove(bpy.types.Operator):
    """Remove the chosen profile override: the channel's slider range and rest apply again"""
    bl_idname = "mien.profile_remove"
    bl_label = "Remove Profile Override"
    bl_options = {'REGISTER', 'UNDO'}

    @classmethod
    def poll(cls, context):
        obj = sessions.target_object(context)
        return obj is not None and 0 <= obj.mien_profiles_index < len(obj.mien_profiles)

    def execute(self, context):
        obj = sessions.target_object(context)
        obj.mien_profiles.remove(obj.mien_profiles_index)
        obj.mien_profiles_index = min(obj.mien_profiles_index, len(obj.mien_profiles) - 1)
        return {'FINISHED'}


def selected_channel_names(obj):
    """Shape keys whose F-curves are selected in the object's shape-key action."""
    key = getattr(obj.data, "shape_keys", None)
    if key is None:
        return []
    paths = curves.shape_key_curves(key)
    blocks = key.key_blocks
    return [kb.name for kb in blocks if paths.get(curves.data_path(kb.name)) is not None
            and paths[curves.data_path(kb.name)].select]


def overrides(obj):
    """The object's overrides as {shape key: (min, neutral, max)}."""
    return selection.profile_table(
        (p.name, p.minimum, p.neutral, p.maximum) for p in getattr(obj, "mien_profiles", ()))


def draw(layout, obj):
    if obj is None:
        return
    layout.label(text="Channel Profiles")
    row = layout.row()
    row.template_list("MIEN_UL_channel_profiles", "", obj, "mien_profiles",
                      obj, "mien_profiles_index", rows=2)
    col = row.column(align=True)
    col.operator("mien.profile_add", icon='ADD', text="")
    col.operator("mien.profile_remove", icon='REMOVE', text="")
    if 0 <= obj.mien_profiles_index < len(obj.mien_profiles):
        item = obj.mien_profiles[obj.mien_profiles_index]
        col = layout.column(align=True)
        col.prop(item, "minimum")
        col.prop(item, "neutral")
        col.prop(item, "maximum")


classes = (MienChannelProfile, MIEN_UL_channel_profiles, MIEN_OT_profile_add,
           MIEN_OT_profile_remove)


def register():
    for c in classes:
        bpy.utils.register_class(c)
    bpy.types.Object.mien_profiles = CollectionProperty(type=MienChannelProfile)
    bpy.types.Object.mien_profiles_index = IntProperty(default=-1)


def unregister():
    del bpy.types.Object.mien_profiles_index
    del bpy.types.Object.mien_profiles
    for c in reversed(classes):
        bpy.utils.unregister_class(c)
