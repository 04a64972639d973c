"""Slotted actions (Blender 4.4+; collected there only, see conftest.py): a Key whose action has
no slot assigned, an action shared by the object, mesh and Key, and where new curves go."""
import bpy
import pytest

from conftest import REQ_JAW_STEP, load_requirements, make_face, path_of, update, violations
from mien import compat, sessions


def face_without_slots(name="Face"):
    """A mesh with shape keys and no animation yet."""
    mesh = bpy.data.meshes.new(name)
    mesh.from_pydata([(0, 0, 0), (1, 0, 0), (0, 1, 0)], [], [(0, 1, 2)])
    obj = bpy.data.objects.new(name, mesh)
    bpy.context.scene.collection.objects.link(obj)
    obj.shape_key_add(name="Basis")
    for ch in ("JawOpen", "Smile"):
        obj.shape_key_add(name=ch, from_mix=False)
    bpy.context.view_layer.objects.active = obj
    obj.select_set(True)
    return obj


def unassigned_slot_face():
    """What a script that assigns the action first and adds curves through the 4.4 legacy API
    leaves (and an appended action, or one whose slot did not auto-assign): the Key's action
    holds the curves in a slot that is not assigned to the Key."""
    obj = face_without_slots()
    key = obj.data.shape_keys
    action = bpy.data.actions.new("TakeAction")
    slot = action.slots.new(id_type='KEY', name="Take")
    layer = action.layers.new("Layer")
    strip = layer.strips.new(type='KEYFRAME')
    bag = strip.channelbag(slot, ensure=True)
    for ch, pts in (("JawOpen", [(1, 0.0), (10, 0.2), (20, 0.0)]), ("Smile", [(1, 0.1), (30, 0.3)])):
        fc = bag.fcurves.new(path_of(ch), index=0)
        for t, v in pts:
            fc.keyframe_points.insert(t, v, options={'FAST'})
        fc.update()
    key.animation_data_create()
    key.animation_data.action = action
    key.animation_data.action_slot = None  # assigning the action picked its only slot
    assert key.animation_data.action_slot is None
    return obj, action, slot


def test_unassigned_slot_is_picked_and_the_panel_says_so(enable):
    obj, action, slot = unassigned_slot_face()
    key = obj.data.shape_keys
    s = enable()
    animated = [ch.name for ch in s.channels if ch.good is not None]
    assert animated == ["JawOpen", "Smile"]  # not "0 animated"
    note = compat.slot_note(key)
    assert "no slot assigned" in note and "'Take'" in note and "TakeAction" in note
    # reading does not write: Blender's own state is left as it was
    assert key.animation_data.action_slot is None


def test_new_curve_goes_into_the_picked_slot_and_assigns_it(enable):
    obj, action, slot = unassigned_slot_face()
    key = obj.data.shape_keys
    s = enable()
    fc = compat.new_fcurve(key, path_of("Brow"))
    assert key.animation_data.action_slot == slot
    assert len(action.slots) == 1  # no duplicate slot beside the suitable one
    assert fc in list(compat.key_fcurves(key))
    assert "Mien assigned its slot 'Take'" in compat.slot_note(key)
    # once assigned, the edit path works as on any Key
    load_requirements(s, REQ_JAW_STEP)
    compat.find_fcurve(key, path_of("JawOpen")).keyframe_points[1].co = (10, 0.5)
    update()
    sessions.flush()
    assert violations(s) == []


def test_key_slot_gets_new_curves_never_a_second_slot(enable):
    obj = make_face({"JawOpen": [(1, 0.0), (10, 0.2), (20, 0.0)]})
    key = obj.data.shape_keys
    action = key.animation_data.action
    slots = [sl.identifier for sl in action.slots]
    compat.new_fcurve(key, path_of("Smile"))
    assert [sl.identifier for sl in action.slots] == slots
    assert sorted(fc.data_path for fc in compat.key_fcurves(key)) == [path_of("JawOpen"), path_of("Smile")]


def shared_action_face():
    """The object's transform keyed first, then its shape keys: Blender 4.4+ puts both into one
    action (related-ID sharing), the object's curves in one slot and the Key's in another."""
    obj = face_without_slots()
    for frame, x in ((1, 0.0), (20, 1.0)):
        obj.location.x = x
        obj.keyframe_insert("location", index=0, frame=frame)
    kb = obj.data.shape_keys.key_blocks["JawOpen"]
    for frame, v in ((1, 0.0), (10, 0.2), (20, 0.0), (40, 0.0)):
        kb.value = v
        kb.keyframe_insert("value", frame=frame)
    key = obj.data.shape_keys
    for kp in compat.find_fcurve(key, path_of("JawOpen")).keyframe_points:
        # as make_face's curves (keyframe_insert leaves its keys selected, and a moved selected
        # key is a drag, which stops at the boundary instead of repairing around)
        kp.interpolation = 'LINEAR'
        kp.select_control_point = kp.select_left_handle = kp.select_right_handle = False
    assert key.animation_data.action == obj.animation_data.action  # shared: what this tests
    return obj, key


def test_shared_action_reads_only_the_keys_curves_and_enforces(enable):
    obj, key = shared_action_face()
    s = enable()
    assert compat.shared_action(key)
    assert [fc.data_path for fc in compat.key_fcurves(key)] == [path_of("JawOpen")]
    assert [ch.name for ch in s.channels if ch.good is not None] == ["JawOpen"]
    load_requirements(s, REQ_JAW_STEP)
    compat.find_fcurve(key, path_of("JawOpen")).keyframe_points[1].co = (10, 0.5)
    update()
    sessions.flush()
    k = compat.find_fcurve(key, path_of("JawOpen")).keyframe_points
    assert k[1].co[1] == pytest.approx(0.5)
    assert k[0].co[1] >= 0.2 - 1e-4 and k[2].co[1] >= 0.2 - 1e-4  # repaired around
    assert violations(s) == []
    # new curves of the Key go into its own slot of the shared action
    n_slots = len(key.animation_data.action.slots)
    compat.new_fcurve(key, path_of("Smile"))
    assert len(key.animation_data.action.slots) == n_slots
    assert path_of("Smile") in [fc.data_path for fc in compat.key_fcurves(key)]
    assert all(fc.data_path == "location" for fc in
               compat._bag_of(obj.animation_data.action, obj.animation_data.action_slot).fcurves)


def test_object_animation_edits_do_not_make_mien_scan(enable):
    obj, key = shared_action_face()
    s = enable()
    update()
    scans = len(s.timings)
    obj_bag = compat._bag_of(obj.animation_data.action, obj.animation_data.action_slot)
    for x in (2.0, 3.0, 4.0):
        obj_bag.fcurves[0].keyframe_points[1].co = (20, x)
        update()
    assert len(s.timings) == scans
    # an edit of the Key's curves in the same action still is one
    compat.find_fcurve(key, path_of("JawOpen")).keyframe_points[1].co = (10, 0.3)
    update()
    assert len(s.timings) == scans + 1
