"""Copy, paste and the interactive scale in a real window: keys selected in two channels are
copied with Ctrl+Alt+C, pasted at another frame with Ctrl+Alt+V, then scaled with the modal
Scale Keys past its feasible range (the key gap requirement stops it at the boundary); one
Ctrl+Z restores the state before the scale exactly, a second the state before the paste. The
keys follow the drag before the confirm; Esc puts them back exactly. With the add-on preference
on, plain Ctrl+C is Mien's copy; off, Blender's."""
import os
import sys
import tempfile

import bpy

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import common  # noqa: E402
from common import all_keys, ev, keys, press, screenshot  # noqa: E402

from conftest import REQ_KEY_GAP  # noqa: E402

CURVES = {"JawOpen": [(1, 0.0), (10, 0.5), (20, 0.0), (200, 0.0)],
          "Smile": [(1, 0.0), (12, 0.4), (24, 0.0), (200, 0.0)]}


def O():
    return bpy.data.objects["Face"]


def select_frames(lo, hi):
    for ch in CURVES:
        fc = common.compat.find_fcurve(O().data.shape_keys, 'key_blocks["%s"].value' % ch)
        kp = fc.keyframe_points
        kp.foreach_set("select_control_point", [lo <= k.co[0] <= hi for k in kp])


def scenario(res):
    folder = tempfile.mkdtemp(prefix="mien-gui-clip-")
    bpy.context.preferences.filepaths.temporary_directory = folder
    common.enforced_face(REQ_KEY_GAP, CURVES)
    win, area = common.graph_area()
    yield 1.0
    common.view_all(win, area)
    select_frames(1, 24)
    bpy.ops.ed.undo_push(message="selected")
    yield 0.5
    x, y = area.x + area.width // 2, area.y + area.height // 2
    ev(win, 'MOUSEMOVE', 'NOTHING', x, y)
    press(win, 'C', x, y, ctrl=True, alt=True)
    yield 0.8
    res.check(os.path.exists(os.path.join(folder, "mien-clipboard.json")),
              "Ctrl+Alt+C wrote the clipboard file")
    bpy.context.scene.frame_set(100)
    bpy.ops.ed.undo_push(message="frame 100")
    yield 0.5
    before_paste = all_keys(O())
    press(win, 'V', x, y, ctrl=True, alt=True)
    yield 1.0
    jaw = keys(O(), "JawOpen")
    res.check([k for k in jaw if 100 <= k[0] <= 124] == [(100, 0.0), (109, 0.5), (119, 0.0)],
              "Ctrl+Alt+V pasted the jaw's keys at frame 100 (%s)" % jaw)
    res.check([k[0] for k in keys(O(), "Smile") if 100 <= k[0] <= 124] == [100, 111, 123],
              "and the smile's with them")
    after_paste = all_keys(O())
    select_frames(100, 124)
    bpy.ops.ed.undo_push(message="selected the pasted keys")
    yield 0.5
    before_scale = all_keys(O())
    reg = common.window_region(area)
    with bpy.context.temp_override(window=win, area=area, region=reg):
        bpy.ops.mien.scale_keys('INVOKE_DEFAULT', time_pivot='FIRST')
    yield 0.5
    # The keys follow the mouse before any confirm: 100 pixels right is x1.41.
    ev(win, 'MOUSEMOVE', 'NOTHING', x + 100, y)
    yield 0.3
    jaw = [k[0] for k in keys(O(), "JawOpen") if 100 <= k[0] <= 130]
    res.check(jaw == [100, 113, 127],
              "while dragging the keys already follow the factor (jaw %s)" % jaw)
    # 400 pixels left asks for a quarter; the 4-frame key gap allows 4/9 of the jaw's 9 frames
    for dx in range(0, 401, 40):
        ev(win, 'MOUSEMOVE', 'NOTHING', x - dx, y)
        yield 0.05
    screenshot(win, "selection_modal_scale.png")
    held = [k for k in keys(O(), "JawOpen") if 100 <= k[0] <= 124]
    gaps = [b[0] - a[0] for a, b in zip(held, held[1:])]
    res.check(len(held) == 3 and min(gaps) >= 4 - 1e-6 and held[-1][0] < 119,
              "before the confirm the keys stop at the key gap (%s)" % held)
    press(win, 'RET', x - 400, y)
    yield 1.0
    jaw = [k for k in keys(O(), "JawOpen") if 100 <= k[0] <= 124]
    res.check(jaw == held, "the confirm keeps them where the drag left them (%s)" % jaw)
    s = common.sessions.get_session()
    common.sessions.flush()
    res.check(common.real_violations(s) == [], "every requirement holds after the scale")
    after_scale = all_keys(O())
    common.undo(win, x, y)
    yield 1.0
    res.check(all_keys(O()) == before_scale, "one Ctrl+Z restores the state before the scale (%s)"
              % common.describe_difference(before_scale, all_keys(O())))
    common.undo(win, x, y)
    yield 1.0
    common.undo(win, x, y)
    yield 1.0
    res.check(all_keys(O()) == before_paste, "and further back, the state before the paste (%s)"
              % common.describe_difference(before_paste, all_keys(O())))
    res.check(after_scale != after_paste, "the scale changed the pasted keys")

    # Esc after a drag puts every key back exactly, handles and all.
    select_frames(1, 24)
    bpy.ops.ed.undo_push(message="selected again")
    yield 0.5
    before_esc = all_keys(O())
    with bpy.context.temp_override(window=win, area=area, region=reg):
        bpy.ops.mien.scale_keys('INVOKE_DEFAULT', time_pivot='FIRST')
    yield 0.5
    for dx in range(0, 201, 40):
        ev(win, 'MOUSEMOVE', 'NOTHING', x + dx, y)
        yield 0.05
    res.check(all_keys(O()) != before_esc, "the second drag moved the keys")
    press(win, 'ESC', x + 200, y)
    yield 0.8
    res.check(all_keys(O()) == before_esc, "Esc restores them exactly (%s)"
              % common.describe_difference(before_esc, all_keys(O())))
    yield from shortcuts(res, win, x, y, folder)


def shortcuts(res, win, x, y, folder):
    """The preference gives Ctrl+C to Mien; without it Ctrl+C is Blender's copy."""
    clip = os.path.join(folder, "mien-clipboard.json")
    select_frames(1, 24)
    addons = bpy.context.preferences.addons
    entry = addons.get("mien") or addons.new()
    entry.module = "mien"
    km = bpy.context.window_manager.keyconfigs.user.keymaps["Graph Editor"]
    blender_copy = [i.idname for i in km.keymap_items if i.type == 'C' and i.ctrl and not i.alt
                    and not i.shift and i.active]
    res.check("graph.copy" in blender_copy, "Blender's Ctrl+C in the Graph Editor is graph.copy")
    for own in (True, False):
        entry.preferences.own_copy_paste = own
        yield 0.5
        if os.path.exists(clip):
            os.remove(clip)
        press(win, 'C', x, y, ctrl=True)
        yield 0.8
        res.check(os.path.exists(clip) == own, "with the preference %s Ctrl+C is %s" % (
            "on" if own else "off", "Mien's (the clipboard file written)" if own
            else "Blender's (no clipboard file)"))
    addons.remove(entry)


common.run(scenario)
