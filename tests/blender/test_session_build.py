"""Building a session: every channel loaded in one engine call, the channels the engine refuses
loaded one by one (sorted first where Blender holds them unsorted), the state restored without
reading back the channels it did not change, the engine's part on a thread of its own beside the
reading of the handles, and the work left for Blender's first idle moment."""
import threading

import bpy
import pytest

from conftest import FACE_SET, JAW_STEP, REQ_KEY_GAP, deselect_all, fcurve, keys, load_requirements, make_face, move_key, select, update
from mien import curves, engine, handlers, persistence, sessions

SMILES_PAIRED = FACE_SET + '''[[requirement]]
name = "smile symmetry"
scope = "coupled"
channels = ["SmileLeft", "SmileRight"]
align = true
constraint = "v0 - v1 in [-0.3, 0.3]"
'''


def face():
    smile = [(1, 0.1), (10, 0.4), (20, 0.1)]
    return make_face({"JawOpen": [(f, 0.2) for f in range(1, 61, 3)], "SmileLeft": list(smile),
                      "SmileRight": list(smile)})


def model_keys(s, name):
    _ids, ts, vs = s.model.channel_get_cps(s.channels[s.by_name[name]].cid)
    return list(zip(ts, vs))


def finish_builds():
    """What Blender's timer runs at its idle moments, until it says nothing is left."""
    while sessions._finish_builds() is not None:
        pass


def test_every_channel_is_loaded_in_one_call(enable, monkeypatch):
    obj = face()
    calls = []
    orig = engine.Model.channels_set_keys
    monkeypatch.setattr(engine.Model, "channels_set_keys",
                        lambda self, channels, co: (calls.append(list(channels)), orig(self, channels, co))[1])
    s = enable()
    assert len(calls) == 1 and len(calls[0]) == 3
    for name in ("JawOpen", "SmileLeft", "SmileRight"):
        ch = s.channels[s.by_name[name]]
        assert [(t, pytest.approx(v)) for t, v in keys(obj, name)] == model_keys(s, name)
        assert list(ch.good.ids) == s.model.channel_get_cps(ch.cid)[0]
        assert all(s.cp_channel[cp] == s.by_name[name] for cp in ch.good.ids)
    assert s.build_error == ""


def test_a_channel_the_engine_refuses_is_named_and_the_others_load(enable):
    obj = face()
    kp = fcurve(obj, "SmileRight").keyframe_points
    kp[2].co = (2e6, 0.1)  # beyond the engine's time domain (a million frames either side of 0)
    s = enable()
    right = s.channels[s.by_name["SmileRight"]]
    assert "SmileRight" in s.build_error and "outside the time domain" in right.error
    assert right.good is None
    assert len(model_keys(s, "JawOpen")) == 20 and len(model_keys(s, "SmileLeft")) == 3


def test_unsorted_keys_are_sorted_and_the_take_still_loads_whole(enable):
    obj = face()
    fcurve(obj, "JawOpen").keyframe_points[0].co = (5.5, 0.2)  # out of order until update()
    s = enable()
    assert s.build_error == ""
    times = [t for t, _v in keys(obj, "JawOpen")]
    assert times == sorted(times) and 5.5 in times
    assert [t for t, _v in model_keys(s, "JawOpen")] == times
    assert len(model_keys(s, "SmileLeft")) == 3


def test_a_restored_state_inserts_the_partner_keys_it_pairs(enable):
    obj = face()
    s = enable()
    load_requirements(s, SMILES_PAIRED)
    sessions.flush()
    bpy.context.scene.mien.enabled = False
    kp = fcurve(obj, "SmileRight").keyframe_points
    kp.remove(kp[1])  # while enforcement is off: the pair loses its partner at frame 10
    sessions.drop_sessions()  # what opening the file does
    s = enable()
    assert [t for t, _v in keys(obj, "SmileRight")] == [1.0, 10.0, 20.0]
    assert [t for t, _v in model_keys(s, "SmileRight")] == [1.0, 10.0, 20.0]
    right = s.channels[s.by_name["SmileRight"]]
    assert list(right.good.ids) == s.model.channel_get_cps(right.cid)[0]
    assert [t for t, _v in keys(obj, "JawOpen")] == [float(f) for f in range(1, 61, 3)]


