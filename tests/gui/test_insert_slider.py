"""A key inserted the way animators do it: the mouse over the shape key's Value slider in the
Properties editor (Object Data tab, Shape Keys panel), I pressed (real window, simulated input).

Finding the slider: the test does not guess pixels. It moves the mouse down the Properties
editor and, at each stop, presses Ctrl+Shift+Alt+C (Blender's "Copy Full Data Path" of the
button under the mouse) and reads the clipboard; the Value slider is the run of positions whose
path is key_blocks["JawOpen"].value directly above the runs of slider_min ("Range Min"): the
row of JawOpen in the shape-key list above it has the same path and is skipped that way. Then
the same along x, and the mouse goes to the middle of the slider.

Requirement: the jaw's value changes by at most 0.3 between neighbouring keys; keys at 1 (0),
10 (0.2), 20 (0), 60 (0); local window 24 frames.
A. At frame 15 the user types 0.6 into the slider and presses I: the key goes onto the JawOpen
   F-curve at frame 15 with 0.6; 0.6 is 0.4 above the key at 10 and 0.6 above the key at 20, so
   Mien must repair them: the key at 1 (0) and the one at 60 (0, outside the window) pin them to
   exactly 0.3 (0.6 - 0.3 and 0 + 0.3). One Ctrl+Z restores the animation exactly; Ctrl+Shift+Z
   brings back the repaired state.
B. With Keep Values on, at frame 40, 0.95 and I: no repair may change another key's value and
   0.95 is 0.95 above both neighbours (0 at 20 and 60), so the insert is reverted: the keys are
   exactly as before, and the status bar (read with OCR) says there is no acceptable repair.
"""
import os
import sys

import bpy

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import common  # noqa: E402
from common import (all_keys, keys, path_under_mouse, press, scan_under_mouse,  # noqa: E402
                    screenshot)

from conftest import REQ_JAW_STEP  # noqa: E402

VALUE_PATH = 'key_blocks["JawOpen"].value'


def O():
    return bpy.data.objects["Face"]


def approx(a, b, tol=2e-3):
    return len(a) == len(b) and all(abs(p[0] - q[0]) < tol and abs(p[1] - q[1]) < tol
                                    for p, q in zip(a, b))


def find_value_slider(win, region, scale):
    """(x, y) in the middle of the active shape key's Value slider, or None; prints what it saw."""
    step = max(2, int(round(4 * scale)))
    x = region.x + region.width * 0.6
    col = yield from scan_under_mouse(win, range(region.y + region.height - step, region.y, -step),
                                      lambda y: (x, y))
    print("down the Properties editor at x=%d:" % x, [(p[-40:], a, b) for p, a, b in col if p],
          flush=True)
    named = [r for r in col if r[0]]
    slider = None
    for a, b in zip(named, named[1:]):
        if a[0].endswith(VALUE_PATH) and b[0].endswith('key_blocks["JawOpen"].slider_min'):
            slider = a
    if slider is None:
        return None
    y = (slider[1] + slider[2]) / 2
    along = yield from scan_under_mouse(win, range(region.x + step, region.x + region.width, step),
                                        lambda xx: (xx, y))
    row = [r for r in along if r[0].endswith(VALUE_PATH)]
    if len(row) != 1:
        print("along y=%d:" % y, along, flush=True)
        return None
    x = (row[0][1] + row[0][2]) / 2
    print("Value slider: x %d..%d, y %d..%d (window); %d px below the region's top, UI scale %g"
          % (row[0][1], row[0][2], slider[2], slider[1], region.y + region.height - y, scale),
          flush=True)
    return x, y


def type_at_slider(res, win, x, y, text, what):
    """Check the mouse is over JawOpen's Value slider, type text into it, check the value."""
    path = yield from path_under_mouse(win, x, y)
    res.check(path.endswith(VALUE_PATH), "%s: the mouse is over JawOpen's Value slider (%s)"
              % (what, path))
    yield from common.type_number(win, x, y, text)
    kb = O().data.shape_keys.key_blocks["JawOpen"]
    res.check(abs(kb.value - float(text)) < 1e-6, "%s: the typed value is on the slider (%.4f)"
              % (what, kb.value))


