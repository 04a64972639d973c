"""Shape-key F-curves become channels, keys become CPs (Basis excluded, slider range = domain)."""
import bpy

from conftest import fcurve, keys, make_face, session
from mien import compat, engine, keydiff


def test_channels_are_shape_keys_without_basis(enable):
    obj = make_face({"JawOpen": [(1, 0.0), (10, 0.6), (20, 0.1)],
                     "BrowUp": [(1, 0.2), (30, 0.4)]},
                    sliders={"BrowUp": (-1.0, 2.0)})
    obj.shape_key_add(name="NotAnimated")
    s = enable()
    names = [s.model.channel_name(c) for c in range(s.model.channel_count())]
    assert names == ["JawOpen", "BrowUp", "NotAnimated"]
    brow = s.channels[s.by_name["BrowUp"]]
    assert (brow.vmin, brow.vmax) == (-1.0, 2.0)
    assert s.channels[s.by_name["NotAnimated"]].good is None


def test_cps_equal_keys(enable):
    pts = [(1, 0.0), (10, 0.6), (20, 0.1), (33, 0.25)]
    obj = make_face({"JawOpen": pts})
    s = enable()
    ch = s.channels[s.by_name["JawOpen"]]
    ids, ts, vs = s.model.channel_get_cps(ch.cid)
    assert ids == list(ch.good.ids)
    assert [(keydiff.f32(t), keydiff.f32(v)) for t, v in zip(ts, vs)] == keys(obj, "JawOpen")
    assert len(ids) == 4 and len(set(ids)) == 4


def test_reaches_curves_through_compat(enable):
    obj = make_face({"A": [(1, 0.1)]})
    key = obj.data.shape_keys
    assert compat.find_fcurve(key, 'key_blocks["A"].value') == fcurve(obj, "A")
    assert compat.key_fcurves(key) == [fcurve(obj, "A")]
    # object-level animation is not where shape keys live
    assert obj.animation_data is None


def test_frame_rate_is_passed_to_model(enable):
    bpy.context.scene.render.fps = 24
    make_face({"A": [(1, 0.1), (30, 0.2)]})
    s = enable()
    # 0.25 s at 24 fps is 6 frames: a gap of 5 frames violates "t1 - t0 >= 0.25s"
    s.model.requirements_load_string(
        'set = "t"\nsource = "physical"\n[[requirement]]\nname = "gap"\nscope = "general"\n'
        'constraint = "t1 - t0 >= 0.25s"\n', "fps.toml")
    assert not s.model.check().get("violations")
    s2 = s.model
    s2.channel_set_cps(0, [1.0, 6.0], [0.1, 0.2])
    v = s2.check().get("violations")
    assert v and v[0]["requirement"] == "gap"


def test_unsorted_keys_are_sorted_on_read(enable):
    obj = make_face({"A": [(1, 0.1), (10, 0.2), (20, 0.3)]})
    k = fcurve(obj, "A").keyframe_points
    k[0].co = (15, 0.1)  # now out of order until FCurve.update()
    s = enable()
    assert s.model.channel_get_cps(0)[1] == [10.0, 15.0, 20.0]
