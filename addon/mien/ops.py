# SPDX-License-Identifier: GPL-3.0-or-later
"""Operators (F3 search finds them under "Mien"): each gathers its settings, calls the session or
checking.py, and reports the outcome."""

import bpy
from bpy.props import BoolProperty, EnumProperty, FloatProperty, IntProperty, StringProperty
from bpy_extras.io_utils import ImportHelper

from . import checking, engine, local_constraints, sessions
from .progress import progress


def _session_or_report(op, context):
    if not engine.available():
        op.report({'ERROR'}, engine.load_error())
        return None
    obj = sessions.target_object(context)
    if obj is None:
        op.report({'ERROR'}, "Mien works on the active object's shape keys: select a mesh "
                             "with shape keys")
        return None
    s = sessions.get_session(context)
    if s is None:
        op.report({'ERROR'}, "Mien could not read %s: %s" % (obj.name, sessions.session_error(obj)))
    return s


def _poll(context):
    return engine.available() and sessions.target_object(context) is not None


def _conflict_text(e):
    if isinstance(e, engine.ConflictError):
        names = ", ".join(e.requirements)
        msg = e.conflict.get("message") or e.message
        return "%s%s" % (msg, (" (conflicting: %s)" % names) if names else "")
    return e.message or str(e)


def _remember_conflict(context, e):
    props = context.scene.mien
    if isinstance(e, engine.ConflictError):
        props.last_conflict = e.conflict.get("message") or e.message
        props.last_conflict_requirements = ", ".join(e.requirements)
    else:
        props.last_conflict = e.message
        props.last_conflict_requirements = ""


def _after_model_change(s):
    s.model_changed()
    sessions.tag_redraw()


def _change_model(op, s, change):
    """change(model) (load, pose or withdraw requirements) and show the result in Blender.
    False when the engine refused it (reported; nothing changed)."""
    sessions.flush()
    with progress(2) as step:
        try:
            change(s.model)
        except engine.MienError as e:
            op.report({'ERROR'}, e.message)
            return False
        step(1)
        _after_model_change(s)
    return True


class _OnActiveObject:
    """Operators that work on the active object's shape keys: available with a library and a
    mesh with shape keys."""

    @classmethod
    def poll(cls, context):
        return _poll(context)


class MIEN_OT_reload_library(bpy.types.Operator):
    """Load libmien again (after installing or rebuilding it)"""
    bl_idname = "mien.reload_library"
    bl_label = "Reload Mien Library"
    bl_options = {'REGISTER'}

    def execute(self, context):
        sessions.drop_sessions()
        engine.unload()
        if engine.load():
            self.report({'INFO'}, "Mien %s loaded from %s" % (engine.version_string(),
                                                              engine.library_path()))
            return {'FINISHED'}
        self.report({'ERROR'}, engine.load_error_short() + " (the Mien panel says how to fix it)")
        print("Mien: " + engine.load_error())
        return {'CANCELLED'}


class MIEN_OT_load_requirements(_OnActiveObject, bpy.types.Operator, ImportHelper):
    """Load a requirement file (TOML) and pose all its requirements on the active object's shape keys"""
    bl_idname = "mien.load_requirements"
    bl_label = "Load Requirements"
    bl_options = {'REGISTER', 'UNDO'}

    filename_ext = ".toml"
    filter_glob: StringProperty(default="*.toml", options={'HIDDEN'})

    def execute(self, context):
        s = _session_or_report(self, context)
        if s is None:
            return {'CANCELLED'}
        if not _change_model(self, s, lambda m: m.requirements_load_file(bpy.path.abspath(self.filepath))):
            return {'CANCELLED'}
        self.report({'INFO'}, "Loaded requirements from %s" % self.filepath)
        return {'FINISHED'}


