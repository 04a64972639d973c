"""More edit paths in a real window (simulated input), each undone with one Ctrl+Z:
A. a key dragged in time past its neighbour (Blender re-sorts the array during the drag);
B. a drag cancelled with the right mouse button (Blender puts back only the grabbed key; Mien
   must put back the keys it repaired during the drag);
C. two keys of two channels dragged together in the Graph Editor;
D. a key deleted with the Delete key, which needs a repair of its neighbours;
E. a value typed into the Value field of the F-Curve sidebar (Active Keyframe panel).
"""
import os
import sys

import bpy

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import common  # noqa: E402
from common import all_keys, ev, key_to_window, keys, press, screenshot, undo  # noqa: E402

from conftest import JAW_STEP, REQ_KEY_GAP  # noqa: E402

REQ = REQ_KEY_GAP + "\n" + JAW_STEP + '''
[[requirement]]
name = "brow step"
scope = "channel"
channel = "Brow"
constraint = "v1 - v0 in [-0.3, 0.3]"
'''


def O():
    return bpy.data.objects["Face"]


def fc_of(ch):
    return common.compat.find_fcurve(O().data.shape_keys, 'key_blocks["%s"].value' % ch)


def click(win, x, y, shift=False):
    ev(win, 'MOUSEMOVE', 'NOTHING', x, y)
    ev(win, 'LEFTMOUSE', 'PRESS', x, y, shift=shift)
    ev(win, 'LEFTMOUSE', 'RELEASE', x, y, shift=shift)


def selected(ch):
    return [round(k.co[0], 3) for k in fc_of(ch).keyframe_points if k.select_control_point]


def drag(win, x0, y0, x1, y1, steps=10):
    press(win, 'G', x0, y0, unicode='g')
    yield 0.3
    for i in range(1, steps + 1):
        ev(win, 'MOUSEMOVE', 'NOTHING', x0 + (x1 - x0) * i / steps, y0 + (y1 - y0) * i / steps)
        yield 0.08
    yield 0.4


def copied_value(win, x, y):
    """Ctrl+C over (x, y): the value of the button under the mouse as text ("" if none)."""
    return (yield from common.copied_under_mouse(win, x, y, ctrl=True))


def copied_array(win, x, y):
    """Ctrl+Alt+C over (x, y): the whole array of an array button as floats (None if none)."""
    text = yield from common.copied_under_mouse(win, x, y, ctrl=True, alt=True)
    try:
        return [float(v) for v in text.strip("[]").split(",")]
    except ValueError:
        return None


def is_number(text, value):
    try:
        return abs(float(text) - value) < 1e-6
    except ValueError:
        return False


def key_value_field(win, region, frame, value):
    """(x, y) in the middle of the Value field of the key (frame, value) in the F-Curve sidebar,
    or None. Copy Full Data Path finds no path there (Blender cannot compute one for a keyframe),
    so the mouse goes down the region (x at 2/3 of its width, where the fields of a property
    split sit; one stop per 4 px) pressing Ctrl+C, which copies the value of the field under
    the mouse: a run reading `value` is a candidate, and it is the Value field if Ctrl+Alt+C
    there copies the array [frame, value], the key's co_ui (Key Frame is its element 0 and
    copies `frame`). Then the same along x at the middle of the run. Prints what it saw."""
    step = max(2, int(round(4 * bpy.context.preferences.system.ui_scale)))
    x = region.x + region.width * 2 // 3

    def past(col):
        return any(is_number(r[0], value) for r in col) and not is_number(col[-1][0], value)

    col = yield from common.scan_under_mouse(
        win, range(region.y + region.height - step, region.y, -step), lambda y: (x, y),
        read=copied_value, stop=past)
    print("Ctrl+C down the sidebar at x=%d:" % x, [r for r in col if r[0]], flush=True)
    for text, top, bottom in col:
        if not is_number(text, value):
            continue
        y = (top + bottom) / 2
        co = yield from copied_array(win, x, y)
        print("Ctrl+Alt+C at y=%d: %s" % (y, co), flush=True)
        if co is not None and len(co) == 2 and abs(co[0] - frame) < 1e-6 and \
                abs(co[1] - value) < 1e-6:
            break
    else:
        return None
    along = yield from common.scan_under_mouse(
        win, range(region.x + step, region.x + region.width, step), lambda xx: (xx, y),
        read=copied_value)
    row = [r for r in along if is_number(r[0], value)]
    if len(row) != 1:
        print("along y=%d:" % y, along, flush=True)
        return None
    x = (row[0][1] + row[0][2]) / 2
    print("Value field: x %d..%d, y %d..%d (window); %d px below the region's top"
          % (row[0][1], row[0][2], bottom, top, region.y + region.height - y), flush=True)
    return x, y


