# SPDX-License-Identifier: GPL-3.0-or-later
"""Operators on selections of keys (paper 3.6): copy and paste through a clipboard file, scaling
in time and value (also interactively, within the feasible range), and repeated expressions.
Each is one engine call over the session, with undo; the Key > Mien > Selection menu of the
Graph Editor and the Dope Sheet and their sidebars' Selection panel hold them, and the add-on's
preferences choose whether Ctrl+C and Ctrl+V there are Mien's or Blender's own."""

import bpy
from bpy.props import BoolProperty, EnumProperty, FloatProperty, IntProperty

from . import engine, selection, selection_profiles, sessions
from .ops import _after_model_change, _conflict_text, _remember_conflict, _session_or_report
from .ui import _SessionPanel, _dopesheet_variant


def _clipboard(context):
    folder = context.preferences.filepaths.temporary_directory
    return selection.clipboard_path(bpy.path.abspath(folder))


def _selected_times(s, cps):
    return [s.model.cp_get(cp)[0] for cp in cps]


def _selected_channels(s):
    """Engine channels whose F-curves are selected, in the Key's order (targets in order)."""
    s.resolve()
    return [ch.cid for ch in s.channels if ch.fcurve is not None and ch.fcurve.select]


def _flushed_session(op, context):
    """The active object's session with every pending edit committed, or None (reported)."""
    s = _session_or_report(op, context)
    if s is not None:
        sessions.flush()
    return s


def _refused(op, context, what, e):
    _remember_conflict(context, e)
    op.report({'ERROR'}, "%s: %s" % (what, _conflict_text(e)))
    return {'CANCELLED'}


class _OnSession:
    @classmethod
    def poll(cls, context):
        return engine.available() and sessions.target_object(context) is not None


class MIEN_OT_copy_keys(_OnSession, bpy.types.Operator):
    """Copy the selected keys with their channels' ranges and the expression actions inside them to Mien's clipboard file"""
    bl_idname = "mien.copy_keys"
    bl_label = "Copy Keys"
    bl_options = {'REGISTER'}

    def execute(self, context):
        s = _flushed_session(self, context)
        if s is None:
            return {'CANCELLED'}
        cps = s.selected_cps()
        if not cps:
            self.report({'ERROR'}, "Select the keys to copy first")
            return {'CANCELLED'}
        try:
            clip = selection.with_source_profiles(
                s.model.selection_copy(cps),
                selection_profiles.overrides(sessions.target_object(context)))
            path = _clipboard(context)
            source = "%s (%s)" % (s.object_name, bpy.data.filepath or "unsaved")
            selection.write_clip(path, clip, source)
        except (engine.MienError, OSError) as e:
            self.report({'ERROR'}, "Cannot copy: %s" % getattr(e, "message", e))
            return {'CANCELLED'}
        self.report({'INFO'}, "Copied %s" % selection.clip_summary(clip))
        return {'FINISHED'}


class MIEN_OT_paste_keys(_OnSession, bpy.types.Operator):
    """Paste Mien's clipboard at the current frame: values rescaled to this object's ranges, its requirements kept, the rest repaired"""
    bl_idname = "mien.paste_keys"
    bl_label = "Paste Keys"
    bl_options = {'REGISTER', 'UNDO'}

    duration: FloatProperty(
        name="Duration", min=0.0, default=0.0,
        description="Frames from the first to the last key (0 keeps the clip's)")
    overwrite_range: BoolProperty(
        name="Overwrite Range", default=True,
        description="Remove the keys within the pasted span of each channel")
    keep_actions: BoolProperty(
        name="Keep Expression Actions", default=True,
        description="Re-create the copied expression actions with their constraints")
    pair_in_order: BoolProperty(
        name="Pair in Order", default=False,
        description="Pair with the selected channels in order, whatever the names")

    def execute(self, context):
        s = _flushed_session(self, context)
        if s is None:
            return {'CANCELLED'}
        try:
            text = selection.read_clip(_clipboard(context))
        except selection.ClipboardError as e:
            self.report({'ERROR'}, str(e))
            return {'CANCELLED'}
        flags = (engine.PASTE_OVERWRITE_RANGE if self.overwrite_range else 0) | \
            (0 if self.keep_actions else engine.PASTE_PLAIN) | \
            (engine.PASTE_PAIR_IN_ORDER if self.pair_in_order else 0)
        pflags, window = s.policy()
        overrides = selection_profiles.overrides(sessions.target_object(context))
        try:
            result = s.model.selection_paste(
                text, float(context.scene.frame_current), self.duration, flags,
                _selected_channels(s), selection.paste_profiles(overrides), pflags, window)
        except engine.MienError as e:
            return _refused(self, context, "Cannot paste", e)
        _after_model_change(s)
        self.report({'INFO'}, selection.paste_summary(result))
        return {'FINISHED'}


