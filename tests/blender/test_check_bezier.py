"""The add-on's Check between keys: Bezier segments are evaluated exactly by the
engine (mien_check_curves, from the keys, handles and interpolation read with foreach_get), so
the reported peak is the curve's true top as Blender's own fc.evaluate draws it; easing
segments are sampled with fc.evaluate."""
import json

import bpy
import pytest

from conftest import FACE_SET, fcurve, load_requirements, make_face
from mien import checking

JAW_RANGE = FACE_SET + '''[[requirement]]
name = "jaw range"
scope = "channel"
channel = "JawOpen"
constraint = "v in [0, 0.8]"
'''


def set_handles(obj, index, left, right):
    k = fcurve(obj, "JawOpen").keyframe_points[index]
    k.handle_left_type = 'FREE'
    k.handle_right_type = 'FREE'
    k.handle_left = left
    k.handle_right = right


def dense_top(fc, a, b, step=0.0005):
    """Blender's curve between frames a and b, evaluated every `step` frame: (frame, value) of
    its highest point."""
    n = int(round((b - a) / step))
    return max(((a + (b - a) * i / n, fc.evaluate(a + (b - a) * i / n)) for i in range(1, n)),
               key=lambda p: p[1])


def between(props):
    out = {}
    for v in props.violations:
        if v.kind == "between_keys" and v.requirement == "jaw range":
            out[tuple(json.loads(v.frames_json))] = v
    return out


def test_exact_bezier_peaks_are_reported(enable):
    # Keys inside the range (0, 0.7, 0.7, 0); between 11 and 21 free handles of unequal length
    # push the curve above 0.8 off-centre; between 21 and 31 the right handle of 21 reaches past
    # the next key (Blender shortens it before evaluating).
    obj = make_face({"JawOpen": [(1, 0.0), (11, 0.7), (21, 0.7), (31, 0.0)]}, interpolation='BEZIER')
    set_handles(obj, 1, (8, 0.7), (13, 0.97))
    set_handles(obj, 2, (18.5, 0.88), (40, 1.9))
    fc = fcurve(obj, "JawOpen")
    fc.update()
    s = enable()
    load_requirements(s, JAW_RANGE)
    assert bpy.ops.mien.check() == {'FINISHED'}
    props = bpy.context.scene.mien
    found = between(props)
    assert len(found) == 2, [(v.requirement, v.kind, v.frames_json) for v in props.violations]
    (f1,), (f2,) = sorted(found)
    assert 11 < f1 < 21 < f2 < 31, (f1, f2)
    for (frame,), v in found.items():
        a, b = (11, 21) if frame < 21 else (21, 31)
        top_t, top_v = dense_top(fc, a, b)
        # The reported peak is Blender's curve at the reported frame, and no frame of the
        # segment (every 0.0005 frame) is higher: the exact top, to Blender's float precision.
        assert v.measured == pytest.approx(fc.evaluate(frame), abs=2e-6), (frame, v.measured)
        assert v.measured >= top_v - 2e-6, (frame, v.measured, top_t, top_v)
        assert v.measured <= top_v + 1e-5, (frame, v.measured, top_t, top_v)
        assert abs(frame - top_t) < 0.01, (frame, top_t)
        assert (v.allowed_lo, v.allowed_hi) == (0.0, pytest.approx(0.8))
        # Eight evenly spaced samples per segment would miss the top.
        coarse = max(fc.evaluate(a + (b - a) * k / 8) for k in range(1, 8))
        assert v.measured > coarse + 5e-4, (frame, v.measured, coarse)
    assert abs(f1 - 16) > 0.5  # unequal handles: not mid-way


def test_easing_segment_is_checked_from_blender_samples(enable):
    # BACK easing overshoots its end key: not Bezier, so the add-on samples it with fc.evaluate.
    obj = make_face({"JawOpen": [(1, 0.0), (11, 0.75), (21, 0.75)]})
    k = fcurve(obj, "JawOpen").keyframe_points[0]
    k.interpolation = 'BACK'
    k.easing = 'EASE_OUT'
    k.back = 1.70158  # Blender's default; keys made with keyframe_points.add() have 0
    fc = fcurve(obj, "JawOpen")
    fc.update()
    top_t, top_v = dense_top(fc, 1, 11)
    assert top_v > 0.8
    s = enable()
    load_requirements(s, JAW_RANGE)
    assert bpy.ops.mien.check() == {'FINISHED'}
    found = between(bpy.context.scene.mien)
    assert len(found) == 1, found
    ((frame,), v), = found.items()
    assert 1 < frame < 11
    assert v.measured == pytest.approx(fc.evaluate(frame), abs=1e-6)
    assert 0.8 < v.measured <= top_v + 1e-6


def test_linear_keys_have_nothing_between_them(enable):
    make_face({"JawOpen": [(1, 0.0), (11, 0.79), (21, 0.0)]})
    s = enable()
    load_requirements(s, JAW_RANGE)
    assert bpy.ops.mien.check() == {'FINISHED'}
    assert list(bpy.context.scene.mien.violations) == []
    checking.sample_between_keys(s, [0])
    assert s.model.check()["samples"] == 0
    # the same keys as Bezier (auto-clamped handles: flat at the top key) stay inside too,
    # but are checked between the keys
    k = fcurve(bpy.context.object, "JawOpen").keyframe_points
    for key in k:
        key.interpolation = 'BEZIER'
    fcurve(bpy.context.object, "JawOpen").update()
    checking.sample_between_keys(s, [0])
    report = s.model.check()
    assert report["violations"] == [] and report["samples"] == 0  # monotone segments: no extreme
