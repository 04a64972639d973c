"""Channel profiles for copy and paste in real Blender: a requirement file's [profile.<channel>]
and the Selection panel's override (saved with the object) decide where pasted values land."""
import bpy
import pytest

from conftest import deselect_all, keys
from mien import sessions
from test_selection import (BLINK, _copied_blink, _enable, _select_only, _span,  # noqa: F401
                            clipboard)


def _paste_at(frame):
    bpy.context.scene.frame_set(frame)
    assert bpy.ops.mien.paste_keys() == {'FINISHED'}


def _pasted(obj, ch, blink, frame):
    return _span(obj, ch, frame, frame + blink[ch][-1][0] - blink[ch][0][0])


def test_a_paste_lands_where_a_requirement_files_profile_says(clipboard, tmp_path):
    head = _copied_blink()
    blink = {ch: keys(head, ch) for ch in BLINK}
    assert head.data.shape_keys.key_blocks["eyeBlinkLeft"].slider_max == 1.0
    bad = tmp_path / "bad.toml"
    bad.write_text("[profile.eyeBlinkLeft]\nmin = 0.5\nmax = 0.2\n")
    with pytest.raises(RuntimeError,
                       match=r"bad\.toml:1:10: profile 'eyeBlinkLeft' needs min <= neutral"):
        bpy.ops.mien.load_requirements(filepath=str(bad))
    good = tmp_path / "profiles.toml"
    good.write_text("[profile.eyeBlinkLeft]\nneutral = 0.1\nmax = 0.6\n")
    assert bpy.ops.mien.load_requirements(filepath=str(good)) == {'FINISHED'}
    _paste_at(100)
    # The clip's 0..1 (rest 0) onto 0.1..0.6 above the rest: v -> 0.1 + 0.5 v.
    got = _pasted(head, "eyeBlinkLeft", blink, 100)
    assert [t for t, _ in got] == [100 + t - 20 for t, _ in blink["eyeBlinkLeft"]]
    want = [0.1 + 0.5 * v for _, v in blink["eyeBlinkLeft"]]
    assert [v for _, v in got] == pytest.approx(want, abs=1e-4)
    other = _pasted(head, "eyeBlinkRight", blink, 100)
    assert [v for _, v in other] == pytest.approx([v for _, v in blink["eyeBlinkRight"]], abs=1e-4)


def test_an_override_starts_from_the_profile_a_loaded_file_gives(clipboard, tmp_path):
    head = _copied_blink()
    good = tmp_path / "profiles.toml"
    good.write_text("[profile.eyeBlinkLeft]\nneutral = 0.1\nmax = 0.6\n")
    assert bpy.ops.mien.load_requirements(filepath=str(good)) == {'FINISHED'}
    assert bpy.ops.mien.profile_add(channel="eyeBlinkLeft") == {'FINISHED'}
    assert bpy.ops.mien.profile_add(channel="eyeBlinkRight") == {'FINISHED'}
    p = head.mien_profiles["eyeBlinkLeft"]
    assert (p.minimum, p.neutral, p.maximum) == pytest.approx((0.0, 0.1, 0.6))
    q = head.mien_profiles["eyeBlinkRight"]
    assert (q.minimum, q.neutral, q.maximum) == (0.0, 0.0, 1.0)  # no table: the slider range and rest


def test_the_panels_override_is_saved_with_the_object_and_used_both_ways(clipboard, tmp_path):
    head = _copied_blink()
    blink = {ch: keys(head, ch) for ch in BLINK}
    assert bpy.ops.mien.profile_add(channel="eyeBlinkRight") == {'FINISHED'}
    p = head.mien_profiles["eyeBlinkRight"]
    assert (p.minimum, p.neutral, p.maximum) == (0.0, 0.0, 1.0)  # the slider range and rest
    p.maximum = 0.5
    saved = str(tmp_path / "head.blend")
    bpy.ops.wm.save_as_mainfile(filepath=saved)
    bpy.ops.wm.open_mainfile(filepath=saved)
    sessions.drop_sessions()
    head = bpy.data.objects["MienHead"]
    assert head.mien_profiles["eyeBlinkRight"].maximum == 0.5
    _enable(head)
    _paste_at(100)
    got = _pasted(head, "eyeBlinkRight", blink, 100)
    half = [0.5 * v for _, v in blink["eyeBlinkRight"]]
    assert [v for _, v in got] == pytest.approx(half, abs=1e-4)
    same = _pasted(head, "eyeBlinkLeft", blink, 100)
    assert [v for _, v in same] == pytest.approx([v for _, v in blink["eyeBlinkLeft"]], abs=1e-4)
    # Copied from the overridden channel, 0.5 is its maximum: without the override it maps to 1.
    deselect_all(head)
    _select_only(head, {ch: (100, 130) for ch in BLINK})
    assert bpy.ops.mien.copy_keys() == {'FINISHED'}
    head.mien_profiles_index = 0
    assert bpy.ops.mien.profile_remove() == {'FINISHED'}
    assert len(head.mien_profiles) == 0
    _paste_at(200)
    back = _pasted(head, "eyeBlinkRight", blink, 200)
    assert [v for _, v in back] == pytest.approx([v for _, v in blink["eyeBlinkRight"]], abs=2e-4)
    # A bad override is reported by the paste and changes nothing.
    assert bpy.ops.mien.profile_add(channel="eyeBlinkLeft") == {'FINISHED'}
    head.mien_profiles["eyeBlinkLeft"].neutral = 2.0
    before = keys(head, "eyeBlinkLeft")
    bpy.context.scene.frame_set(300)
    with pytest.raises(RuntimeError, match="eyeBlinkLeft.*min <= neutral <= max"):
        bpy.ops.mien.paste_keys()
    assert keys(head, "eyeBlinkLeft") == before
