"""Copy, paste, scaling and repetition of selected keys (paper 3.6) in real Blender: a blink and a
smile copied from the demo head to a Live Link Face take (other names, other ranges) and back,
across two .blend files; undo and redo restore exactly; the clipboard file is checked."""
import json
import os
import shutil
import sys
import tempfile

import bpy
import pytest

from conftest import deselect_all, fcurve, keys, session
from mien import engine, selection, selection_ops, sessions, ui

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
TAKE = os.path.join(os.path.dirname(ROOT), "shared", "data", "livelinkface", "facial_30fps.blend")
BLINK = ("eyeBlinkLeft", "eyeBlinkRight")
SMILE = ("mouthSmileLeft", "mouthSmileRight")
TAKE_NAME = {"eyeBlinkLeft": "EyeBlinkLeft", "eyeBlinkRight": "EyeBlinkRight",
             "mouthSmileLeft": "MouthSmileLeft", "mouthSmileRight": "MouthSmileRight"}


@pytest.fixture
def clipboard(monkeypatch):
    """A clipboard folder of the test's own (the preference's temporary directory)."""
    folder = tempfile.mkdtemp(prefix="mien-clip-")
    bpy.context.preferences.filepaths.temporary_directory = folder
    yield selection.clipboard_path(folder)
    bpy.context.preferences.filepaths.temporary_directory = ""
    shutil.rmtree(folder, ignore_errors=True)


def _enable(obj):
    bpy.context.view_layer.objects.active = obj
    props = bpy.context.scene.mien
    props.enabled = True
    props.expressions_path = os.path.join(ROOT, "expressions")
    assert bpy.ops.mien.load_expressions() == {'FINISHED'}
    return session()


def _head():
    sys.path.insert(0, os.path.join(ROOT, "examples", "demo"))
    import mien_head
    bpy.context.scene.render.fps = 30
    return mien_head.build_head()


def _insert(name, frame):
    bpy.context.scene.mien.expression = name
    bpy.context.scene.frame_set(frame)
    assert bpy.ops.mien.insert_expression() == {'FINISHED'}


def _select_only(obj, frames_by_channel):
    for ch, (lo, hi) in frames_by_channel.items():
        kp = fcurve(obj, ch).keyframe_points
        kp.foreach_set("select_control_point", [lo - 1e-3 <= k.co[0] <= hi + 1e-3 for k in kp])


def _span(obj, ch, lo, hi):
    return [(t, v) for t, v in keys(obj, ch) if lo - 1e-3 <= t <= hi + 1e-3]


