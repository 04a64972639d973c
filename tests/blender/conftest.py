"""Fixtures for the headless Blender tests: a fresh file with a small face rig per test."""
import array
import os
import sys

import bpy
import pytest

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
if os.path.join(ROOT, "addon") not in sys.path:
    sys.path.insert(0, os.path.join(ROOT, "addon"))

import mien  # noqa: E402
from mien import compat, engine, sessions  # noqa: E402

if not hasattr(bpy.types.Scene, "mien"):
    mien.register()

# Slotted actions exist from Blender 4.4: their tests are collected there only (the count of
# tests run per Blender version, which tools/test.sh prints, shows it).
collect_ignore = [] if compat.SLOTTED else ["test_slots.py"]
# Drawing needs a GPU context, which a background Blender has only through gpu.init() (5.x).
import gpu  # noqa: E402
if not hasattr(gpu, "init"):
    collect_ignore.append("test_overlay_gpu.py")


# Requirement texts several suites load: set "face" of the physical source, one rule each.
FACE_SET = '''set = "face"
source = "physical"
'''
JAW_STEP = '''[[requirement]]
name = "jaw step"
scope = "channel"
channel = "JawOpen"
constraint = "v1 - v0 in [-0.3, 0.3]"
'''
KEY_GAP = '''[[requirement]]
name = "key gap"
scope = "general"
constraint = "t1 - t0 >= 4f"
'''
# A jaw limit that captures break, with a speed limit that ties the keys together.
REQ_JAW_LIMIT_SPEED = FACE_SET + '''[[requirement]]
name = "jaw limit"
scope = "channel"
channel = "JawOpen"
constraint = "v in [0, 0.7]"

[[requirement]]
name = "jaw speed"
scope = "channel"
channel = "JawOpen"
constraint = "(v1 - v0) / (t1 - t0) in [-0.8, 0.8]"
'''
REQ_JAW_STEP = FACE_SET + JAW_STEP
REQ_KEY_GAP = FACE_SET + KEY_GAP


def path_of(name):
    return 'key_blocks["%s"].value' % name


def make_face(curves, sliders=None, name="Face", interpolation='LINEAR'):
    """A mesh with a Basis and one shape key per curve, animated on its Key's action.
    curves: {shape key name: [(frame, value), ...]}"""
    sliders = sliders or {}
    mesh = bpy.data.meshes.new(name)
    mesh.from_pydata([(0, 0, 0), (1, 0, 0), (0, 1, 0)], [], [(0, 1, 2)])
    obj = bpy.data.objects.new(name, mesh)
    bpy.context.scene.collection.objects.link(obj)
    obj.shape_key_add(name="Basis")
    for ch in curves:
        kb = obj.shape_key_add(name=ch, from_mix=False)
        lo, hi = sliders.get(ch, (0.0, 1.0))
        kb.slider_min, kb.slider_max = lo, hi
    key = mesh.shape_keys
    for ch, pts in curves.items():
        fc = compat.new_fcurve(key, path_of(ch))
        kp = fc.keyframe_points
        kp.add(len(pts))
        kp.foreach_set("co", [x for p in pts for x in p])
        for k in kp:
            k.interpolation = interpolation
        fc.update()
        kp.foreach_set("select_control_point", [False] * len(pts))
        kp.foreach_set("select_left_handle", [False] * len(pts))
        kp.foreach_set("select_right_handle", [False] * len(pts))
    bpy.context.view_layer.objects.active = obj
    obj.select_set(True)
    return obj


def jaw_face():
    """JawOpen keyed at frames 1, 10, 20, 60 (a peak of 0.2 at 10), Smile at 1, 15, 40."""
    return make_face({"JawOpen": [(1, 0.0), (10, 0.2), (20, 0.0), (60, 0.0)],
                      "Smile": [(1, 0.1), (15, 0.3), (40, 0.1)]})


def fcurve(obj, ch):
    return compat.find_fcurve(obj.data.shape_keys, path_of(ch))


def keys(obj, ch):
    fc = fcurve(obj, ch)
    co = array.array("f", bytes(8 * len(fc.keyframe_points)))
    fc.keyframe_points.foreach_get("co", co)
    return [(co[2 * i], co[2 * i + 1]) for i in range(len(co) // 2)]


def handles(obj, ch):
    fc = fcurve(obj, ch)
    n = len(fc.keyframe_points)
    hl = array.array("f", bytes(8 * n))
    hr = array.array("f", bytes(8 * n))
    fc.keyframe_points.foreach_get("handle_left", hl)
    fc.keyframe_points.foreach_get("handle_right", hr)
    return list(hl), list(hr)


def select(obj, ch, indices):
    fc = fcurve(obj, ch)
    n = len(fc.keyframe_points)
    sel = [i in indices for i in range(n)]
    fc.keyframe_points.foreach_set("select_control_point", sel)


def deselect_all(obj):
    for fc in compat.key_fcurves(obj.data.shape_keys):
        n = len(fc.keyframe_points)
        fc.keyframe_points.foreach_set("select_control_point", [False] * n)


def move_key(obj, ch, index, t, v):
    """What Blender's transform does to a key: move it and its handles by the same offset."""
    k = fcurve(obj, ch).keyframe_points[index]
    dt, dv = t - k.co[0], v - k.co[1]
    k.co = (t, v)
    k.handle_left = (k.handle_left[0] + dt, k.handle_left[1] + dv)
    k.handle_right = (k.handle_right[0] + dt, k.handle_right[1] + dv)


def update():
    bpy.context.view_layer.update()


def push_undo_before_the_handler(message):
    """An undo step pushed as Blender's UI pushes a one-shot edit's: before Mien's handler has
    seen the edit. bpy.ops runs a depsgraph update before every operator, so the session is
    kept from acting on it, and the Key is tagged again for the next update to show Mien."""
    s = sessions.get_session()
    s.busy = True
    try:
        assert bpy.ops.ed.undo_push(message=message) == {'FINISHED'}
    finally:
        s.busy = False
    s.key.update_tag()


def session():
    return sessions.get_session()


def violations(s):
    """Violations of posed requirements, leaving out the slider-range report."""
    return s.model.check().get("violations", [])


@pytest.fixture(autouse=True)
def fresh_file():
    bpy.ops.wm.read_homefile(use_empty=True)
    sessions.drop_sessions()
    assert engine.available(), engine.load_error()
    yield
    sessions.drop_sessions()


@pytest.fixture
def enable():
    def _enable(policy_window=24.0):
        props = bpy.context.scene.mien
        props.window = policy_window
        props.enabled = True
        s = sessions.get_session()
        assert s is not None, sessions._messages
        return s
    return _enable


def load_requirements(s, text, origin="test.toml"):
    s.model.requirements_load_string(text, origin)
    s.model_changed()
