# SPDX-License-Identifier: GPL-3.0-or-later
"""Blender version differences, kept in one place.

Shape-key animation lives on the Key datablock: ``key.animation_data.action``.
- Blender < 4.4: ``action.fcurves``.
- Blender 4.4+: actions are slotted; the Key's curves are in the channelbag of its slot
  (``action.layers[0].strips[0].channelbag(slot)``); one action may hold several IDs' slots
  (keying a mesh's shape keys reuses the object's or mesh's action).
- Blender 5.0 removed ``Action.fcurves`` (and ``groups``, ``id_root``): only the channelbag path.

This module imports nothing but bpy (and gpu, bpy_extras when used) and nothing of the add-on,
so the scripts that run inside Blender without the add-on (mien_check_export.py, the test scene
scripts) import this file on its own (``import compat`` with this folder on sys.path, or as
mien_compat.py beside mien_check_export.py, with curves.py as mien_curves.py).
"""

import bpy

VERSION = bpy.app.version
SLOTTED = VERSION >= (4, 4, 0)
# gpu built-in shader name for a flat colour (the "2D_"/"3D_" prefixes were dropped in 4.0)
UNIFORM_COLOR_SHADER = "UNIFORM_COLOR" if VERSION >= (3, 4, 0) else "2D_UNIFORM_COLOR"
# 4.5+ (and the Vulkan backend) ignore the GL point size and line width for UNIFORM_COLOR:
# sized points and wide lines take their own shaders, sized through uniforms.
SIZED_SHADERS = VERSION >= (4, 5, 0)

# Key datablock name -> (Mien assigned the slot, text): what Mien did about a Key whose action
# has no slot assigned (the panel shows it instead of a silent "0 animated").
slot_notes = {}


# ---------------------------------------------------------------------- slots (4.4+)
def _is_shape_key_path(path):
    return path.startswith("key_blocks[")


def _bag_of(action, slot):
    """The channelbag of one slot (first layer and strip), or None."""
    try:
        from bpy_extras import anim_utils
        get = getattr(anim_utils, "action_get_channelbag_for_slot", None)
        if get is not None:
            return get(action, slot)
    except ImportError:
        pass
    for layer in action.layers:
        for strip in layer.strips:
            bag = strip.channelbag(slot)
            if bag is not None:
                return bag
    return None


def _suitable_slots(animdata, action):
    slots = getattr(animdata, "action_suitable_slots", None)
    if slots is None:
        slots = [s for s in action.slots if s.target_id_type in ('KEY', 'UNSPECIFIED')]
    return list(slots)


def pick_slot(key):
    """For a Key whose action has no slot assigned: the slot Mien uses, or None.
    A slot Blender deems suitable for the Key, preferring one typed KEY, then one that holds
    shape-key curves, then the first. Nothing is written."""
    ad = key.animation_data
    action = ad.action if ad else None
    if action is None:
        return None
    best, best_rank = None, None
    for i, slot in enumerate(_suitable_slots(ad, action)):
        bag = _bag_of(action, slot)
        has_curves = bag is not None and any(_is_shape_key_path(fc.data_path) for fc in bag.fcurves)
        rank = (slot.target_id_type != 'KEY', not has_curves, i)
        if best_rank is None or rank < best_rank:
            best, best_rank = slot, rank
    return best


def key_slot(key):
    """The slot of the Key's action its curves are read from: the assigned one, else a picked
    suitable one (recorded in slot_notes), else None."""
    ad = key.animation_data
    if ad is None or ad.action is None:
        return None
    slot = ad.action_slot
    if slot is not None:
        return slot
    slot = pick_slot(key)
    if slot is None:
        text = "The Key's action '%s' has no slot for it: Mien sees no curves on it" % ad.action.name
    else:
        text = ("The Key's action '%s' has no slot assigned: Mien reads its slot '%s' (Blender "
                "plays it once it is assigned; Mien assigns it at its first new key)"
                % (ad.action.name, slot.name_display))
    slot_notes[key.name] = (False, text)
    return slot


def _assign_slot(key, ad):
    """The Key's slot for writing: the assigned one, else the picked one, assigned now, else a
    new KEY slot named after the Key. Never a second slot beside a suitable one."""
    if ad.action_slot is not None:
        return ad.action_slot
    slot = pick_slot(key)
    if slot is not None:
        ad.action_slot = slot
        slot_notes[key.name] = (True, "The Key's action '%s' had no slot assigned: Mien assigned "
                                      "its slot '%s'" % (ad.action.name, slot.name_display))
        return slot
    slot = ad.action.slots.new(id_type='KEY', name=key.name)
    ad.action_slot = slot
    slot_notes.pop(key.name, None)
    return slot


def _channelbag(key, ad, create):
    if create:
        slot = _assign_slot(key, ad)
    else:
        slot = key_slot(key)
        if slot is None:
            return None
    action = ad.action
    bag = _bag_of(action, slot)
    if bag is not None or not create:
        return bag
    try:
        from bpy_extras import anim_utils
        ensure = getattr(anim_utils, "action_ensure_channelbag_for_slot", None)  # 5.0+
        if ensure is not None:
            return ensure(action, slot)
    except ImportError:
        pass
    if not action.layers:
        action.layers.new("Layer")
    layer = action.layers[0]
    if not layer.strips:
        layer.strips.new(type='KEYFRAME')
    return layer.strips[0].channelbag(slot, ensure=True)