class MIEN_OT_load_requirements_text(_OnActiveObject, bpy.types.Operator):
    """Load requirements (TOML) from a text datablock and pose them"""
    bl_idname = "mien.load_requirements_text"
    bl_label = "Load Requirements from Text"
    bl_options = {'REGISTER', 'UNDO'}

    text: StringProperty(name="Text", description="Name of the text datablock")

    def invoke(self, context, event):
        st = getattr(context.space_data, "text", None)
        if st is not None and not self.text:
            self.text = st.name
        return context.window_manager.invoke_props_dialog(self)

    def draw(self, context):
        self.layout.prop_search(self, "text", bpy.data, "texts")

    def execute(self, context):
        s = _session_or_report(self, context)
        if s is None:
            return {'CANCELLED'}
        t = bpy.data.texts.get(self.text)
        if t is None:
            self.report({'ERROR'}, "No text datablock named %r" % self.text)
            return {'CANCELLED'}
        if not _change_model(self, s, lambda m: m.requirements_load_string(t.as_string(), t.name)):
            return {'CANCELLED'}
        self.report({'INFO'}, "Loaded requirements from text %s" % t.name)
        return {'FINISHED'}


class MIEN_OT_pose_set(_OnActiveObject, bpy.types.Operator):
    """Pose or withdraw a whole requirement set"""
    bl_idname = "mien.pose_set"
    bl_label = "Pose Requirement Set"
    bl_options = {'REGISTER', 'UNDO'}

    set_name: StringProperty(name="Set")
    posed: BoolProperty(name="Posed", default=True)

    @classmethod
    def description(cls, context, props):
        return ("Pose the requirement set %s" if props.posed else
                "Withdraw the requirement set %s") % props.set_name

    def execute(self, context):
        s = _session_or_report(self, context)
        if s is None:
            return {'CANCELLED'}
        ok = _change_model(self, s, lambda m: m.set_posed(self.set_name, self.posed))
        return {'FINISHED'} if ok else {'CANCELLED'}


class MIEN_OT_pose_source(_OnActiveObject, bpy.types.Operator):
    """Pose or withdraw every requirement of one source (physical, repertoire, storyboard, animator)"""
    bl_idname = "mien.pose_source"
    bl_label = "Pose Requirement Source"
    bl_options = {'REGISTER', 'UNDO'}

    source: StringProperty(name="Source")
    posed: BoolProperty(name="Posed", default=True)

    def execute(self, context):
        s = _session_or_report(self, context)
        if s is None:
            return {'CANCELLED'}
        ok = _change_model(self, s, lambda m: m.source_posed(self.source, self.posed))
        return {'FINISHED'} if ok else {'CANCELLED'}


class MIEN_OT_load_expressions(_OnActiveObject, bpy.types.Operator):
    """Load the expression library (a folder of *.toml files, or one file)"""
    bl_idname = "mien.load_expressions"
    bl_label = "Load Expression Library"
    bl_options = {'REGISTER', 'UNDO'}

    path: StringProperty(name="Path", subtype='FILE_PATH')

    def execute(self, context):
        s = _session_or_report(self, context)
        if s is None:
            return {'CANCELLED'}
        path = bpy.path.abspath(self.path or context.scene.mien.expressions_path)
        if not path:
            self.report({'ERROR'}, "Choose an expression library folder first")
            return {'CANCELLED'}
        try:
            s.model.expressions_load(path)
        except engine.MienError as e:
            self.report({'ERROR'}, e.message)
            return {'CANCELLED'}
        s.save_state()
        n = len(s.model.expressions().get("expressions", []))
        self.report({'INFO'}, "Loaded %d expressions from %s" % (n, path))
        return {'FINISHED'}


class MIEN_OT_insert_expression(bpy.types.Operator):
    """Insert the chosen expression at the current frame on the mapped channels; its constraints stay posed"""
    bl_idname = "mien.insert_expression"
    bl_label = "Insert Expression"
    bl_options = {'REGISTER', 'UNDO'}

    @classmethod
    def poll(cls, context):
        return _poll(context) and context.scene.mien.expression not in {"", "NONE"}

    def execute(self, context):
        s = _session_or_report(self, context)
        if s is None:
            return {'CANCELLED'}
        sessions.flush()
        props = context.scene.mien
        flags, window = s.policy()
        choice = engine.CHOICE_RANDOM if props.expression_choice == 'RANDOM' else engine.CHOICE_DEFAULT
        try:
            with progress():
                action = s.model.expression_insert(props.expression, float(context.scene.frame_current),
                                                   choice, props.seed, props.intensity, flags, window)
        except engine.MienError as e:
            _remember_conflict(context, e)
            self.report({'ERROR'}, "Cannot insert %s: %s" % (props.expression, _conflict_text(e)))
            return {'CANCELLED'}
        _after_model_change(s)
        self.report({'INFO'}, "Inserted %s (action %d) at frame %d" % (
            props.expression, action, context.scene.frame_current))
        return {'FINISHED'}