def test_the_build_leaves_the_key_memo_to_the_first_idle_moment(enable, monkeypatch):
    obj = face()
    s = enable()
    assert s.unfinished and bpy.app.timers.is_registered(sessions._finish_builds)
    bpy.app.timers.unregister(sessions._finish_builds)
    finish_builds()
    assert not s.unfinished
    deselect_all(obj)
    select(obj, "SmileLeft", {1})
    update()  # the selection changed that curve's memory
    reads = []
    orig = curves.read_co
    monkeypatch.setattr(curves, "read_co", lambda fc: (reads.append(fc.data_path), orig(fc))[1])
    move_key(obj, "SmileLeft", 1, 10, 0.35)
    update()
    assert reads == [fcurve(obj, "SmileLeft").data_path]  # the others compared in memory only
    monkeypatch.undo()
    sessions.flush()
    assert model_keys(s, "SmileLeft")[1] == (10.0, pytest.approx(0.35, abs=1e-4))


def test_the_idle_work_is_done_a_slice_at_a_time(enable, monkeypatch):
    """With no time to spare, each idle moment notes one curve; the engine's buffers come in a
    moment of their own."""
    obj = face()
    s = enable()
    bpy.app.timers.unregister(sessions._finish_builds)
    noted, warmed = [], []
    orig_note, orig_begin = curves.KeyMemo.note, engine.Model.drag_begin
    monkeypatch.setattr(curves.KeyMemo, "note", lambda memo, fc, co: (noted.append(fc.data_path), orig_note(memo, fc, co))[1])
    monkeypatch.setattr(engine.Model, "drag_begin", lambda m, *a: (warmed.append(1), orig_begin(m, *a))[1])
    steps = []
    while s.finish_build(budget=0.0):
        steps.append((len(noted), len(warmed)))
    assert steps == [(1, 0), (2, 0), (3, 0)] and len(warmed) == 1 and not s.unfinished
    assert sorted(noted) == sorted(fcurve(obj, n).data_path for n in ("JawOpen", "SmileLeft", "SmileRight"))
    assert not s.finish_build(budget=0.0) and len(warmed) == 1  # nothing left


def test_an_edit_before_the_idle_moment_is_enforced_and_the_memo_then_holds_it(enable):
    obj = face()
    s = enable()
    fcurve(obj, "JawOpen").keyframe_points[4].co = (13.0, 0.6)  # a script, before any idle moment
    update()
    sessions.flush()
    assert model_keys(s, "JawOpen")[4] == (13.0, pytest.approx(0.6, abs=1e-4))
    bpy.app.timers.unregister(sessions._finish_builds)
    finish_builds()
    fc = fcurve(obj, "JawOpen")
    assert s.key_memo.read_co(fc).tobytes() == curves.read_co(fc).tobytes()


def test_a_refused_insert_after_the_build_leaves_the_selection_as_blender_shows_it(enable):
    """The build does not read the selection: writing its state back leaves each key's
    selection as it is."""
    obj = make_face({"JawOpen": [(1, 0.0), (10, 0.2), (20, 0.0), (60, 0.0)]})
    s = enable()
    load_requirements(s, REQ_KEY_GAP)
    bpy.context.scene.mien.block_keep_timing = True  # no key may move to make room
    before = keys(obj, "JawOpen")
    deselect_all(obj)
    select(obj, "JawOpen", {2})
    kb = obj.data.shape_keys.key_blocks["JawOpen"]
    kb.value = 0.4
    kb.keyframe_insert("value", frame=12)  # 2 frames after a key: the gap breaks
    update()
    assert keys(obj, "JawOpen") == before
    assert [k.select_control_point for k in fcurve(obj, "JawOpen").keyframe_points] == [False, False, True, False]


