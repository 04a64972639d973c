"""What the screen tells an animator who drags a key next to a captured peak over a posed limit
(real window, simulated input).

A jaw keyed on every frame with a peak above its limit, a speed limit and the limit posed.
1. Keep Violations on (the default): during the drag the grabbed key is drawn in the set
   colour and the Graph Editor redraws once per mouse move; after the confirm the peak is as it was,
   the legend of the colours is in the Mien tab, and the status bar says the limit was left
   broken as before.
2. Ctrl+Z, Keep Violations off, the same drag: the keys of the peak that the repair pulls down
   are drawn in the repaired colour, the keys beyond the local window in the blocking colour;
   after the confirm the status bar says the repair also moved 19 keys in JawOpen.
Screenshots go to $MIEN_SCREENSHOTS (animator_*.png).
"""
import os
import sys

import bpy

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import common
from common import ev, key_to_window, keys, screenshot

from conftest import REQ_JAW_LIMIT_SPEED  # tests/blender/conftest.py

PEAK = range(13, 32)
CURVES = {"JawOpen": [(f, 0.9 if f in PEAK else 0.3) for f in range(1, 42)],
          "Smile": [(1, 0.1), (20, 0.3), (41, 0.1)]}

def O():
    return bpy.data.objects["Face"]


def status_bar_text(win, shot):
    """The words of the status bar: the window's bottom strip (a global area, not one of the
    screen's areas)."""
    px = common.load_png(shot)
    height = int(26 * bpy.context.preferences.system.ui_scale)
    return common.words_text(common.ocr_words(px, 0, 0, win.width, height))


def drag(res, win, area, counter, what):
    """G on the key at frame 9, ten mouse moves up by a little; returns (redraws per move,
    screenshot in the middle)."""
    x, y = yield from common.grab_key(win, area, 9, 0.3)
    _, y_to = key_to_window(area, 9, 0.36)
    counts = []
    for i in range(1, 11):
        n = yield from common.redraws_of_move(counter, win, x, y + (y_to - y) * i / 10)
        counts.append(n)
    shot = screenshot(win, "animator_%s_drag.png" % what)
    ev(win, 'LEFTMOUSE', 'PRESS', x, y_to)
    ev(win, 'LEFTMOUSE', 'RELEASE', x, y_to)
    yield 1.5
    return counts, shot


def scenario(res):
    common.enforced_face(REQ_JAW_LIMIT_SPEED, CURVES)
    win, area = common.graph_area()
    counter = common.RedrawCounter(bpy.types.SpaceGraphEditor, area)
    yield 1.0
    common.view_all(win, area)
    bpy.ops.ed.undo_push(message="scene ready")
    yield 0.5
    before = common.all_keys(O())
    from mien import key_status, overlay

    # ---- 1. Keep Violations on
    res.check(bpy.context.scene.mien.keep_violations, "Keep Violations is on by default")
    counts, shot = yield from drag(res, win, area, counter, "keep")
    res.check(counts == [1] * 10, "the Graph Editor redraws once per mouse move (%s)" % counts)
    # the status bar first: its message is cleared after a while
    done = screenshot(win, "animator_keep_done.png")
    text = status_bar_text(win, done)
    print("status bar:", text, flush=True)
    res.check("broken as before" in text and "limit" in text,
              "the status bar says the limit was left broken as before (%r)" % text)
    px = common.load_png(shot)
    col = key_status.DEFAULT_COLORS
    n = common.color_near(px, *key_to_window(area, 9, 0.36), col[key_status.SET][:3], radius=4)
    res.check(n >= 6, "the grabbed key is drawn in the set colour (%d pixels)" % n)
    k = keys(O(), "JawOpen")
    res.check(all(abs(v - 0.9) < 1e-4 for t, v in k if t in PEAK), "the captured peak is as it was")
    # the legend: the Mien tab of the sidebar, each status's swatch beside its meaning
    found, tabs = yield from common.open_sidebar_tab(win, area, "Mien")
    res.check(found, "the Mien tab of the sidebar was opened (tabs read: %s)" % tabs)
    ui = next(r for r in area.regions if r.type == 'UI')
    # the legend is the tab's last panel: scroll down to it as a user would
    for _ in range(25):
        ev(win, 'WHEELDOWNMOUSE', 'PRESS', ui.x + ui.width // 2, ui.y + ui.height // 2)
        yield 0.05
    yield 0.5
    shot = screenshot(win, "animator_legend.png")
    px = common.load_png(shot)
    legend = common.words_text(common.ocr_words(px, ui.x, ui.y, ui.width, ui.height))
    print("panel read:", legend, flush=True)
    for phrase in ("Key Colours", "Set: the keys", "Repaired: moved by Mien", "Blocking: held by"):
        res.check(phrase.lower() in legend.lower(), "the legend in the panel reads %r" % phrase)
    import numpy
    panel = px[ui.y:ui.y + ui.height, ui.x:ui.x + ui.width, :3]
    for st in (key_status.SET, key_status.REPAIRED, key_status.BLOCKING):
        rgb = numpy.array(col[st][:3], dtype=numpy.float32)
        n = int((numpy.abs(panel - rgb).max(axis=2) <= 0.1).sum())
        res.check(n >= 100, "the legend's %s swatch is drawn in that colour (%d pixels)"
                  % (key_status.NAMES[st], n))

    # ---- 2. Keep Violations off: the repair pulls the peak down and says so
    common.undo(win, *key_to_window(area, 9, 0.3))
    yield 1.0
    res.check(common.all_keys(O()) == before, "one Ctrl+Z restores the take exactly")
    bpy.context.scene.mien.keep_violations = False
    yield 0.3
    counts, shot = yield from drag(res, win, area, counter, "enforce")
    res.check(counts == [1] * 10, "the Graph Editor redraws once per mouse move while the repair "
              "moves other keys (%s)" % counts)
    px = common.load_png(shot)
    n_rep = common.color_near(px, *key_to_window(area, 21, 0.7), col[key_status.REPAIRED][:3], radius=4)
    n_blk = common.color_near(px, *key_to_window(area, 38, 0.3), col[key_status.BLOCKING][:3], radius=4)
    n_rep_as_blk = common.color_near(px, *key_to_window(area, 21, 0.7), col[key_status.BLOCKING][:3],
                                     radius=4)
    res.check(n_rep >= 6, "a key the repair moved is drawn in the repaired colour (%d pixels)" % n_rep)
    res.check(n_blk >= 6, "a key beyond the window is drawn in the blocking colour (%d pixels)" % n_blk)
    res.check(n_rep_as_blk == 0, "the repaired key is not drawn in the blocking colour (%d)" % n_rep_as_blk)
    k = keys(O(), "JawOpen")
    res.check(all(abs(v - 0.7) < 1e-3 for t, v in k if t in PEAK), "the peak was pulled down to 0.7")
    shot = screenshot(win, "animator_enforce_done.png")
    text = status_bar_text(win, shot)
    print("status bar:", text, flush=True)
    res.check("also moved 19 keys" in text and "JawOpen" in text,
              "the status bar says the repair also moved 19 keys in JawOpen (%r)" % text)
    counter.remove()


common.run(scenario)