class MIEN_OT_add_local_constraint(_OnActiveObject, bpy.types.Operator):
    """Add a one-time constraint on the selected keys (keys taken in time order, then channel order)"""
    bl_idname = "mien.add_local_constraint"
    bl_label = "Add Local Constraint"
    bl_options = {'REGISTER', 'UNDO'}

    kind: EnumProperty(name="Kind", items=[k[:3] for k in local_constraints.KINDS],
                       default='SAME_TIME')
    lo: FloatProperty(name="From", default=0.0)
    hi: FloatProperty(name="To", default=0.0)
    name: StringProperty(name="Name", default="", options={'SKIP_SAVE'})

    def invoke(self, context, event):
        sessions.flush()
        s = sessions.get_session(context)
        if s is not None:
            m = local_constraints.measure(self.kind, local_constraints.selected_points(s))
            if m is not None:
                self.lo = self.hi = m
        return context.window_manager.invoke_props_dialog(self)

    def execute(self, context):
        s = _session_or_report(self, context)
        if s is None:
            return {'CANCELLED'}
        sessions.flush()
        pts = local_constraints.selected_points(s)
        problem = local_constraints.selection_problem(self.kind, len(pts))
        if problem:
            self.report({'ERROR'}, problem)
            return {'CANCELLED'}
        if self.lo > self.hi:
            self.report({'ERROR'}, "The range is reversed: From %g is above To %g" % (self.lo, self.hi))
            return {'CANCELLED'}
        name = self.name or local_constraints.default_name(s, self.kind, pts)
        flags, window = s.policy()
        try:
            s.model.local_add(name, local_constraints.KIND_CODE[self.kind], [p[2] for p in pts],
                              self.lo, self.hi, flags, window)
        except engine.MienError as e:
            _remember_conflict(context, e)
            self.report({'ERROR'}, "Cannot add %s: %s" % (name, _conflict_text(e)))
            return {'CANCELLED'}
        _after_model_change(s)
        self.report({'INFO'}, "Added local constraint %s" % name)
        return {'FINISHED'}


class MIEN_OT_check(_OnActiveObject, bpy.types.Operator):
    """List every violated requirement of the active object's shape-key animation"""
    bl_idname = "mien.check"
    bl_label = "Check Requirements"
    bl_options = {'REGISTER'}

    _timer = None

    def execute(self, context):
        s = _session_or_report(self, context)
        if s is None:
            return {'CANCELLED'}
        sessions.flush()
        try:
            report = checking.run_check(s, context.scene.mien)
        except engine.MienError as e:
            self.report({'ERROR'}, e.message)
            return {'CANCELLED'}
        self._report(report)
        return {'FINISHED'}

    def _report(self, report):
        n, text = checking.check_summary(report)
        self.report({'WARNING'} if n else {'INFO'}, text)

    def invoke(self, context, event):
        if context.window is None:
            return self.execute(context)
        s = _session_or_report(self, context)
        if s is None:
            return {'CANCELLED'}
        sessions.flush()
        s.resolve()
        self._s = s
        self._todo = checking.checked_channels(s)
        self._k = 0
        wm = context.window_manager
        wm.progress_begin(0, max(len(self._todo), 1))
        self._timer = wm.event_timer_add(0.01, window=context.window)
        wm.modal_handler_add(self)
        return {'RUNNING_MODAL'}

    def modal(self, context, event):
        if event.type == 'ESC':
            self._finish(context)
            self.report({'WARNING'}, "Check cancelled")
            return {'CANCELLED'}
        if event.type != 'TIMER':
            return {'PASS_THROUGH'}
        wm = context.window_manager
        try:
            for _ in range(4):  # a few channels per tick keeps the window responsive
                if self._k >= len(self._todo):
                    break
                checking.sample_between_keys(self._s, [self._todo[self._k]])
                self._k += 1
                wm.progress_update(self._k)
            if self._k < len(self._todo):
                return {'RUNNING_MODAL'}
            report = self._s.model.check()
        except engine.MienError as e:
            self._finish(context)
            self.report({'ERROR'}, e.message)
            return {'CANCELLED'}
        checking.fill_violations(context.scene.mien, report)
        self._finish(context)
        self._report(report)
        sessions.tag_redraw()
        return {'FINISHED'}

    def _finish(self, context):
        wm = context.window_manager
        if self._timer is not None:
            wm.event_timer_remove(self._timer)
            self._timer = None
        wm.progress_end()


