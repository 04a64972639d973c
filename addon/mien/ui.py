# SPDX-License-Identifier: GPL-3.0-or-later
"""The Mien sidebar tab in the Graph Editor and the Dope Sheet."""

import bpy

from . import compat, engine, key_status, local_constraints, overlay, sessions


class MIEN_UL_violations(bpy.types.UIList):
    """Violations found by Check; clicking a row jumps to its frame and selects its keys"""

    def draw_item(self, context, layout, data, item, icon, active_data, active_propname, index):
        row = layout.row(align=True)
        if context.region and context.region.width < 450 * context.preferences.system.ui_scale:
            # a narrow sidebar: one label (two would each get half the row and clip); the box
            # under the list gives the rest of the chosen row
            # the channel and frames in every row: one requirement often fails on several
            row.label(text=_violation_row(context, item.requirement, item.channels, item.frames,
                                          indent=80), icon='ERROR')
            return
        row.label(text=item.requirement, icon='ERROR')
        row.label(text=item.source)
        row.label(text=item.channels)
        row.label(text="f %s" % item.frames)
        row.label(text="%.4g not in [%.4g, %.4g]" % (item.measured, item.allowed_lo, item.allowed_hi))


def _library_box(layout, context):
    if engine.available():
        return True
    box = layout.box()
    box.alert = True
    col = box.column(align=True)
    _wrapped_label(col, context, "Mien's engine (libmien) is not loaded", indent=44, icon='ERROR')
    _wrapped_label(col, context, engine.load_error() or "libmien has not been loaded yet",
                   indent=24)
    box.operator("mien.reload_library", icon='FILE_REFRESH')
    return False


def _fits_sidebar(context, margin, minimum):
    """fits(text): whether text in the UI font fits the region as it is now, less `margin`
    pixels (at scale 1), but at least `minimum` pixels."""
    import blf
    scale = context.preferences.system.ui_scale
    region = context.region
    room = max(minimum, (region.width if region else 320) - margin * scale)
    blf.size(0, context.preferences.ui_styles[0].widget.points * scale)
    return lambda text: blf.dimensions(0, text)[0] <= room


def _wrap(context, text, indent=0):
    """text cut into lines that fit the sidebar as it is now: a label longer than its row is
    clipped in the middle ("Mien's engi... not loaded"), so lines are measured in pixels with
    the UI font and long words (paths) are broken after a "/" or, failing that, anywhere.
    indent: pixels the lines sit further in (a box)."""
    # the row is the region less the tab strip and the panel's margins (about 60 px at scale 1)
    fits = _fits_sidebar(context, 60 + indent, minimum=80.0)

    pieces = []
    for word in text.split():
        while not fits(word):
            cut = len(word) - 1
            while cut > 1 and not fits(word[:cut]):
                cut -= 1
            slash = word.rfind("/", 1, cut)
            cut = slash + 1 if slash > 0 else cut
            pieces.append((word[:cut], False))
            word = word[cut:]
        pieces.append((word, True))
    out, line, space = [], "", False
    for piece, ends_word in pieces:
        joined = line + (" " if space else "") + piece if line else piece
        if line and not fits(joined):
            out.append(line)
            joined = piece
        line, space = joined, ends_word
    if line:
        out.append(line)
    return out


