# Builds small .blend scenes for the mien-check command tests (run inside Blender):
#   blender -b --factory-startup --python make_scene.py -- KIND OUT.blend
# KIND:
#   overshoot  one object "Face" with shape keys JawOpen and MouthSmileLeft; JawOpen has Bezier
#              keys 0 @1, 0.9 @11, 0.9 @21, 0 @31 with free handles that overshoot to about 1.1
#              between 11 and 21 (unequal handles: the peak is not mid-way) and, through a right
#              handle at 21 longer than the segment (Blender shortens it), between 21 and 31;
#              the keys themselves stay inside [0, 0.95]. OUT.truth.json: per key interval,
#              Blender's own fc.evaluate every 0.001 frame: [start, end, peak frame, peak value].
#   easing     one object "Face", JawOpen keys 0 @1, 0.9 @11 (BACK easing: it overshoots 0.9 before
#              settling), 0.9 @21 (LINEAR). Checked from Blender's samples. OUT.truth.json as above.
#   bezier_take  facial_30fps.blend with every key made Bezier with AUTO (unclamped) handles,
#              the way a curve an animator keyed looks: it overshoots around its extremes.
#   subframe   one object "Face" at 24 fps, JawOpen keys 0 @1, 0.8 @1.5, 0 @3 (LINEAR).
#   two        two objects with animated shape keys ("FaceA", "FaceB"): needs --object; and
#              "Plain", a mesh without shape keys.
#   excerpt    facial_30fps.blend (path in $MIEN_SHARED_DIR) with every key after frame 120
#              removed: a real take that meets the example requirements.
import os
import sys

import bpy

# the add-on's compat.py, alone: the Key's curves through its slot on every Blender version
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "addon", "mien"))
import compat  # noqa: E402

kind, out = sys.argv[sys.argv.index("--") + 1:][:2]


def face(name):
    mesh = bpy.data.meshes.new(name)
    mesh.from_pydata([(0, 0, 0), (1, 0, 0), (0, 1, 0)], [], [(0, 1, 2)])
    obj = bpy.data.objects.new(name, mesh)
    bpy.context.scene.collection.objects.link(obj)
    obj.shape_key_add(name="Basis")
    return obj


def keys(obj, shape, points, interpolation="LINEAR"):
    kb = obj.data.shape_keys.key_blocks.get(shape) or obj.shape_key_add(name=shape)
    for frame, value in points:
        kb.value = value
        kb.keyframe_insert("value", frame=frame)
    fc = compat.shape_key_fcurve(obj.data.shape_keys, shape)
    for kp in fc.keyframe_points:
        kp.interpolation = interpolation
    return fc


def write_truth(fc):
    """Per key interval, the curve's top by Blender's own evaluation every 0.001 frame."""
    import json
    truth = []
    kp = fc.keyframe_points
    for a, b in zip(kp[:-1], kp[1:]):
        n = int(round((b.co[0] - a.co[0]) * 1000))
        best = max((fc.evaluate(a.co[0] + i / 1000), a.co[0] + i / 1000) for i in range(1, n))
        truth.append([a.co[0], b.co[0], best[1], best[0]])
    with open(out + ".truth.json", "w") as f:
        json.dump(truth, f)


if kind == "overshoot":
    scene = bpy.context.scene
    scene.render.fps = 30
    obj = face("Face")
    fc = keys(obj, "JawOpen", [(1, 0.0), (11, 0.9), (21, 0.9), (31, 0.0)], "BEZIER")
    kp = fc.keyframe_points
    # Free handles pulling the curve up between the two 0.9 keys.
    kp[1].handle_right_type = "FREE"
    kp[2].handle_left_type = "FREE"
    kp[2].handle_right_type = "FREE"
    kp[1].handle_right = (13.0, 1.2)
    kp[2].handle_left = (19.5, 1.15)
    kp[2].handle_right = (40.0, 1.7)
    fc.update()
    keys(obj, "MouthSmileLeft", [(1, 0.0), (31, 0.2)])
    write_truth(fc)
elif kind == "easing":
    bpy.context.scene.render.fps = 30
    fc = keys(face("Face"), "JawOpen", [(1, 0.0), (11, 0.9), (21, 0.9)])
    fc.keyframe_points[0].interpolation = "BACK"
    fc.update()
    write_truth(fc)
elif kind == "bezier_take":
    path = os.path.join(os.environ["MIEN_SHARED_DIR"], "data", "livelinkface", "facial_30fps.blend")
    bpy.ops.wm.open_mainfile(filepath=path, load_ui=False, use_scripts=False)
    for fc in compat.key_fcurves(bpy.data.objects["LLF_Face"].data.shape_keys):
        for kp in fc.keyframe_points:
            kp.interpolation = "BEZIER"
            kp.handle_left_type = kp.handle_right_type = "AUTO"
        fc.update()
elif kind == "subframe":
    bpy.context.scene.render.fps = 24
    keys(face("Face"), "JawOpen", [(1, 0.0), (1.5, 0.8), (3, 0.0)])
elif kind == "two":
    for name in ("FaceA", "FaceB"):
        keys(face(name), "JawOpen", [(1, 0.0), (11, 0.5)])
    plain = bpy.data.objects.new("Plain", bpy.data.meshes.new("Plain"))  # no shape keys
    bpy.context.scene.collection.objects.link(plain)
elif kind == "excerpt":
    path = os.path.join(os.environ["MIEN_SHARED_DIR"], "data", "livelinkface", "facial_30fps.blend")
    bpy.ops.wm.open_mainfile(filepath=path, load_ui=False, use_scripts=False)
    obj = bpy.data.objects["LLF_Face"]
    for fc in compat.key_fcurves(obj.data.shape_keys):
        for kp in reversed(list(fc.keyframe_points)):
            if kp.co[0] > 120:
                fc.keyframe_points.remove(kp, fast=True)
        fc.update()
else:
    raise SystemExit("unknown scene kind " + kind)

bpy.ops.wm.save_as_mainfile(filepath=out, compress=False)