def test_blink_and_smile_from_the_head_to_a_take_and_back(clipboard, tmp_path):
    head = _head()
    s = _enable(head)
    _insert("blink", 20)
    _insert("smile", 40)
    assert len(s.model.actions()["actions"]) == 2
    original = {ch: keys(head, ch) for ch in BLINK + SMILE}
    head_max = {ch: head.data.shape_keys.key_blocks[ch].slider_max for ch in BLINK + SMILE}
    _select_only(head, {ch: (20, 70) for ch in BLINK + SMILE})
    assert bpy.ops.mien.copy_keys() == {'FINISHED'}
    with open(clipboard) as f:
        clip = json.load(f)
    assert [c["name"] for c in clip["channels"]] == list(BLINK + SMILE)
    assert len(clip["actions"]) == 2 and "MienHead" in clip["source"]
    head_file = str(tmp_path / "head.blend")
    bpy.ops.wm.save_as_mainfile(filepath=head_file)

    # Another file: the real take, PascalCase names, the lids' sliders to 2 (twice the range).
    take_file = str(tmp_path / "take.blend")
    shutil.copy(TAKE, take_file)
    bpy.ops.wm.open_mainfile(filepath=take_file)
    sessions.drop_sessions()
    face = bpy.data.objects["LLF_Face"]
    for name in ("EyeBlinkLeft", "EyeBlinkRight"):
        face.data.shape_keys.key_blocks[name].slider_max = 2.0
    t = _enable(face)
    before = {TAKE_NAME[ch]: len(keys(face, TAKE_NAME[ch])) for ch in BLINK + SMILE}
    bpy.context.scene.frame_set(300)
    assert bpy.ops.mien.paste_keys() == {'FINISHED'}
    acts = t.model.actions()["actions"]
    assert sorted(a["expression"] for a in acts) == ["blink", "smile"]
    blocks = face.data.shape_keys.key_blocks
    for ch in BLINK + SMILE:
        src = original[ch]
        scale = blocks[TAKE_NAME[ch]].slider_max / head_max[ch]
        # the pasted keys replace the take's keys in their span, values rescaled bilinearly
        got = _span(face, TAKE_NAME[ch], 300 + src[0][0] - 20, 300 + src[-1][0] - 20)
        assert [k for k, _ in got] == [300 + k - 20 for k, _ in src], ch
        assert [v for _, v in got] == pytest.approx([scale * v for _, v in src], abs=2e-4), ch
        assert len(keys(face, TAKE_NAME[ch])) > before[TAKE_NAME[ch]] - 40  # the rest is kept
    assert [v for v in t.model.check()["violations"] if v["kind"] == "constraint"] == []
    deselect_all(face)
    _select_only(face, {TAKE_NAME[ch]: (300 + original[ch][0][0] - 20, 300 + original[ch][-1][0] - 20)
                        for ch in BLINK + SMILE})
    assert bpy.ops.mien.copy_keys() == {'FINISHED'}
    take_saved = str(tmp_path / "take-pasted.blend")
    bpy.ops.wm.save_as_mainfile(filepath=take_saved)

    # Back into the head's file, at frame 100: the same shapes, the actions again at intensity 1.
    bpy.ops.wm.open_mainfile(filepath=head_file)
    sessions.drop_sessions()
    head = bpy.data.objects["MienHead"]
    s = _enable(head)
    bpy.context.scene.frame_set(100)
    assert bpy.ops.mien.paste_keys() == {'FINISHED'}
    for ch in BLINK + SMILE:
        back = _span(head, ch, 100, 160)
        src = original[ch]
        assert [k for k, _ in back] == [100 + k - 20 for k, _ in src], ch
        assert [v for _, v in back] == pytest.approx([v for _, v in src], abs=1e-4), ch
    acts = s.model.actions()["actions"]
    assert sorted(a["expression"] for a in acts) == ["blink", "blink", "smile", "smile"]
    assert all(a["intensity"] == pytest.approx(1.0) for a in acts)


def _state(obj, channels):
    return {ch: keys(obj, ch) for ch in channels}


def _copied_blink():
    """The demo head with a blink at frame 20, its keys copied; returns the head."""
    head = _head()
    _enable(head)
    _insert("blink", 20)
    _select_only(head, {ch: (20, 40) for ch in BLINK})
    assert bpy.ops.mien.copy_keys() == {'FINISHED'}
    return head


def test_paste_undo_and_redo_are_exact(clipboard):
    head = _copied_blink()
    bpy.ops.ed.undo_push(message="copied")
    before = _state(head, BLINK)
    bpy.context.scene.frame_set(80)
    assert bpy.ops.mien.paste_keys() == {'FINISHED'}
    bpy.ops.ed.undo_push(message="Paste Keys")  # what Blender does after an operator with UNDO
    after = _state(head, BLINK)
    assert after != before
    bpy.ops.ed.undo()
    sessions.drop_sessions()
    head = bpy.data.objects["MienHead"]
    assert _state(head, BLINK) == before
    assert len(session().model.actions()["actions"]) == 1
    bpy.ops.ed.redo()
    sessions.drop_sessions()
    head = bpy.data.objects["MienHead"]
    assert _state(head, BLINK) == after
    assert len(session().model.actions()["actions"]) == 2


