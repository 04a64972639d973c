"""Repeat Expression over a real Live Link Face take, keyed on every frame: each blink replaces
the take's eye keys within its span, the take's keys elsewhere stay, every requirement holds,
and one undo gives the take back exactly."""
import shutil

import bpy
import pytest

from conftest import keys
from mien import sessions
from test_selection import TAKE, _enable, clipboard  # noqa: F401 (fixture)

EYES = ("EyeBlinkLeft", "EyeBlinkRight")


def _eyes(face):
    return {ch: keys(face, ch) for ch in EYES}


def test_blinks_repeated_over_a_take_replace_its_keys_and_undo_exactly(clipboard, tmp_path):
    take = str(tmp_path / "take.blend")
    shutil.copy(TAKE, take)
    bpy.ops.wm.open_mainfile(filepath=take)
    sessions.drop_sessions()
    face = bpy.data.objects["LLF_Face"]
    t = _enable(face)
    before = _eyes(face)
    assert all(len(k) > 1000 for k in before.values())  # a key on every frame
    bpy.ops.ed.undo_push(message="opened")
    bpy.ops.ed.undo_push(message="before")  # background Blender keeps steps from the second
    bpy.context.scene.mien.expression = "blink"
    with pytest.raises(RuntimeError, match="already has a key"):
        bpy.ops.mien.repeat_expression(frame_start=100, frame_end=700, replace_keys=False)
    assert _eyes(face) == before
    assert bpy.ops.mien.repeat_expression(frame_start=100, frame_end=700) == {'FINISHED'}
    bpy.ops.ed.undo_push(message="Repeat Expression")
    blinks = [a for a in t.model.actions()["actions"] if a["expression"] == "blink"]
    assert len(blinks) >= 3
    after = _eyes(face)
    spans = []
    own = {t.model.cp_get(cp)[0] for a in blinks for cp in a["cps"]}
    for a in blinks:
        frames = sorted(t.model.cp_get(cp)[0] for cp in a["cps"])
        spans.append((frames[0], frames[-1]))
    for ch in EYES:
        old = dict(before[ch])
        for frame, value in after[ch]:
            inside = [s for s in spans if s[0] < frame < s[1]]
            if inside:  # only the blink's own keys are left inside it
                assert frame in own, (ch, frame)
            elif all(frame < lo - 30 or frame > hi + 30 for lo, hi in spans):
                assert old.get(frame) == value, (ch, frame)  # far from every blink: the take's
        assert len(after[ch]) < len(before[ch])
    assert [v for v in t.model.check()["violations"] if v["kind"] == "constraint"] == []
    bpy.ops.ed.undo()
    sessions.drop_sessions()
    face = bpy.data.objects["LLF_Face"]
    assert _eyes(face) == before
    s = _enable(face)
    assert [a for a in s.model.actions()["actions"] if a["expression"] == "blink"] == []