class MIEN_OT_jump_to_violation(_OnActiveObject, bpy.types.Operator):
    """Jump to the violation's frame and select its keys"""
    bl_idname = "mien.jump_to_violation"
    bl_label = "Jump to Violation"
    bl_options = {'REGISTER', 'UNDO'}

    index: IntProperty(name="Index", default=0, min=0)

    def execute(self, context):
        props = context.scene.mien
        if self.index >= len(props.violations):
            self.report({'ERROR'}, "No violation %d (run Check first)" % self.index)
            return {'CANCELLED'}
        sessions.flush()
        checking.jump_to_violation(context, sessions.get_session(context), props.violations[self.index])
        sessions.tag_redraw()
        return {'FINISHED'}


class MIEN_OT_repair(_OnActiveObject, bpy.types.Operator):
    """Replace the animation with the closest one that meets every posed requirement (one undo step).
Keep Timing, Keep Values and Left to Right (from the current frame) of the blocking policy protect
keys here too"""
    bl_idname = "mien.repair"
    bl_label = "Repair Animation"
    bl_options = {'REGISTER', 'UNDO'}

    # SKIP_SAVE: Blender would otherwise reuse the last value, and Repair after a Dry Run would
    # only list again
    dry_run: BoolProperty(name="Dry Run", description="Only list what would change", default=False,
                          options={'SKIP_SAVE'})

    @classmethod
    def description(cls, context, props):
        if props.dry_run:
            return "List how many keys Repair would change and the largest change per channel"
        return cls.__doc__

    def execute(self, context):
        s = _session_or_report(self, context)
        if s is None:
            return {'CANCELLED'}
        sessions.flush()
        # The local window is measured from dragged keys, which a repair has none of.
        flags, _window, _enabled = sessions.policy_of(context.scene)
        try:
            summary = checking.repair(s, context.scene.mien, flags, context.scene.frame_current,
                                      self.dry_run)
        except engine.MienError as e:
            _remember_conflict(context, e)
            self.report({'ERROR'}, "No animation meets every posed requirement%s: %s" % (
                " with the protected keys kept" if flags & checking.REPAIR_KEEP else "",
                _conflict_text(e)))
            return {'CANCELLED'}
        self.report({'INFO'}, summary)
        sessions.tag_redraw()
        return {'FINISHED'}


class MIEN_OT_finish_edit(bpy.types.Operator):
    """Make the edit in progress the new good state (Mien does this by itself after a drag)"""
    bl_idname = "mien.finish_edit"
    bl_label = "Finish Mien Edit"
    bl_options = {'REGISTER', 'INTERNAL'}

    def execute(self, context):
        sessions.flush()
        return {'FINISHED'}


classes = (
    MIEN_OT_reload_library, MIEN_OT_load_requirements, MIEN_OT_load_requirements_text,
    MIEN_OT_pose_set, MIEN_OT_pose_source, MIEN_OT_load_expressions, MIEN_OT_insert_expression,
    MIEN_OT_add_local_constraint, MIEN_OT_check, MIEN_OT_jump_to_violation, MIEN_OT_repair,
    MIEN_OT_finish_edit,
)


def register():
    for c in classes:
        bpy.utils.register_class(c)


def unregister():
    for c in reversed(classes):
        bpy.utils.unregister_class(c)