def _violation_row(context, requirement, channels, frames, indent=0):
    """One line for a violation in a narrow list: the requirement, channels and frames when they
    fit; else channels and frames (rows of one requirement differ in those; the box under the
    list names it), the channels cut in their middle if need be. Blender would clip a label in
    its middle itself, which can cut away the frames."""
    fits = _fits_sidebar(context, indent, minimum=60.0)
    tail = " f %s" % frames
    for text in ("%s %s%s" % (requirement, channels, tail), channels + tail):
        if fits(text):
            return text

    def cut(keep):
        return channels[:(keep + 1) // 2] + "..." + channels[len(channels) - keep // 2:] + tail

    keep = len(channels)
    while keep > 2 and not fits(cut(keep)):
        keep -= 1
    return cut(keep)


def _wrapped_label(layout, context, text, indent=0, icon='NONE'):
    """text as labels of `layout`, one per line _wrap() cuts; an icon goes on the first line,
    the others are indented as far (a blank icon)."""
    for i, chunk in enumerate(_wrap(context, text, indent=indent)):
        layout.label(text=chunk, icon=icon if i == 0 or icon == 'NONE' else 'BLANK1')


class _MienPanel:
    """Declared for the Graph Editor; _dopesheet_variant makes the Dope Sheet's twin."""
    bl_region_type = 'UI'
    bl_category = "Mien"
    bl_space_type = 'GRAPH_EDITOR'


class _SubPanel(_MienPanel):
    bl_parent_id = "MIEN_PT_main_graph"


class _SessionPanel(_SubPanel):
    """A sub-panel shown once the active object has a session."""

    @classmethod
    def poll(cls, context):
        return engine.available() and sessions.get_session(context, create=False) is not None


class _ObjectPanel(_SubPanel):
    """A sub-panel shown for a mesh with shape keys, with or without a session."""

    @classmethod
    def poll(cls, context):
        return engine.available() and sessions.target_object(context) is not None


class MIEN_PT_main(_MienPanel, bpy.types.Panel):
    bl_label = "Mien"
    bl_idname = "MIEN_PT_main_graph"

    def draw(self, context):
        layout = self.layout
        if not _library_box(layout, context):
            return
        props = context.scene.mien
        obj = sessions.target_object(context)
        layout.prop(props, "enabled", toggle=True,
                    icon='LOCKED' if props.enabled else 'UNLOCKED')
        if obj is None:
            _wrapped_label(layout, context, "Select a mesh with shape keys", indent=20, icon='INFO')
            return
        s = sessions.get_session(context, create=props.enabled)
        col = layout.column(align=True)
        if s is None:
            err = sessions.session_error(obj)
            if err:
                col.alert = True
                _wrapped_label(col, context, err)
            else:
                _wrapped_label(col, context, "%s: not read yet (turn enforcement on)" % obj.name)
            return
        n_anim = sum(1 for ch in s.channels if ch.good is not None)
        _wrapped_label(col, context, "%s: %d channels, %d animated" % (obj.name, len(s.channels),
                                                                      n_anim))
        note = compat.slot_note(obj.data.shape_keys)
        if note:
            _wrapped_label(col, context, note, icon='INFO')
        if s.build_error:
            col.alert = True
            _wrapped_label(col, context, s.build_error)
        if s.status:
            _wrapped_label(layout.column(align=True), context, s.status)
        col = layout.column(align=True)  # one per row: side by side both labels clip
        col.prop(props, "show_overlay", toggle=True, icon='OVERLAY')
        col.prop(props, "show_insertion", toggle=True, icon='KEYFRAME')
        if props.show_insertion and overlay.insertion_status():
            _wrapped_label(col, context, overlay.insertion_status(), indent=20, icon='INFO')


class MIEN_PT_requirements(_ObjectPanel, bpy.types.Panel):
    bl_label = "Requirements"
    bl_idname = "MIEN_PT_requirements_graph"

    def draw(self, context):
        layout = self.layout
        s = sessions.get_session(context, create=False)
        col = layout.column(align=True)
        col.operator("mien.load_requirements", icon='FILEBROWSER')
        col.operator("mien.load_requirements_text", text="From Text", icon='TEXT')
        if s is None:
            _wrapped_label(layout.column(align=True), context,
                           "Requirements loaded now are enforced when Live Enforcement is "
                           "switched on", icon='INFO')
            return
        try:
            info = s.model.requirements()
        except engine.MienError as e:
            layout.label(text=e.message, icon='ERROR')
            return
        reqs = info.get("requirements", [])
        by_set = {}
        for r in reqs:
            by_set.setdefault(r.get("set", ""), []).append(r)
        for set_name, items in sorted(by_set.items()):
            posed = any(r.get("posed") for r in items)
            box = layout.box()
            row = box.row()
            op = row.operator("mien.pose_set", text="", icon='CHECKBOX_HLT' if posed else 'CHECKBOX_DEHLT',
                              emboss=False)
            op.set_name = set_name
            op.posed = not posed
            sources = sorted({r.get("source", "") for r in items})
            origins = sorted({r.get("origin", "") for r in items})
            row.label(text="%s (%d)" % (set_name or "(no set)", len(items)))
            col = box.column(align=True)
            _wrapped_label(col, context, "source: " + ", ".join(sources), indent=12)
            if origins:
                _wrapped_label(col, context, ", ".join(o for o in origins if o), indent=32,
                               icon='FILE')
        srcs = info.get("sources", [])
        if srcs:
            layout.label(text="Sources:")
            row = layout.row(align=True)
            for src in srcs:
                name = src.get("name", src) if isinstance(src, dict) else src
                posed = src.get("posed", True) if isinstance(src, dict) else True
                op = row.operator("mien.pose_source", text=str(name),
                                  depress=bool(posed))
                op.source = str(name)
                op.posed = not posed


class MIEN_PT_policy(_SubPanel, bpy.types.Panel):
    bl_label = "Blocking Policy"
    bl_idname = "MIEN_PT_policy_graph"

    @classmethod
    def poll(cls, context):
        return engine.available()

    def draw(self, context):
        props = context.scene.mien
        col = self.layout.column(align=True)
        col.prop(props, "block_local")
        sub = col.row(align=True)       # on its own row: beside the toggle both labels clip
        sub.active = props.block_local
        sub.prop(props, "window")
        col.prop(props, "block_left_to_right")
        col.prop(props, "block_keep_timing")
        col.prop(props, "block_keep_values")
        col.separator()
        col.prop(props, "keep_violations")


class MIEN_PT_legend(_SubPanel, bpy.types.Panel):
    """What the overlay's key markers mean; the swatches are the colours drawn (click one to
    change it)."""
    bl_label = "Key Colours"
    bl_idname = "MIEN_PT_legend_graph"

    @classmethod
    def poll(cls, context):
        return engine.available() and context.scene.mien.show_overlay

    def draw(self, context):
        legend = context.window_manager.mien_legend
        col = self.layout.column(align=True)
        for status, label, meaning in key_status.LEGEND:
            split = col.split(factor=0.18, align=True)
            split.prop(legend, label.lower(), text="")
            _wrapped_label(split.column(align=True), context, "%s: %s" % (label, meaning),
                           indent=50)
        _wrapped_label(self.layout.column(align=True), context,
                       "The fill is the status of the key's value, the ring that of its time",
                       indent=24, icon='INFO')


class MIEN_PT_expressions(_SessionPanel, bpy.types.Panel):
    bl_label = "Expressions"
    bl_idname = "MIEN_PT_expressions_graph"
    bl_options = {'DEFAULT_CLOSED'}

    def draw(self, context):
        props = context.scene.mien
        layout = self.layout
        row = layout.row(align=True)
        row.prop(props, "expressions_path", text="")
        row.operator("mien.load_expressions", text="", icon='FILE_REFRESH')
        layout.prop(props, "expression")
        row = layout.row(align=True)
        row.prop(props, "expression_choice", expand=True)
        sub = layout.row(align=True)
        sub.active = props.expression_choice == 'RANDOM'
        sub.prop(props, "seed")
        layout.prop(props, "intensity", slider=True)
        layout.operator("mien.insert_expression", icon='ADD')


class MIEN_PT_local(_SessionPanel, bpy.types.Panel):
    bl_label = "Local Constraints"
    bl_idname = "MIEN_PT_local_graph"
    bl_options = {'DEFAULT_CLOSED'}

    def draw(self, context):
        col = self.layout.column(align=True)
        col.label(text="From the selected keys:")
        grid = col.grid_flow(columns=2, align=True)
        for kind, label, _description, _code in local_constraints.KINDS:
            op = grid.operator("mien.add_local_constraint", text=label)
            op.kind = kind


class MIEN_PT_conflict(_SubPanel, bpy.types.Panel):
    bl_label = "Last Conflict"
    bl_idname = "MIEN_PT_conflict_graph"

    @classmethod
    def poll(cls, context):
        return engine.available() and bool(context.scene.mien.last_conflict or
                                           context.scene.mien.last_conflict_requirements)

    def draw(self, context):
        props = context.scene.mien
        col = self.layout.column(align=True)
        col.alert = True
        _wrapped_label(col, context, props.last_conflict or "No acceptable repair")
        if props.last_conflict_requirements:
            col.label(text="Requirements in the way:")
            for name in props.last_conflict_requirements.split(", "):
                col.label(text=name, icon='DOT')


class MIEN_PT_check(_ObjectPanel, bpy.types.Panel):
    bl_label = "Check and Repair"
    bl_idname = "MIEN_PT_check_graph"

    def draw(self, context):
        props = context.scene.mien
        layout = self.layout
        layout.operator("mien.check", icon='VIEWZOOM')
        row = layout.row(align=True)
        op = row.operator("mien.repair", text="Dry Run", icon='INFO')
        op.dry_run = True
        op = row.operator("mien.repair", text="Repair", icon='MODIFIER')
        op.dry_run = False
        if props.checked >= 0:
            _wrapped_label(layout, context, "%d violations in %d constraints" % (
                len(props.violations), props.checked))
        if len(props.violations):
            layout.template_list("MIEN_UL_violations", "", props, "violations", props,
                                 "violations_index", rows=6)
            if 0 <= props.violations_index < len(props.violations):
                v = props.violations[props.violations_index]
                box = layout.box()
                col = box.column(align=True)
                col.label(text=v.requirement, icon='ERROR')
                for line in ("source %s, set %s, scope %s" % (v.source, v.set_name or "(none)", v.scope),
                             "channels: %s" % v.channels, "frames: %s" % v.frames,
                             "measured %.5g, allowed [%.5g, %.5g]" % (v.measured, v.allowed_lo,
                                                                      v.allowed_hi)):
                    _wrapped_label(col, context, line, indent=12)
        if props.repair_summary:
            box = layout.box()
            col = box.column(align=True)
            _wrapped_label(col, context, props.repair_summary, indent=12)
            for ln in props.repair_lines[:20]:
                _wrapped_label(col, context, "%s: %d keys, max dt %.3g, max dv %.4g" % (
                    ln.channel, ln.keys, ln.largest_time, ln.largest_value), indent=12)
            if len(props.repair_lines) > 20:
                col.label(text="... %d more channels" % (len(props.repair_lines) - 20))


class MIEN_MT_main(bpy.types.Menu):
    """Mien's operators in the Key menu of the Graph Editor and the Dope Sheet: Blender 3.x's F3
    menu search finds operators through the menus that hold them ("Key > Mien > ...")"""
    bl_label = "Mien"
    bl_idname = "MIEN_MT_main"

    def draw(self, context):
        layout = self.layout
        layout.prop(context.scene.mien, "enabled")
        layout.separator()
        layout.operator("mien.check", icon='VIEWZOOM')
        layout.operator("mien.repair", text="Repair Animation", icon='MODIFIER').dry_run = False
        layout.operator("mien.repair", text="Repair Animation (Dry Run)", icon='INFO').dry_run = True
        layout.separator()
        layout.operator("mien.load_requirements", text="Load Requirements...", icon='FILEBROWSER')
        layout.operator("mien.load_requirements_text", text="Load Requirements from Text...",
                        icon='TEXT')
        layout.operator("mien.load_expressions", icon='FILE_REFRESH')
        layout.operator("mien.insert_expression", icon='ADD')
        layout.operator_menu_enum("mien.add_local_constraint", "kind", text="Add Local Constraint")
        layout.menu("MIEN_MT_selection")
        layout.separator()
        layout.operator("mien.reload_library", icon='FILE_REFRESH')


def _menu_entry(self, context):
    self.layout.separator()
    self.layout.menu("MIEN_MT_main")


MENUS = ("GRAPH_MT_key", "DOPESHEET_MT_key")


_graph_panels = (MIEN_PT_main, MIEN_PT_requirements, MIEN_PT_policy, MIEN_PT_expressions,
                 MIEN_PT_local, MIEN_PT_conflict, MIEN_PT_check, MIEN_PT_legend)


def _dopesheet_variant(cls):
    """The same panel in the Dope Sheet's sidebar."""
    attrs = {k: v for k, v in cls.__dict__.items() if not k.startswith("__")}
    attrs["bl_space_type"] = 'DOPESHEET_EDITOR'
    attrs["bl_idname"] = cls.bl_idname.replace("_graph", "_dopesheet")
    parent = getattr(cls, "bl_parent_id", None)
    if parent:
        attrs["bl_parent_id"] = parent.replace("_graph", "_dopesheet")
    name = cls.__name__ + "_dopesheet"
    return type(name, cls.__bases__, attrs)


classes = (MIEN_UL_violations, MIEN_MT_main) + _graph_panels + tuple(_dopesheet_variant(c) for c in _graph_panels)


def register():
    for c in classes:
        bpy.utils.register_class(c)
    for m in MENUS:
        menu = getattr(bpy.types, m, None)
        if menu is not None:
            menu.append(_menu_entry)


def unregister():
    for m in MENUS:
        menu = getattr(bpy.types, m, None)
        if menu is not None:
            menu.remove(_menu_entry)
    for c in reversed(classes):
        bpy.utils.unregister_class(c)