def test_the_shown_state_shares_the_good_keys_until_a_drag_writes_its_own(enable):
    """A channel loaded whole holds its ids as a range, and its shown state shares the good
    state's key arrays: a drag writing repaired keys into the shown state copies them first,
    so the good state stays the committed keys until the commit."""
    obj = make_face({"JawOpen": [(1, 0.0), (10, 0.2), (20, 0.0), (60, 0.0)]})
    s = enable()
    ch = s.channels[s.by_name["JawOpen"]]
    assert isinstance(ch.good.ids, range) and ch.shown.co is ch.good.co
    load_requirements(s, FACE_SET + JAW_STEP)
    sessions.flush()
    committed = keys(obj, "JawOpen")
    deselect_all(obj)
    select(obj, "JawOpen", {1})
    move_key(obj, "JawOpen", 1, 10, 0.5)  # the neighbours at 0 must follow to 0.2
    update()
    shown = keys(obj, "JawOpen")
    assert shown[0][1] == pytest.approx(0.2, abs=1e-4) and shown[2][1] == pytest.approx(0.2, abs=1e-4)
    good = ch.good.co
    assert [(good[2 * j], good[2 * j + 1]) for j in range(4)] == committed
    assert [(ch.shown.co[2 * j], ch.shown.co[2 * j + 1]) for j in range(4)] == shown
    sessions.flush()
    good = ch.good.co
    assert [(good[2 * j], good[2 * j + 1]) for j in range(4)] == keys(obj, "JawOpen")


def test_the_engine_loads_the_keys_while_the_handles_are_read(enable, monkeypatch):
    """The engine's part of the build runs beside the reading of the handles."""
    face()
    handles_read = threading.Event()
    seen = []
    orig_load, orig_read = engine.Model.channels_set_keys, curves.read_handles

    def load(self, channels, co):
        seen.append((threading.get_ident(), handles_read.wait(10.0)))
        return orig_load(self, channels, co)

    def read(fc):
        handles_read.set()
        return orig_read(fc)

    monkeypatch.setattr(engine.Model, "channels_set_keys", load)
    monkeypatch.setattr(curves, "read_handles", read)
    s = enable()
    assert len(seen) == 1 and seen[0][0] != threading.get_ident() and seen[0][1]
    assert s.build_error == "" and len(model_keys(s, "JawOpen")) == 20


def test_a_saved_state_that_cannot_be_restored_is_named_and_the_keys_load(enable):
    obj = face()
    obj.data.shape_keys[persistence.STATE_PROPERTY] = '{"version": 1, "texts": [{"origin": "x", "text": "[["}]}'
    s = enable()
    assert s.build_error.startswith("saved Mien state could not be restored: ")
    assert len(model_keys(s, "JawOpen")) == 20 and len(model_keys(s, "SmileLeft")) == 3


def test_freed_models_blocks_are_kept_for_a_file_that_enforces_and_released_otherwise(enable, tmp_path):
    def long_face():
        make_face({"JawOpen": [(f, 0.2 + 0.1 * (f % 4 == 1)) for f in range(1, 12001, 2)]})
    long_face()
    enable()  # 6000 keys: the model's arrays have blocks large enough for the library to keep
    path = str(tmp_path / "enforced.blend")
    bpy.ops.wm.save_as_mainfile(filepath=path)
    bpy.ops.wm.open_mainfile(filepath=path)  # the session is dropped; this file enforces
    assert bpy.context.scene.mien.enabled and sessions.all_sessions() == []
    kept = engine.kept_memory()
    assert kept > 0, "the dropped model's blocks are kept for the session this file will build"
    s = enable()
    assert engine.kept_memory() < kept, "the new session's model is built in the kept blocks"
    assert len(s.channels[s.by_name["JawOpen"]].good.ids) == 6000
    bpy.ops.wm.read_homefile(use_empty=True)  # a file with nothing enforced
    assert engine.kept_memory() == 0
    long_face()
    enable()
    handlers.unregister()  # the add-on switched off
    try:
        assert sessions.all_sessions() == [] and engine.kept_memory() == 0
    finally:
        handlers.register()
