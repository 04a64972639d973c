"""Finding the changed curve of an update without reading every key: the session keeps each
curve's keys with the bytes of its key array (curves.KeyMemo), and reads through RNA only the
curves whose memory changed."""
import bpy
import pytest

from conftest import (REQ_JAW_STEP, deselect_all, fcurve, keys, load_requirements, make_face, move_key,
                      select, update)
from mien import curves, sessions


def face():
    long = [(f, 0.1) for f in range(1, 401, 2)]
    return make_face({"JawOpen": list(long), "Smile": list(long), "BrowUp": list(long)})


def grab_and_move(obj, name, index, t, v):
    """What a drag's first mouse move does: one key selected alone, moved, the update."""
    deselect_all(obj)
    select(obj, name, {index})
    move_key(obj, name, index, t, v)
    update()


def count_reads(monkeypatch):
    reads = []
    orig = curves.read_co
    monkeypatch.setattr(curves, "read_co", lambda fc: (reads.append(fc.data_path), orig(fc))[1])
    return reads


@pytest.mark.parametrize("c_compare", [True, False], ids=["memcmp", "copied"])
def test_key_array_bytes_follow_every_key(enable, monkeypatch, c_compare):
    if not c_compare:
        monkeypatch.setattr(curves, "_memcmp", None)  # where ctypes finds no C library
    obj = face()
    fc = fcurve(obj, "Smile")
    raw = curves.key_array_bytes(fc)
    assert raw is not None and len(raw) % len(fc.keyframe_points) == 0
    assert curves.key_array_bytes(fc) == raw and curves.key_array_holds(fc, raw)
    fc.keyframe_points[-1].co = (399, 0.2)  # the last key alone
    assert curves.key_array_bytes(fc) != raw and not curves.key_array_holds(fc, raw)
    fc.keyframe_points[-1].co = (399, 0.1)
    assert curves.key_array_holds(fc, raw)
    fc.keyframe_points[100].select_control_point = not fc.keyframe_points[100].select_control_point
    assert not curves.key_array_holds(fc, raw)
    assert not curves.key_array_holds(fc, raw[:-1])  # another length: another array


def test_memo_gives_what_rna_reads(enable):
    obj = face()
    memo = curves.KeyMemo()
    fc = fcurve(obj, "BrowUp")
    first = memo.read_co(fc)
    assert first.tobytes() == curves.read_co(fc).tobytes()
    first[1] = 0.7  # a caller changing its copy does not change the memo
    assert memo.read_co(fc).tobytes() == curves.read_co(fc).tobytes()
    fc.keyframe_points[3].co = (7, 0.45)
    got = memo.read_co(fc)
    assert got[7] == pytest.approx(0.45) and got.tobytes() == curves.read_co(fc).tobytes()
    fc.keyframe_points.insert(2, 0.3, options={'FAST'})  # one more key: another array
    assert memo.read_co(fc).tobytes() == curves.read_co(fc).tobytes()


def test_first_move_reads_only_the_moved_curve(enable, monkeypatch):
    obj = face()
    s = enable()
    load_requirements(s, REQ_JAW_STEP)
    sessions.flush()
    deselect_all(obj)
    select(obj, "Smile", {50})
    update()  # the selection changed one curve's memory: that curve is read
    reads = count_reads(monkeypatch)
    move_key(obj, "Smile", 50, 101, 0.3)
    update()
    assert s.pending is not None
    assert reads == [fcurve(obj, "Smile").data_path]
    assert keys(obj, "Smile")[50] == (101.0, pytest.approx(0.3))
    monkeypatch.undo()
    sessions.flush()
    assert s.pending is None
    assert s.model.cp_get(s.channels[s.by_name["Smile"]].good.ids[50])[1] == pytest.approx(0.3, abs=1e-4)


def test_a_script_edit_after_a_drag_is_found(enable):
    """The memo is of memory, not of what Mien wrote: keys written by the session's repair and
    a script's later change of another curve are both seen."""
    obj = face()
    s = enable()
    load_requirements(s, REQ_JAW_STEP)
    grab_and_move(obj, "JawOpen", 10, 21, 0.9)
    sessions.flush()
    fcurve(obj, "BrowUp").keyframe_points[20].co = (41, 0.6)
    update()
    sessions.flush()
    assert s.model.cp_get(s.channels[s.by_name["BrowUp"]].good.ids[20])[1] == pytest.approx(0.6, abs=1e-4)
    assert keys(obj, "BrowUp")[20] == (41.0, pytest.approx(0.6))