def slot_note(key):
    """What Mien did about the Key's unassigned slot ('' when it has one assigned)."""
    if key is None or not SLOTTED:
        return ""
    ad = key.animation_data
    if ad is None or ad.action is None:
        return ""
    if ad.action_slot is None:
        key_slot(key)
    elif not slot_notes.get(key.name, (True, ""))[0]:
        slot_notes.pop(key.name, None)  # assigned since, by the user
    return slot_notes.get(key.name, (False, ""))[1]


def shared_action(key):
    """True when the Key's action also animates other datablocks (4.4+ related-ID sharing:
    object, mesh and Key in one action)."""
    ad = key.animation_data if key else None
    action = ad.action if ad else None
    if action is None or not SLOTTED:
        return False
    return len(action.slots) > 1


def other_slots_digest(key):
    """A cheap identity of the curves of the other slots of the Key's shared action (the
    object's and mesh's own animation), to tell their edits from the Key's."""
    import array
    ad = key.animation_data
    action = ad.action
    mine = ad.action_slot or key_slot(key)
    parts = []
    for slot in action.slots:
        if mine is not None and slot == mine:
            continue
        bag = _bag_of(action, slot)
        if bag is None:
            continue
        for fc in bag.fcurves:
            kp = fc.keyframe_points
            co = array.array("f", bytes(8 * len(kp)))
            if len(kp):
                kp.foreach_get("co", co)
            parts.append(fc.data_path.encode() + b"%d" % fc.array_index + co.tobytes())
    return hash(b"|".join(parts))


# ---------------------------------------------------------------------- the Key's F-curves
def fcurve_collection(key, create=False):
    """The collection holding the Key's F-curves (supports .new/.remove/.find), or None."""
    if key is None:
        return None
    ad = key.animation_data
    if ad is None:
        if not create:
            return None
        ad = key.animation_data_create()
    if ad.action is None:
        if not create:
            return None
        ad.action = bpy.data.actions.new(key.name + "Action")
    if SLOTTED:
        bag = _channelbag(key, ad, create)
        return bag.fcurves if bag is not None else None
    return ad.action.fcurves


def key_fcurves(key):
    """All F-curves animating the Key (empty list if none)."""
    coll = fcurve_collection(key)
    return list(coll) if coll is not None else []


def find_fcurve(key, data_path, index=0):
    coll = fcurve_collection(key)
    if coll is None:
        return None
    if hasattr(coll, "find"):
        return coll.find(data_path, index=index)
    for fc in coll:
        if fc.data_path == data_path and fc.array_index == index:
            return fc
    return None


def new_fcurve(key, data_path, index=0):
    coll = fcurve_collection(key, create=True)
    return coll.new(data_path, index=index)


def remove_fcurve(key, fcurve):
    """Remove one of the Key's F-curves (from the action on < 4.4, from its channelbag on 4.4+)."""
    coll = fcurve_collection(key)
    if coll is not None and fcurve is not None:
        coll.remove(fcurve)


def shape_key_path(name):
    return 'key_blocks["%s"].value' % bpy.utils.escape_identifier(name)


def shape_key_fcurve(key, name):
    """The F-curve of one shape key's value, or None."""
    return find_fcurve(key, shape_key_path(name))


# ---------------------------------------------------------------------- Graph Editor drawing
_shaders = {}


def overlay_shader(primitive):
    """The built-in flat-colour shader for 'TRIS', 'LINES' or 'POINTS'."""
    name = UNIFORM_COLOR_SHADER
    if SIZED_SHADERS:
        name = {"POINTS": "POINT_UNIFORM_COLOR", "LINES": "POLYLINE_UNIFORM_COLOR"}.get(primitive, name)
    shader = _shaders.get(name)
    if shader is None:
        import gpu
        shader = _shaders[name] = gpu.shader.from_builtin(name)
    return shader


def overlay_size(shader, primitive, size):
    """Line width or point size for the next draw with `shader` (bound): uniforms of 4.5+'s
    shaders, GL state before. Returns a function that puts the GL state back."""
    import gpu
    if SIZED_SHADERS:
        if primitive == "LINES":
            shader.uniform_float("viewportSize", gpu.state.viewport_get()[2:])
            shader.uniform_float("lineWidth", size)
        elif primitive == "POINTS":
            # the shader's size reaches gl_PointSize only with program point size on (else 1 px)
            gpu.state.program_point_size_set(True)
            shader.uniform_float("size", size)
            return lambda: gpu.state.program_point_size_set(False)
        return lambda: None
    if primitive == "LINES" and size != 1.0:
        gpu.state.line_width_set(size)
        return lambda: gpu.state.line_width_set(1.0)
    if primitive == "POINTS" and size != 1.0:
        gpu.state.point_size_set(size)
        return lambda: gpu.state.point_size_set(1.0)
    return lambda: None


def sequencer_strips(scene):
    """The scene's top-level sequencer strips, created if needed (``sequences`` before 4.4,
    ``strips`` from 4.4; 5.0 removed ``sequences``)."""
    editor = scene.sequence_editor or scene.sequence_editor_create()
    return editor.strips if hasattr(editor, "strips") else editor.sequences
