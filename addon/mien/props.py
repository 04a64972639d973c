# SPDX-License-Identifier: GPL-3.0-or-later
"""Scene settings of Mien (saved in the .blend, part of undo)."""

import bpy
from bpy.props import (BoolProperty, CollectionProperty, EnumProperty, FloatProperty,
                       FloatVectorProperty, IntProperty, PointerProperty, StringProperty)

from . import checking, engine, key_status, sessions


def _enabled_update(self, context):
    if self.enabled:
        # start from the curves as they are now: edits made while enforcement was off are not
        # a pending change to repair or revert
        sessions.resume_sessions()
        s = sessions.get_session(context)
        if s is not None:
            s.status = "Mien: enforcing the posed requirements"
    else:
        sessions.flush()
        for s in sessions.all_sessions():
            s.save_state()
    sessions.tag_redraw()


def _expression_items(self, context):
    s = sessions.get_session(context, create=False)
    items = []
    if s is not None:
        try:
            for i, e in enumerate(s.model.expressions().get("expressions", [])):
                name = e.get("name", "")
                items.append((name, name, e.get("description", ""), i))
        except engine.MienError as e:  # the menu says none are loaded; the console says why
            print("Mien: the expression library could not be listed: %s" % e.message)
    if not items:
        items.append(("NONE", "(no expressions loaded)", "Load an expression library first", 0))
    _expression_items.cache = items  # keep the strings alive (Blender requirement)
    return items


def _violation_jump(self, context):
    if self.violations_index < 0 or self.violations_index >= len(self.violations):
        return
    sessions.flush()
    checking.jump_to_violation(context, sessions.get_session(context),
                               self.violations[self.violations_index])
    sessions.tag_redraw()


class MienViolation(bpy.types.PropertyGroup):
    requirement: StringProperty(name="Requirement")
    source: StringProperty(name="Source")
    set_name: StringProperty(name="Set")
    scope: StringProperty(name="Scope")
    kind: StringProperty(name="Kind")
    channels: StringProperty(name="Channels")
    frames: StringProperty(name="Frames")
    cps_json: StringProperty(name="CPs")
    frames_json: StringProperty(name="Frames (JSON)")
    measured: FloatProperty(name="Measured")
    allowed_lo: FloatProperty(name="Allowed From")
    allowed_hi: FloatProperty(name="Allowed To")


class MienRepairLine(bpy.types.PropertyGroup):
    channel: StringProperty(name="Channel")
    keys: IntProperty(name="Keys")
    largest_time: FloatProperty(name="Largest Time Change")
    largest_value: FloatProperty(name="Largest Value Change")


def _legend_color(status, description):
    return FloatVectorProperty(name=key_status.NAMES[status], description=description,
                               subtype='COLOR_GAMMA', size=4, min=0.0, max=1.0,
                               default=key_status.DEFAULT_COLORS[status],
                               update=lambda self, context: sessions.tag_redraw())


class MienLegendColors(bpy.types.PropertyGroup):
    """The overlay's marker colours, shown as the panel's legend (and changeable there, for
    eyes that tell other colours apart better)."""
    set: _legend_color(key_status.SET, "Grabbed keys: where you put them")
    repaired: _legend_color(key_status.REPAIRED, "Keys Mien moved to keep the requirements")
    free: _legend_color(key_status.FREE, "Keys Mien may repair, not moved")
    blocking: _legend_color(key_status.BLOCKING, "Keys the blocking policy holds")
    frozen: _legend_color(key_status.FROZEN, "Keys the requirements leave one place")


class MienSettings(bpy.types.PropertyGroup):
    enabled: BoolProperty(
        name="Live Enforcement",
        description="Keep the active object's shape-key animation inside the posed "
                    "requirements while keys are moved, inserted and deleted",
        default=False, update=_enabled_update)
    block_local: BoolProperty(
        name="Local Window",
        description="Keys further than the window from every edited key keep their time and value",
        default=True)
    window: FloatProperty(
        name="Window", description="Size of the local window, in frames",
        default=24.0, min=0.0, soft_max=600.0)
    block_left_to_right: BoolProperty(
        name="Left to Right",
        description="Keys before the earliest edited key keep their time and value", default=False)
    block_keep_timing: BoolProperty(
        name="Keep Timing", description="Repairs never change the time of a key", default=False)
    block_keep_values: BoolProperty(
        name="Keep Values", description="Repairs never change the value of a key", default=False)
    keep_violations: BoolProperty(
        name="Keep Violations",
        description="Repair what an edit breaks only: where the animation already breaks a "
                    "requirement (a capture over a limit), the keys are left as they were and "
                    "the violation is reported. Off: an edit enforces every posed requirement "
                    "on the keys it may repair",
        default=True)
    show_overlay: BoolProperty(
        name="Show Feasible Ranges",
        description="Draw the feasible time and value band of the selected or grabbed keys and "
                    "colour keys by status in the Graph Editor", default=True)
    show_insertion: BoolProperty(
        name="Show Insertion Region",
        description="Draw where a new key may be inserted on the active channel", default=False)
    expression: EnumProperty(name="Expression", description="Expression to insert",
                             items=_expression_items)
    expression_choice: EnumProperty(
        name="Variant", description="Which expression action to generate",
        items=[('DEFAULT', "Default", "The expression's default action"),
               ('RANDOM', "Random", "A random action, reproducible from the seed")],
        default='DEFAULT')
    seed: IntProperty(name="Seed", description="Seed of the random action", default=1, min=0)
    intensity: FloatProperty(name="Intensity", description="Scales the expression's values "
                             "between neutral (0) and the expression's own (1)",
                             default=1.0, min=0.0, max=2.0)
    expressions_path: StringProperty(
        name="Expression Library", description="Folder of expression files (*.toml) or one file",
        subtype='FILE_PATH', default="")
    last_conflict: StringProperty(name="Last Conflict", default="")
    last_conflict_requirements: StringProperty(name="Conflicting Requirements", default="")
    violations: CollectionProperty(type=MienViolation)
    violations_index: IntProperty(name="Violation", default=-1, update=_violation_jump)
    checked: IntProperty(name="Checked Constraints", default=-1)
    repair_lines: CollectionProperty(type=MienRepairLine)
    repair_summary: StringProperty(name="Repair Summary", default="")


classes = (MienViolation, MienRepairLine, MienLegendColors, MienSettings)


def register():
    for c in classes:
        bpy.utils.register_class(c)
    bpy.types.Scene.mien = PointerProperty(type=MienSettings)
    # per window manager: a display preference, not part of the scene or its undo
    bpy.types.WindowManager.mien_legend = PointerProperty(type=MienLegendColors)


def unregister():
    del bpy.types.WindowManager.mien_legend
    del bpy.types.Scene.mien
    for c in reversed(classes):
        bpy.utils.unregister_class(c)
