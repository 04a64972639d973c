"""Dragging keys of two channels together in the Dope Sheet (real window, simulated input).

Requirement: neighbouring keys at least 4 frames apart; policy: keep timing (no other key may
move in time). The keys at JawOpen 10 and Smile 30 are grabbed with G and dragged 20 frames to
the right: the jaw key meets its limit at 16 (4 before the key at 20); the smile key is free to
go on (36 if the move stops along its straight line, 50 if each key stops on its own). One Ctrl+Z
restores everything exactly.

The Mien panel in the Dope Sheet's sidebar is read from the screen (OCR): in Dope Sheet mode it
is the sidebar's only tab (Blender draws no tab strip then), in the Shape Key Editor mode it
shares the sidebar with Blender's Action tab, which is the one shown first, and the test clicks
the Mien tab the way a user does. Both times it must show Live Enforcement, the object and the
blocking policy with Keep Timing ticked (the pixels of the check boxes are read: ticked boxes
are blue); clicking Keep Values in the panel must turn that policy on."""
import os
import sys

import bpy

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import common  # noqa: E402
from common import all_keys, ev, keys, screenshot, window_region, words_text  # noqa: E402

from conftest import REQ_KEY_GAP, load_requirements, make_face  # noqa: E402

REQ = REQ_KEY_GAP


def O():
    return bpy.data.objects["Face"]


POLICY = ("Local Window", "Left to Right", "Keep Timing", "Keep Values")


def bare(word):
    """An OCR word in lower case without the punctuation OCR adds ("Values.")."""
    return word.lower().strip(".,:;'\"")


def sidebar_words(win, area, name, **ocr):
    """Screenshot, and what OCR reads in the sidebar without its tab strip (the rotated tab
    names spoil tesseract's reading of the panel): ([reading], pixels, the UI region). Two
    readings, enlarged 3x and 4x: tesseract drops a different line now and then in each (seen:
    "Left to Right" in one of them), a phrase drawn on the screen is in at least one. ocr: other
    arguments of common.ocr_words (one reading then)."""
    ui = next(r for r in area.regions if r.type == 'UI')
    px = common.load_png(screenshot(win, name))
    strip = int(round(32 * bpy.context.preferences.system.ui_scale))  # tabs and their margin
    box = (ui.x, ui.y, ui.width - strip, ui.height)
    scales = [ocr.pop("scale")] if "scale" in ocr else [3, 4]
    return [common.ocr_words(px, *box, scale=sc, **ocr) for sc in scales], px, ui


def word_at(words, text, after=None):
    """The OCR word `text` (case-insensitive, highest confidence); after: the word must sit on
    the same line as, and left of, that word (an entry of `words`)."""
    hits = [w for w in words if bare(w[0]) == text.lower()]
    if after is not None:
        hits = [w for w in hits if abs(w[3] - after[3]) <= 4 and w[2] < after[2]]
    return max(hits, key=lambda w: w[1]) if hits else None


def policy_boxes(px, ui, words):
    """{label: blue pixels in the check box left of it} for the blocking policy's check boxes
    (None where the label was not read): a ticked box is filled with the theme's blue."""
    out = {}
    for label in POLICY:
        first, last = label.split()[0], label.split()[-1]
        # "Window" is also the label of the window size field: take the one after "Local"
        pairs = [(f, w) for w in words if bare(w[0]) == last.lower()
                 for f in [word_at(words, first, after=w)] if f is not None]
        w_first = pairs[0][0] if pairs else None
        if w_first is None:
            out[label] = None
            continue
        y, x1 = int(round(w_first[3])), int(round(w_first[2])) - 10
        patch = px[y - 5:y + 6, ui.x + 2:x1, :3]
        blue = (patch[..., 2] > 0.55) & (patch[..., 2] - patch[..., 0] > 0.2)
        out[label] = int(blue.sum())
    return out


def read_panel(res, win, area, name, want, what):
    """Screenshot, OCR of the sidebar: checks that every phrase of want is there, nothing is
    clipped, and the policy's boxes read Local Window and Keep Timing ticked, Left to Right not,
    Keep Values as the property is.
    Returns (words, pixels, the UI region)."""
    readings, px, ui = sidebar_words(win, area, name)
    texts = [words_text(w) for w in readings]
    print("%s: %s" % (what, " | ".join(texts)), flush=True)
    missing = [w for w in want if not any(w.lower() in t.lower() for t in texts)]
    res.check(not missing, "%s: the panel shows %s (missing %s in %r)" % (what, want, missing, texts))
    res.check(not any("..." in t for t in texts), "%s: no label is clipped" % what)
    words = [w for reading in readings for w in reading]
    boxes = policy_boxes(px, ui, words)
    ticked = {"Local Window": True, "Left to Right": False, "Keep Timing": True,
              "Keep Values": bpy.context.scene.mien.block_keep_values}
    res.check(all(boxes[k] is not None and (boxes[k] >= 20) == ticked[k] for k in POLICY),
              "%s: the policy's check boxes read %s (blue pixels %s)" % (what, ticked, boxes))
    return words, px, ui


