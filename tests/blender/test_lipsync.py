"""Lip-sync on the demo head: a 10-second line loaded from a Rhubarb JSON track (with its
sound), the visemes inserted beside a blink that was there; every requirement holds, every peak
is inside its cue, no mouth-shape change comes sooner than the minimum hold; mien-check passes
the saved .blend and names the cues a hand-broken copy misses; removing the track removes its
keys and requirements as one."""
import json
import os
import random
import struct
import subprocess
import sys
import wave

import bpy
import pytest

from conftest import fcurve, violations
from mien import compat, engine, lipsync, sessions

ROOT = os.environ.get("MIEN_SOURCE_DIR") or os.path.dirname(os.path.dirname(os.path.dirname(
    os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(ROOT, "examples", "demo"))
import mien_head  # noqa: E402

FPS = 24
START = 1


def spoken_line(seconds, seed):
    """Rhubarb-style cues (A-H between X pauses), 40-260 ms each, a closed mouth at the end."""
    rng = random.Random(seed)
    cues, t, last = [], 0.3, "X"
    cues.append((0.0, 0.3, "X"))
    while t < seconds - 0.6:
        for _ in range(rng.randint(3, 7)):
            if t >= seconds - 0.6:
                break
            shape = rng.choice([s for s in "ABCDEFGH" if s != last])
            end = round(t + rng.randint(4, 26) / 100.0, 2)
            cues.append((t, end, shape))
            t, last = end, shape
        pause = round(t + rng.randint(15, 45) / 100.0, 2)
        cues.append((t, pause, "X"))
        t, last = pause, "X"
    cues.append((t, seconds, "X"))
    return cues


def write_track(folder, seconds=10.0):
    wav = os.path.join(folder, "line.wav")
    with wave.open(wav, "wb") as w:  # silence of the line's length: the strip's sound file
        w.setnchannels(1)
        w.setsampwidth(2)
        w.setframerate(8000)
        w.writeframes(struct.pack("<h", 0) * int(8000 * seconds))
    cues = [{"start": a, "end": b, "value": s} for a, b, s in spoken_line(seconds, 11)]
    path = os.path.join(folder, "line.json")
    with open(path, "w") as f:
        json.dump({"metadata": {"soundFile": "line.wav", "duration": seconds}, "mouthCues": cues}, f)
    return path


def head_with_blink():
    scene = bpy.context.scene
    scene.render.fps = FPS
    head = mien_head.build_head()
    bpy.context.view_layer.objects.active = head
    head.select_set(True)
    blocks = head.data.shape_keys.key_blocks
    for frame, value in ((40, 0.0), (43, 1.0), (46, 0.0)):
        blocks["eyeBlinkLeft"].value = value
        blocks["eyeBlinkLeft"].keyframe_insert("value", frame=frame)
    return head


def mien_check(blend, track, extra=()):
    check = os.environ.get("MIEN_CHECK")
    blender = os.environ.get("MIEN_CHECK_BLENDER") or bpy.app.binary_path
    assert check and os.path.isfile(check), "MIEN_CHECK names no mien-check binary: %r" % check
    return subprocess.run([check, blend, "--lipsync", track, "--lipsync-map", lipsync.default_mapping(),
                           "--lipsync-start", str(START), "--blender", blender, *extra],
                          capture_output=True, text=True, timeout=600)


def test_a_spoken_line_on_the_demo_head(enable, tmp_path):
    head = head_with_blink()
    s = enable()
    s.model.expressions_load(os.path.join(ROOT, "expressions"))
    track = write_track(str(tmp_path))
    assert bpy.ops.mien.lipsync_load(filepath=track, start_frame=START) == {'FINISHED'}
    s = sessions.get_session()
    (t,) = lipsync.tracks(head.data.shape_keys)
    assert t["format"] == "rhubarb-json" and t["set"] == "lipsync line.json"
    kept = [c for c in t["cues"] if c["status"] == "kept"]
    assert len(kept) >= 40, t["counts"]

    # Every requirement holds (the track's, the visemes', the blink's), and the track's cues.
    assert violations(s) == []
    assert engine.lipsync_check(s.model, track, lipsync.default_mapping(), START)["missed"] == 0
    # Peaks inside their cues, written to Blender's curves, never closer than the hold.
    mouth = [fc for fc in compat.key_fcurves(head.data.shape_keys)
             if any(n in fc.data_path for n in ("jaw", "mouth"))]
    key_frames = {round(k.co[0]) for fc in mouth for k in fc.keyframe_points}
    peaks = [c["peak"] for c in kept]
    for c in kept:
        assert c["window"][0] <= c["peak"] <= c["window"][1], c
        assert round(c["peak"]) in key_frames, c
    gaps = [b - a for a, b in zip(peaks, peaks[1:])]
    assert min(gaps) >= t["hold_frames"] == 3  # 120 ms at 24 fps
    for i, p in enumerate(peaks):  # no more than 8 changes in any second: no flicker
        assert sum(1 for q in peaks[i:] if q - p < FPS) <= 8
    # The blink is where it was.
    assert [tuple(k.co) for k in fcurve(head, "eyeBlinkLeft").keyframe_points] == \
        [(40.0, 0.0), (43.0, 1.0), (46.0, 0.0)]
    # The sound strip at the track's start (where this Blender has sound: bpy 4.2 has none).
    strip = compat.sequencer_strips(bpy.context.scene).get(lipsync.STRIP_PREFIX + "line.json")
    if bpy.app.build_options.audaspace:
        assert strip is not None and strip.frame_start == START
    else:
        assert strip is None

    blend = str(tmp_path / "line.blend")
    bpy.ops.wm.save_as_mainfile(filepath=blend)
    p = mien_check(blend, track)
    assert p.returncode == 0, p.stdout + p.stderr
    assert "cues checked, all shown" in p.stdout

    # Hand-broken copy: the jaw flattened with the add-on off, as a script would do it.
    bpy.context.scene.mien.enabled = False
    jaw = fcurve(head, "jawOpen")
    for k in jaw.keyframe_points:
        k.co[1] = 0.0
        k.handle_left[1] = k.handle_right[1] = 0.0
    broken = str(tmp_path / "broken.blend")
    bpy.ops.wm.save_as_mainfile(filepath=broken)
    p = mien_check(broken, track)
    assert p.returncode == 1, p.stdout + p.stderr
    open_cues = [c for c in kept if c["shape"] in "BCDH"]
    assert open_cues
    for c in open_cues[:5]:
        assert "missed: line %d '%s'" % (c["line"], c["shape"]) in p.stdout, p.stdout


def test_removing_the_track_removes_its_keys_and_requirements(enable, tmp_path):
    head = head_with_blink()
    s = enable()
    s.model.expressions_load(os.path.join(ROOT, "expressions"))
    before = len(s.model.requirements()["requirements"])
    track = write_track(str(tmp_path), seconds=3.0)
    assert bpy.ops.mien.lipsync_load(filepath=track, start_frame=START) == {'FINISHED'}
    (t,) = lipsync.tracks(head.data.shape_keys)
    assert len(s.model.requirements()["requirements"]) > before
    # Saved and opened again: the track's requirements and actions come back with the file.
    blend = str(tmp_path / "saved.blend")
    bpy.ops.wm.save_as_mainfile(filepath=blend)
    sessions.drop_sessions()
    name = head.name
    bpy.ops.wm.open_mainfile(filepath=blend)
    head = bpy.data.objects[name]
    bpy.context.view_layer.objects.active = head
    s = sessions.get_session()
    assert len(s.model.actions()["actions"]) == t["actions"]
    assert bpy.ops.mien.lipsync_remove(origin=t["origin"]) == {'FINISHED'}
    assert lipsync.tracks(head.data.shape_keys) == []
    assert len(s.model.requirements()["requirements"]) == before
    assert s.model.actions()["actions"] == []
    jaw = fcurve(head, "jawOpen")
    assert jaw is None or len(jaw.keyframe_points) == 0
    assert len(fcurve(head, "eyeBlinkLeft").keyframe_points) == 3


def test_a_bad_track_names_its_line_and_changes_nothing(enable, tmp_path):
    head_with_blink()
    s = enable()
    s.model.expressions_load(os.path.join(ROOT, "expressions"))
    bad = tmp_path / "bad.tsv"
    bad.write_text("0.00\tX\n0.20\tQ\n0.50\tX\n")
    with pytest.raises(RuntimeError):
        bpy.ops.mien.lipsync_load(filepath=str(bad), start_frame=START)
    assert s.model.actions()["actions"] == []