class MIEN_OT_scale_keys(_OnSession, bpy.types.Operator):
    """Scale the selected keys in time and value; the requirements, the selection's own expression constraints included, hold afterwards"""
    bl_idname = "mien.scale_keys"
    bl_label = "Scale Keys"
    bl_options = {'REGISTER', 'UNDO'}

    time_factor: FloatProperty(name="Time Factor", default=1.0, min=1e-3, max=1e3)
    duration: FloatProperty(name="Duration", default=0.0, min=0.0,
                            description="Scale to this many frames instead (0: use the factor)")
    time_pivot: EnumProperty(name="Time Pivot", default='FIRST', items=[
        ('FIRST', "First Key", "Around the selection's first key"),
        ('CURRENT', "Current Frame", "Around the current frame"),
        ('CENTER', "Selection Centre", "Around the middle of the selection")])
    value_factor: FloatProperty(name="Value Factor", default=1.0, min=-1e3, max=1e3)
    value_pivot: EnumProperty(name="Value Pivot", default='NEUTRAL', items=[
        ('NEUTRAL', "Neutral", "Around each channel's rest value"),
        ('VALUE', "Value", "Around the value below")])
    pivot_value: FloatProperty(name="Pivot Value", default=0.0)
    fit: BoolProperty(name="Fit Inner Keys", default=False,
                      description="Only the first and last keys of each channel go exactly to "
                                  "their scaled places; the keys between follow the requirements")
    stop_at_boundary: BoolProperty(name="Stop at Boundary", default=True,
                                   description="Scale as far as the requirements allow")

    def _flags(self):
        return ((engine.SCALE_VALUE_AROUND_NEUTRAL if self.value_pivot == 'NEUTRAL' else 0) |
                (engine.SCALE_FIT if self.fit else 0) |
                (engine.SCALE_STOP_AT_BOUNDARY if self.stop_at_boundary else 0))

    def _prepare(self, context):
        s = _flushed_session(self, context)
        if s is None:
            return None, None, None
        cps = s.selected_cps()
        if not cps:
            self.report({'ERROR'}, "Select the keys to scale first")
            return None, None, None
        pivot = selection.time_pivot(self.time_pivot, _selected_times(s, cps),
                                     context.scene.frame_current)
        return s, cps, pivot

    def execute(self, context):
        s, cps, pivot = self._prepare(context)
        if s is None:
            return {'CANCELLED'}
        times = _selected_times(s, cps)
        factor = selection.duration_factor(times, self.duration) or self.time_factor
        pflags, window = s.policy()
        try:
            reached = s.model.selection_scale(cps, factor, pivot, self.value_factor,
                                              self.pivot_value, self._flags(), pflags, window)
        except engine.MienError as e:
            return _refused(self, context, "Cannot scale", e)
        _after_model_change(s)
        stopped = " %.0f%% of the way: the requirements stop it there" % (100 * reached)
        self.report({'INFO'}, "Scaled %d keys%s" % (len(cps), "" if reached >= 1 else stopped))
        return {'FINISHED'}

    def invoke(self, context, event):
        s, cps, pivot = self._prepare(context)
        if s is None:
            return {'CANCELLED'}
        pflags, window = s.policy()
        try:
            flags = self._flags() & ~engine.SCALE_STOP_AT_BOUNDARY
            self._range = s.model.selection_scale_range(cps, pivot, self.pivot_value, flags, 16.0,
                                                        pflags, window)
        except engine.MienError as e:
            return _refused(self, context, "Cannot scale", e)
        self._session, self._cps, self._pivot = s, cps, pivot
        self._saved = [ch.good for ch in s.channels]  # what Esc puts back, handles and all
        self._previewing = False
        self._start_x, self._axis = event.mouse_x, 'TIME'
        self.time_factor = self.value_factor = 1.0
        self._show(context, 1.0, False)
        context.window_manager.modal_handler_add(self)
        return {'RUNNING_MODAL'}

    def _show(self, context, factor, held):
        lo, hi = self._range[0:2] if self._axis == 'TIME' else self._range[2:4]
        if context.area:
            text = selection.modal_header(self._axis.lower(), factor, lo, hi, held)
            context.area.header_text_set(text)

    def _preview(self):
        """The keys where the factors put them, from the state before the operator."""
        s = self._session
        pflags, window = s.policy()
        self._previewing = True
        s.model.selection_scale_preview(self._cps, self.time_factor, self._pivot,
                                        self.value_factor, self.pivot_value, self._flags(),
                                        pflags, window)
        s.sync_all_from_model()
        sessions.tag_redraw()

    def _end(self, context, keep):
        if context.area:
            context.area.header_text_set(None)
        s = self._session
        if self._previewing:
            s.model.selection_scale_preview_end(keep)
        if keep:
            _after_model_change(s)
            return {'FINISHED'}
        for i, ch in enumerate(s.channels):
            if ch.good is not self._saved[i]:
                ch.good = self._saved[i]
                s.rewrite_from_good(i)
        sessions.tag_redraw()
        return {'CANCELLED'}

    def modal(self, context, event):
        try:
            return self._modal(context, event)
        except engine.MienError as e:
            self._previewing = False  # a failed preview left the model as before it
            self._end(context, False)
            return _refused(self, context, "Cannot scale", e)

    def _modal(self, context, event):
        if event.type in {'T', 'V'} and event.value == 'PRESS':
            self._axis = 'TIME' if event.type == 'T' else 'VALUE'
            self.time_factor = self.value_factor = 1.0
            self._preview()
            self._show(context, 1.0, False)
        elif event.type == 'MOUSEMOVE':
            lo, hi = self._range[0:2] if self._axis == 'TIME' else self._range[2:4]
            factor, held = selection.modal_factor(self._start_x, event.mouse_x, lo, hi)
            setattr(self, "time_factor" if self._axis == 'TIME' else "value_factor", factor)
            self._preview()
            self._show(context, factor, held)
        elif event.type in {'LEFTMOUSE', 'RET', 'NUMPAD_ENTER'} and event.value == 'PRESS':
            if not self._previewing:
                self._preview()
            n = len(self._cps)
            result = self._end(context, True)
            self.report({'INFO'}, "Scaled %d keys by x%.3f (time), x%.3f (value)" % (
                n, self.time_factor, self.value_factor))
            return result
        elif event.type in {'RIGHTMOUSE', 'ESC'} and event.value == 'PRESS':
            return self._end(context, False)
        return {'RUNNING_MODAL'}