def scenario(res):
    make_face({"JawOpen": [(1, 0.0), (10, 0.2), (20, 0.0), (60, 0.0)],
               "Smile": [(1, 0.1), (30, 1.0), (60, 0.1)]})
    scene = bpy.context.scene
    scene.mien.block_keep_timing = True
    scene.mien.enabled = True
    load_requirements(common.sessions.get_session(), REQ)
    win = bpy.context.window_manager.windows[0]
    area = max(win.screen.areas, key=lambda a: a.width * a.height)
    area.type = 'DOPESHEET_EDITOR'
    area.spaces.active.ui_mode = 'DOPESHEET'
    yield 1.0
    reg = window_region(area)
    with bpy.context.temp_override(window=win, area=area, region=reg):
        bpy.ops.action.view_all()
    yield 0.5
    for fc in common.compat.key_fcurves(O().data.shape_keys):
        for kp in fc.keyframe_points:
            kp.select_control_point = (fc.data_path == 'key_blocks["JawOpen"].value' and kp.co[0] == 10) or \
                (fc.data_path == 'key_blocks["Smile"].value' and kp.co[0] == 30)
    bpy.ops.ed.undo_push(message="select")
    yield 0.5
    before = all_keys(O())
    x0, _ = reg.view2d.view_to_region(10, 0, clip=False)
    x1, _ = reg.view2d.view_to_region(30, 0, clip=False)
    y = reg.y + reg.height // 2
    x = reg.x + x0
    dx = x1 - x0  # 20 frames in pixels
    ev(win, 'MOUSEMOVE', 'NOTHING', x, y)
    yield 0.2
    ev(win, 'G', 'PRESS', x, y, unicode='g')
    ev(win, 'G', 'RELEASE', x, y)
    yield 0.3
    for i in range(1, 13):
        ev(win, 'MOUSEMOVE', 'NOTHING', x + dx * i / 12, y)
        yield 0.08
    yield 0.4
    screenshot(win, "dopesheet_drag.png")
    ev(win, 'LEFTMOUSE', 'PRESS', x + dx, y)
    ev(win, 'LEFTMOUSE', 'RELEASE', x + dx, y)
    yield 1.0
    kj, ks = keys(O(), "JawOpen"), keys(O(), "Smile")
    res.check(kj[1][0] == 16.0, "the jaw key stopped 4 frames before its neighbour (%g)" % kj[1][0])
    # mien.h: "go as far as possible along the straight line from the start" would stop the
    # smile key at 36 too; today's libmien stops each grabbed key on its own (smile reaches 50).
    res.check(ks[1][0] in (36.0, 50.0), "the smile key moved with the drag (%g)" % ks[1][0])
    res.check([t for t, _ in kj] == [1, 16, 20, 60] and [ks[0][0], ks[2][0]] == [1, 60],
              "no other key moved in time (keep timing)")
    res.check(abs(kj[1][1] - 0.2) < 1e-6 and abs(ks[1][1] - 1.0) < 1e-6, "values unchanged")
    s = common.sessions.get_session()
    res.check(common.real_violations(s) == [], "every requirement holds")
    after = all_keys(O())
    # the Dope Sheet's sidebar (open by default) holds only the Mien tab in this mode
    read_panel(res, win, area, "dopesheet_confirmed.png",
               ["Live Enforcement", "Face: 2 channels, 2 animated",
                "stopped at the feasible boundary", "Blocking Policy"] + list(POLICY),
               "Dope Sheet panel after the drag")
    ev(win, 'Z', 'PRESS', x, y, ctrl=True, unicode='z')
    ev(win, 'Z', 'RELEASE', x, y, ctrl=True)
    yield 1.0
    res.check(all_keys(O()) == before, "one Ctrl+Z restores the animation exactly")
    ev(win, 'Z', 'PRESS', x, y, ctrl=True, shift=True, unicode='Z')
    ev(win, 'Z', 'RELEASE', x, y, ctrl=True, shift=True)
    yield 1.0
    res.check(all_keys(O()) == after, "Ctrl+Shift+Z brings the result back exactly")

    # the Shape Key Editor: Blender's Action tab comes first; the user clicks the Mien tab
    area.spaces.active.ui_mode = 'SHAPEKEY'
    yield 1.0
    # the Action panel is lighter grey than the Mien panel: read it as black text on white
    (words,), _, _ = sidebar_words(win, area, "shapekey_sidebar_first.png", scale=4, threshold=0.6)
    text = words_text(words)
    res.check("manual frame range" in text.lower() and "live enforcement" not in text.lower(),
              "Shape Key Editor: the sidebar first shows Blender's Action tab (%r)" % text)
    found, tabs = yield from common.open_sidebar_tab(win, area, "Mien")
    res.check(found and "action" in tabs.lower(),
              "Shape Key Editor: the Mien tab, next to Action, was clicked (tabs read: %s)" % tabs)
    words, px, ui = read_panel(res, win, area, "shapekey_mien_tab.png",
                               ["Live Enforcement", "Face: 2 channels, 2 animated",
                                "Blocking Policy"] + list(POLICY),
                               "Shape Key Editor's Mien tab")
    res.check("frame range" not in words_text(words).lower(),
              "Shape Key Editor: the Action tab's panel is gone after the click")
    # a click on the Keep Values label ticks its box
    values = word_at(words, "Values")
    res.check(values is not None and not bpy.context.scene.mien.block_keep_values,
              "Keep Values is read and off before the click")
    if values is not None:
        yield from common.click(win, values[2], values[3],
                                away=(area.x + area.width // 3, area.y + area.height // 2))
        res.check(bpy.context.scene.mien.block_keep_values,
                  "clicking Keep Values in the Mien tab turned the policy on")
        read_panel(res, win, area, "shapekey_keep_values.png", ["Keep Values"],
                   "Shape Key Editor's Mien tab after the click")


common.run(scenario)
