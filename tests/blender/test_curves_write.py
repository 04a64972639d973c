"""The one-key writer of a drag (curves.write_key) writes the key in place, exactly what RNA then
reads, and nothing else of the curve."""
import array

from conftest import make_face
from mien import compat, curves


def _bezier_jaw():
    obj = make_face({"JawOpen": [(1, 0.0), (10, 0.6), (20, 0.1), (30, 0.4)]},
                    interpolation='BEZIER')
    fc = compat.shape_key_fcurve(obj.data.shape_keys, "JawOpen")
    fc.update()  # automatic handles: each key's handles differ from the key
    return fc


def _read(fc, prop):
    kp = fc.keyframe_points
    out = array.array("f", [0.0]) * (2 * len(kp))
    kp.foreach_get(prop, out)
    return out


def test_write_key_writes_in_place_exactly():
    fc = _bezier_jaw()
    co, hl, hr = _read(fc, "co"), _read(fc, "handle_left"), _read(fc, "handle_right")
    before = {p: _read(fc, p) for p in ("co", "handle_left", "handle_right")}
    types = [(k.interpolation, k.handle_left_type, k.handle_right_type) for k in fc.keyframe_points]
    j = 1
    co[2 * j], co[2 * j + 1] = 11.25, 0.4375
    hl[2 * j], hl[2 * j + 1] = 8.5, 0.25
    hr[2 * j], hr[2 * j + 1] = 14.0, 0.5
    curves._in_place[0] = None  # decided again on this curve
    curves.write_key(fc.keyframe_points, j, co, hl, hr)
    assert curves._in_place[0] is True, "the keyframe's memory layout was recognised"
    k = fc.keyframe_points[j]
    assert tuple(k.co) == (11.25, 0.4375)
    assert tuple(k.handle_left) == (8.5, 0.25)
    assert tuple(k.handle_right) == (14.0, 0.5)
    after = {p: _read(fc, p) for p in ("co", "handle_left", "handle_right")}
    for p in after:
        for i in range(len(after[p]) // 2):
            if i != j:
                assert after[p][2 * i:2 * i + 2] == before[p][2 * i:2 * i + 2], (p, i)
    assert types == [(k.interpolation, k.handle_left_type, k.handle_right_type)
                     for k in fc.keyframe_points]
    # Blender evaluates the curve from what was written
    assert abs(fc.evaluate(11.25) - 0.4375) < 1e-6


def test_layout_not_told_from_a_key_whose_handles_are_on_it():
    obj = make_face({"Smile": [(1, 0.0), (5, 0.0)]}, interpolation='LINEAR')
    fc = compat.shape_key_fcurve(obj.data.shape_keys, "Smile")
    k = fc.keyframe_points[0]
    k.handle_left_type = k.handle_right_type = 'FREE'
    k.handle_left = k.handle_right = tuple(k.co)
    assert curves._layout_matches(k) is None
    k.handle_right = (2.0, 0.5)
    assert curves._layout_matches(k) is True