class MIEN_OT_repeat_expression(_OnSession, bpy.types.Operator):
    """Insert the chosen expression again and again over a range of frames, each an action of its own, their spacing a requirement"""
    bl_idname = "mien.repeat_expression"
    bl_label = "Repeat Expression"
    bl_options = {'REGISTER', 'UNDO'}

    frame_start: IntProperty(name="Start", default=1)
    frame_end: IntProperty(name="End", default=250)
    min_interval: FloatProperty(name="Min Interval (s)", default=2.0, min=0.01)
    max_interval: FloatProperty(name="Max Interval (s)", default=6.0, min=0.01)
    random: BoolProperty(name="Random Intervals", default=True)
    replace_keys: BoolProperty(
        name="Replace Keys", default=True,
        description="Each occurrence replaces the keys of its channels within its span (a capture "
                    "keyed on every frame); otherwise a key in the way refuses the repetition")

    def invoke(self, context, event):
        self.frame_start, self.frame_end = context.scene.frame_start, context.scene.frame_end
        return self.execute(context)

    def execute(self, context):
        props = context.scene.mien
        if props.expression in {"", "NONE"}:
            self.report({'ERROR'}, "Choose an expression in the Mien panel first")
            return {'CANCELLED'}
        s = _flushed_session(self, context)
        if s is None:
            return {'CANCELLED'}
        fps = context.scene.render.fps / (context.scene.render.fps_base or 1.0)
        pflags, window = s.policy()
        choice = engine.CHOICE_RANDOM if self.random else engine.CHOICE_DEFAULT
        try:
            result = s.model.expression_repeat(props.expression, self.frame_start, self.frame_end,
                                               self.min_interval * fps, self.max_interval * fps,
                                               choice, props.seed, props.intensity, pflags, window,
                                               replace_keys=self.replace_keys)
        except engine.MienError as e:
            return _refused(self, context, "Cannot repeat %s" % props.expression, e)
        _after_model_change(s)
        frames = ", ".join("%g" % t for t in result["starts"])
        self.report({'INFO'}, "Inserted %s %d times (frames %s)" % (
            props.expression, len(result["actions"]), frames))
        return {'FINISHED'}