def test_scale_stops_inside_the_smiles_limits_and_repeat_spaces_blinks(clipboard):
    head = _head()
    s = _enable(head)
    _insert("smile", 10)
    _select_only(head, {ch: (10, 40) for ch in SMILE})
    first = keys(head, "mouthSmileRight")
    assert bpy.ops.mien.scale_keys(time_factor=3.0, time_pivot='FIRST') == {'FINISHED'}
    scaled = keys(head, "mouthSmileRight")
    span = scaled[-1][0] - scaled[0][0]
    assert first[-1][0] - first[0][0] < span < 3 * (first[-1][0] - first[0][0])
    assert [v for v in s.model.check()["violations"] if v["kind"] == "constraint"] == []
    # refused without stopping: nothing changes
    with pytest.raises(RuntimeError, match="Cannot scale: .*smile #1"):
        bpy.ops.mien.scale_keys(time_factor=3.0, stop_at_boundary=False)
    assert keys(head, "mouthSmileRight") == scaled
    # blinks every 2-6 s over 20 s, their spacing posed as local requirements
    bpy.context.scene.mien.expression = "blink"
    assert bpy.ops.mien.repeat_expression(frame_start=100, frame_end=700) == {'FINISHED'}
    reqs = [r["name"] for r in s.model.requirements()["requirements"]]
    spacing = [n for n in reqs if n.startswith("blink spacing")]
    blinks = [a for a in s.model.actions()["actions"] if a["expression"] == "blink"]
    assert len(spacing) == len(blinks) - 1 >= 3
    starts = sorted(a["start"] for a in blinks)
    assert all(60 <= b - a <= 180 for a, b in zip(starts, starts[1:]))


def test_clipboard_errors_and_shortcuts(clipboard):
    head = _head()
    _enable(head)
    assert not os.path.exists(clipboard)
    with pytest.raises(selection.ClipboardError, match="nothing copied yet"):
        selection.read_clip(clipboard)
    with pytest.raises(RuntimeError, match="nothing copied yet"):
        bpy.ops.mien.paste_keys()
    with open(clipboard, "w") as f:
        f.write('{"mien_clip": 1,\n "fps": }')
    with pytest.raises(selection.ClipboardError, match=r"mien-clipboard.json:2: not JSON"):
        selection.read_clip(clipboard)
    with pytest.raises(RuntimeError, match="Select the keys to copy first"):
        bpy.ops.mien.copy_keys()
    # the menu holds the operators; the preference decides whether Ctrl+C is Mien's
    src = __import__("inspect").getsource(selection_ops.MIEN_MT_selection.draw)
    for c in selection_ops.classes:
        if c.__name__.startswith("MIEN_OT_"):
            assert '"%s"' % c.bl_idname in src
            assert c.__doc__ and not c.__doc__.endswith(".")
    assert '"MIEN_MT_selection"' in __import__("inspect").getsource(ui.MIEN_MT_main.draw)
    for space, suffix in (("GRAPH_EDITOR", "graph"), ("DOPESHEET_EDITOR", "dopesheet")):
        panel = getattr(bpy.types, "MIEN_PT_selection_" + suffix)
        assert panel.bl_space_type == space and panel.bl_parent_id == "MIEN_PT_main_" + suffix
    assert selection.modal_factor(0, 400, 0.5, 3.0) == (3.0, True)
    assert selection.modal_factor(0, 200, 0.5, 3.0) == (2.0, False)
    assert engine.available()


def test_paste_into_channels_without_curves(clipboard):
    """Shape keys that were never animated get their F-curves from the paste."""
    head = _copied_blink()
    blink = {ch: keys(head, ch) for ch in BLINK}
    mesh = bpy.data.meshes.new("Bare")
    mesh.from_pydata([(0, 0, 0), (1, 0, 0), (0, 1, 0)], [], [(0, 1, 2)])
    bare = bpy.data.objects.new("Bare", mesh)
    bpy.context.scene.collection.objects.link(bare)
    bare.shape_key_add(name="Basis")
    for name in ("eyeBlink_L", "eyeBlink_R"):
        bare.shape_key_add(name=name, from_mix=False)
    _enable(bare)
    assert fcurve(bare, "eyeBlink_L") is None
    bpy.context.scene.frame_set(50)
    assert bpy.ops.mien.paste_keys() == {'FINISHED'}
    for ch, name in zip(BLINK, ("eyeBlink_L", "eyeBlink_R")):
        assert [k for k, _ in keys(bare, name)] == [50 + k - 20 for k, _ in blink[ch]]
        assert [v for _, v in keys(bare, name)] == pytest.approx([v for _, v in blink[ch]], abs=1e-4)
    assert len(session().model.actions()["actions"]) == 1