def scenario(res):
    win, area = yield from common.face_in_graph_editor(
        REQ, {"JawOpen": [(1, 0.0), (10, 0.2), (20, 0.0), (60, 0.0)],
              "Smile": [(1, 0.1), (30, 0.6), (60, 0.1)],
              "Brow": [(1, 0.0), (10, 0.25), (20, 0.5), (30, 0.25), (60, 0.0)]})

    # ---- A. past the neighbour in time
    before = all_keys(O())
    x, y = key_to_window(area, 10, 0.2)
    click(win, x, y)
    yield 0.4
    res.check(selected("JawOpen") == [10.0], "A: the key at frame 10 is selected (%s)" % selected("JawOpen"))
    x1, _ = key_to_window(area, 30, 0.2)
    yield from drag(win, x, y, x1, y)
    screenshot(win, "edits_past_neighbour.png")
    click(win, x1, y)
    yield 1.0
    k = keys(O(), "JawOpen")
    s = common.sessions.get_session()
    times = [t for t, _ in k]
    moved = [t for t, v in k if abs(v - 0.2) < 1e-6]
    res.check(len(k) == 4 and times == sorted(times), "A: still four keys, in time order (%s)" % k)
    res.check(moved and moved[0] > 20, "A: the grabbed key (value 0.2) went past frame 20 (%s)" % moved)
    res.check(common.real_violations(s) == [], "A: every requirement holds")
    res.check(s.pending is None, "A: the edit was committed")
    after = all_keys(O())
    yield from common.undo_redo(res, win, x, y, lambda: all_keys(O()), before, after, "A")
    undo(win, x, y)
    yield 1.0

    # ---- B. a cancelled drag
    before = all_keys(O())
    x, y = key_to_window(area, 10, 0.2)
    click(win, x, y)
    yield 0.4
    _, y1 = key_to_window(area, 10, 0.55)
    yield from drag(win, x, y, x, y1)
    k = keys(O(), "JawOpen")
    res.check(k[0][1] > 0.2 + 1e-3 and k[2][1] > 0.2 + 1e-3,
              "B: during the drag the neighbours are repaired (%.3f, %.3f)" % (k[0][1], k[2][1]))
    ev(win, 'RIGHTMOUSE', 'PRESS', x, y1)
    ev(win, 'RIGHTMOUSE', 'RELEASE', x, y1)
    yield 1.0
    res.check(all_keys(O()) == before, "B: after the cancel the animation is exactly as before")
    s = common.sessions.get_session()
    res.check(s.pending is None, "B: no edit is left pending")

    # ---- C. two keys in two channels
    before = all_keys(O())
    xa, ya = key_to_window(area, 10, 0.2)
    xb, yb = key_to_window(area, 30, 0.6)
    click(win, xa, ya)
    yield 0.3
    click(win, xb, yb, shift=True)
    yield 0.4
    res.check(selected("JawOpen") == [10.0] and selected("Smile") == [30.0],
              "C: one key selected in each channel (%s, %s)" % (selected("JawOpen"), selected("Smile")))
    _, yup = key_to_window(area, 30, 1.3)
    yield from drag(win, xb, yb, xb, yup)
    screenshot(win, "edits_two_channels.png")
    click(win, xb, yup)
    yield 1.0
    kj, ks = keys(O(), "JawOpen"), keys(O(), "Smile")
    s = common.sessions.get_session()
    res.check(ks[1][1] <= 1.0 + 1e-6 and ks[1][1] > 0.9,
              "C: the smile key stopped at its slider maximum (%.4f)" % ks[1][1])
    res.check(kj[1][1] <= 0.6 + 1e-3 and kj[1][1] > 0.5,
              "C: the jaw key stopped at its own boundary (%.4f)" % kj[1][1])
    res.check(common.real_violations(s) == [], "C: every requirement holds")
    after = all_keys(O())
    yield from common.undo_redo(res, win, xb, yup, lambda: all_keys(O()), before, after, "C")
    undo(win, xb, yup)
    yield 1.0

    # ---- D. delete a key that needs a repair: without the brow key at 10 (0.25), the brow
    # would step from 0 to 0.5
    before = all_keys(O())
    x, y = key_to_window(area, 10, 0.25)
    click(win, x, y)
    yield 0.4
    res.check(selected("Brow") == [10.0] and selected("JawOpen") == [],
              "D: the brow key at frame 10 is selected (%s)" % selected("Brow"))
    press(win, 'DEL', x, y)
    yield 1.0
    k = keys(O(), "Brow")
    s = common.sessions.get_session()
    res.check(len(k) == 4 and 10.0 not in [t for t, _ in k], "D: the key at 10 is gone (%s)" % k)
    res.check(k != [(1, 0.0), (20, 0.5), (30, 0.25), (60, 0.0)], "D: the neighbours were repaired")
    res.check(common.real_violations(s) == [], "D: every requirement holds after the delete")
    after = all_keys(O())
    screenshot(win, "edits_deleted.png")
    yield from common.undo_redo(res, win, x, y, lambda: all_keys(O()), before, after, "D")


    # ---- E. type a value into the sidebar's Active Keyframe > Value field
    undo(win, x, y)  # back before the delete
    yield 1.0
    before = all_keys(O())
    x, y = key_to_window(area, 10, 0.2)
    click(win, x, y)
    yield 0.5
    # the sidebar shows its first tab, F-Curve, since the key's curve is active; the Value
    # field of its Active Keyframe panel is found by asking Blender what is under the mouse
    ui = next(r for r in area.regions if r.type == 'UI')
    yield 0.5
    found = yield from key_value_field(win, ui, 10.0, 0.2)
    res.check(found is not None, "E: the Value field of the key (10, 0.2) was found")
    if found is None:
        screenshot(win, "edits_sidebar_not_found.png")
        return
    fx, fy = found
    ev(win, 'MOUSEMOVE', 'NOTHING', fx, fy)
    yield 0.3
    screenshot(win, "edits_sidebar_hover.png")
    text = yield from copied_value(win, fx, fy)
    co = yield from copied_array(win, fx, fy)
    res.check(is_number(text, 0.2) and co == [10.0, 0.2],
              "E: right before typing the mouse is over the field holding 0.2 of the key's "
              "co [10, 0.2] (%r, %s)" % (text, co))
    yield from common.type_number(win, fx, fy, "0.95", shot="edits_sidebar_typing.png")
    yield 0.5
    k = keys(O(), "JawOpen")
    s = common.sessions.get_session()
    res.check(abs(k[1][1] - 0.6) < 2e-3 and k[1][0] == 10.0,
              "E: the typed 0.95 stopped at the key's boundary 0.6 (%s)" % (k[1],))
    res.check(abs(k[0][1] - 0.3) < 2e-3 and abs(k[2][1] - 0.3) < 2e-3,
              "E: the neighbours were repaired (%s)" % k)
    res.check(common.real_violations(s) == [], "E: every requirement holds")
    screenshot(win, "edits_sidebar_typed.png")
    after = all_keys(O())
    yield from common.undo_redo(res, win, x, y, lambda: all_keys(O()), before, after, "E")


common.run(scenario)