class MIEN_MT_selection(bpy.types.Menu):
    """Mien's operations on selected keys: copy, paste, scale, repeat"""
    bl_label = "Selection"
    bl_idname = "MIEN_MT_selection"

    def draw(self, context):
        layout = self.layout
        layout.operator("mien.copy_keys", icon='COPYDOWN')
        layout.operator("mien.paste_keys", icon='PASTEDOWN')
        layout.operator("mien.scale_keys", icon='FULLSCREEN_ENTER')
        layout.operator("mien.repeat_expression", icon='MOD_ARRAY')


class MIEN_PT_selection(_SessionPanel, bpy.types.Panel):
    bl_label = "Selection"
    bl_idname = "MIEN_PT_selection_graph"
    bl_options = {'DEFAULT_CLOSED'}

    def draw(self, context):
        layout = self.layout
        row = layout.row(align=True)
        row.operator("mien.copy_keys", icon='COPYDOWN')
        row.operator("mien.paste_keys", icon='PASTEDOWN')
        layout.operator("mien.scale_keys", icon='FULLSCREEN_ENTER')
        layout.operator("mien.repeat_expression", icon='MOD_ARRAY')
        selection_profiles.draw(layout.box(), sessions.target_object(context))


class MienPreferences(bpy.types.AddonPreferences):
    bl_idname = __package__

    own_copy_paste: BoolProperty(
        name="Ctrl+C / Ctrl+V Copy and Paste with Mien", default=False,
        description="In the Graph Editor and the Dope Sheet, Ctrl+C and Ctrl+V copy and paste "
                    "with Mien (otherwise Blender's own; Mien's are Ctrl+Alt+C and Ctrl+Alt+V)",
        update=lambda self, context: register_keymaps())

    def draw(self, context):
        self.layout.prop(self, "own_copy_paste")


EDITORS = (("Graph Editor", 'GRAPH_EDITOR'), ("Dopesheet", 'DOPESHEET_EDITOR'))
_keymaps = []


def _takes_copy_paste():
    addon = bpy.context.preferences.addons.get(__package__)
    return bool(addon and getattr(addon.preferences, "own_copy_paste", False))


def register_keymaps():
    """Mien's shortcuts in the add-on keymap; Ctrl+C/V only when the preference says so."""
    unregister_keymaps()
    kc = bpy.context.window_manager.keyconfigs.addon
    if kc is None:  # background Blender
        return
    mods = {"ctrl": True} if _takes_copy_paste() else {"ctrl": True, "alt": True}
    for name, space in EDITORS:
        km = kc.keymaps.new(name=name, space_type=space)
        for idname, key in (("mien.copy_keys", 'C'), ("mien.paste_keys", 'V')):
            _keymaps.append((km, km.keymap_items.new(idname, key, 'PRESS', **mods)))


def unregister_keymaps():
    for km, kmi in _keymaps:
        try:
            km.keymap_items.remove(kmi)
        except (ReferenceError, RuntimeError):
            pass  # the keymap went with its keyconfig
    _keymaps.clear()


classes = (MIEN_OT_copy_keys, MIEN_OT_paste_keys, MIEN_OT_scale_keys, MIEN_OT_repeat_expression,
           MIEN_MT_selection, MIEN_PT_selection, _dopesheet_variant(MIEN_PT_selection),
           MienPreferences)


def register():
    selection_profiles.register()
    for c in classes:
        bpy.utils.register_class(c)
    register_keymaps()


def unregister():
    unregister_keymaps()
    for c in reversed(classes):
        bpy.utils.unregister_class(c)
    selection_profiles.unregister()