def status_bar_text(win, name):
    """Screenshot and the words OCR reads in the window's status bar (its bottom row)."""
    path = screenshot(win, name)
    h = int(round(26 * bpy.context.preferences.system.ui_scale))
    words = common.ocr_words(common.load_png(path), 0, 0, win.width, h, scale=3)
    return " ".join(w for w, _, _, _ in words)


def scenario(res):
    common.enforced_face(REQ_JAW_STEP)
    scene = bpy.context.scene
    win, graph = common.graph_area()     # the 3D viewport shows the curves, for the screenshots
    props_area = next(a for a in win.screen.areas if a.type == 'PROPERTIES')
    props_area.spaces.active.context = 'DATA'
    O().active_shape_key_index = list(O().data.shape_keys.key_blocks.keys()).index("JawOpen")
    scene.frame_set(15)
    yield 1.0
    common.view_all(win, graph)
    bpy.ops.ed.undo_push(message="scene ready")
    yield 0.5
    region = common.window_region(props_area)
    scale = bpy.context.preferences.system.ui_scale
    found = yield from find_value_slider(win, region, scale)
    res.check(found is not None, "the Value slider of the active shape key was found")
    if found is None:
        screenshot(win, "insert_slider_not_found.png")
        return
    x, y = found
    paths_before = sorted(fc.data_path for fc in common.compat.key_fcurves(O().data.shape_keys))
    smile_before = keys(O(), "Smile")

    # ---- A. type 0.6 at frame 15, press I over the slider
    before = all_keys(O())
    yield from type_at_slider(res, win, x, y, "0.6", "A")
    res.check(all_keys(O()) == before, "A: typing the value inserted no key")
    shot = screenshot(win, "insert_slider_hover.png")
    press(win, 'I', x, y, unicode='i')
    yield 1.0
    k = keys(O(), "JawOpen")
    res.check(any(abs(t - scene.frame_current) < 1e-6 and abs(v - 0.6) < 2e-3 for t, v in k),
              "A: a key 0.6 was inserted at the current frame %d on JawOpen (%s)"
              % (scene.frame_current, k))
    res.check(approx(k, [(1, 0.0), (10, 0.3), (15, 0.6), (20, 0.3), (60, 0.0)]),
              "A: its neighbours were repaired to 0.3 and the rest kept (%s)" % k)
    res.check(keys(O(), "Smile") == smile_before, "A: the other channel is untouched")
    paths = sorted(fc.data_path for fc in common.compat.key_fcurves(O().data.shape_keys))
    res.check(paths == paths_before and O().animation_data is None,
              "A: no other F-curve got the key (%s; object animation %s)" % (paths, O().animation_data))
    s = common.sessions.get_session()
    res.check(common.real_violations(s) == [], "A: every requirement holds")
    res.check(s.pending is None, "A: the edit was committed")
    after = all_keys(O())
    screenshot(win, "insert_slider_repaired.png")
    yield from common.undo_redo(res, win, x, y, lambda: all_keys(O()), before, after, "A")

    # ---- B. keep values, frame 40, 0.95: no acceptable repair
    scene = bpy.context.scene
    scene.mien.block_keep_values = True
    scene.frame_set(40)
    bpy.ops.ed.undo_push(message="keep values, frame 40")
    yield 0.5
    before_b = all_keys(O())
    yield from type_at_slider(res, win, x, y, "0.95", "B")
    press(win, 'I', x, y, unicode='i')
    yield 1.0
    now = all_keys(O())
    res.check(now == before_b, "B: the rejected key is gone and the rest is exactly as before (%s)"
              % common.describe_difference(before_b, now))
    s = common.sessions.get_session()
    res.check("no acceptable repair" in s.status, "B: Mien's status says why (%s)" % s.status)
    bar = status_bar_text(win, "insert_slider_rejected.png")
    print("status bar B:", bar, flush=True)
    res.check("no acceptable repair" in bar.lower(),
              "B: the status bar shows that there is no acceptable repair (%r)" % bar)
    yield from common.undo_redo(res, win, x, y, lambda: all_keys(O()), before_b, before_b, "B")


common.run(scenario)
