"""Check and Repair on a real Live Link Face take in a real window.

facial_30fps.blend: 52 channels, 1913 keys each, with 9 keys above the slider maximum 1.0.
1. Check runs as a modal operator with Blender's progress indicator: invoking it returns at
   once and the window keeps handling events while the channels are checked; the violations
   land in the panel's list with requirement, source, channels, frames, measured, allowed.
2. Choosing a row (what a click on it does) jumps to its frame and selects its keys.
3. Dry run changes nothing; Repair fixes every violation as ONE undo step: one Ctrl+Z brings
   the take back exactly, Ctrl+Shift+Z the repaired take.
"""
import os
import sys
import time

import bpy

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import common  # noqa: E402
from common import all_keys, ev, screenshot, window_region  # noqa: E402

ROOT = common.ROOT
TAKE = os.environ.get("MIEN_LLF_BLEND", os.path.join(os.path.dirname(ROOT), "shared", "data",
                                                     "livelinkface", "facial_30fps.blend"))
REQS = os.path.join(ROOT, "examples", "requirements", "livelinkface-take.toml")

bpy.ops.wm.open_mainfile(filepath=TAKE, load_ui=False)


def O():
    return bpy.data.objects["LLF_Face"]


def scenario(res):
    scene = bpy.context.scene
    obj = O()
    bpy.context.view_layer.objects.active = obj
    obj.select_set(True)
    scene.mien.enabled = True
    win, area = common.graph_area()
    reg = window_region(area)
    yield 1.0
    with bpy.context.temp_override(window=win, area=area, region=reg):
        r = bpy.ops.mien.load_requirements('EXEC_DEFAULT', True, filepath=REQS)
    res.check(r == {'FINISHED'}, "requirements loaded (%s)" % r)
    found, tabs = yield from common.open_sidebar_tab(win, area, "Mien")
    res.check(found, "the Mien tab of the sidebar was opened (tabs read: %s)" % tabs)
    before = all_keys(O())

    # ---- 1. Check, modal with progress
    t0 = time.monotonic()
    with bpy.context.temp_override(window=win, area=area, region=reg):
        r = bpy.ops.mien.check('INVOKE_DEFAULT')
    res.check(r == {'RUNNING_MODAL'}, "Check runs as a modal operator (%s)" % r)
    res.check(scene.mien.checked == -1, "invoking Check returned before the take was checked")
    ticks = 0
    while scene.mien.checked < 0 and time.monotonic() - t0 < 120:
        ticks += 1
        yield 0.02
    res.check(scene.mien.checked > 0, "Check finished (%d constraints checked in %.1f s)" % (
        scene.mien.checked, time.monotonic() - t0))
    res.check(ticks >= 2, "the window handled other events while checking (%d timer ticks)" % ticks)
    rows = list(scene.mien.violations)
    slider = [v for v in rows if v.requirement == "slider range"]
    res.check(len(slider) == 9, "the 9 keys above the slider maximum are listed (%d of %d rows)" % (
        len(slider), len(rows)))
    v = slider[0] if slider else None
    res.check(v is not None and v.source and v.channels and v.frames and v.measured > 1.0 and
              v.allowed_hi == 1.0,
              "a row has requirement, source, channels, frames, measured and allowed (%r)" % (
                  None if v is None else (v.requirement, v.source, v.channels, v.frames,
                                          round(v.measured, 4), v.allowed_lo, v.allowed_hi),))
    for r_ in area.regions:
        r_.tag_redraw()
    yield 0.5
    screenshot(win, "check_take.png")

    # ---- 2. choose a row
    i = next(i for i, x in enumerate(scene.mien.violations) if x.requirement == "slider range")
    scene.mien.violations_index = i
    yield 0.5
    v = scene.mien.violations[i]
    frame = int(v.frames.split(",")[0])
    res.check(scene.frame_current == frame, "the row jumped to frame %d (%d)" % (frame, scene.frame_current))
    sel = []
    for fc in common.compat.key_fcurves(O().data.shape_keys):
        for k in fc.keyframe_points:
            if k.select_control_point:
                sel.append((fc.data_path.split('"')[1], round(k.co[0], 3), round(k.co[1], 4)))
    res.check(len(sel) == 1 and sel[0][0] == v.channels and sel[0][1] == frame and sel[0][2] > 1.0,
              "exactly the violating key is selected (%s)" % sel)
    t_left, _ = reg.view2d.region_to_view(0, 0)
    t_right, _ = reg.view2d.region_to_view(reg.width, 0)
    res.check(t_left < frame < t_right and 20 < t_right - t_left < 200,
              "the Graph Editor shows the violation with its surroundings (frames %.1f-%.1f)"
              % (t_left, t_right))
    shot = screenshot(win, "check_row_chosen.png")
    # what the Check and Repair panel shows, read from the screen (the tab is below the sets,
    # the policy and the list of rows): the count, the rows and the chosen row's details
    ui = next(r for r in area.regions if r.type == 'UI')
    text = common.words_text(common.ocr_words(common.load_png(shot), ui.x, ui.y, ui.width,
                                              ui.height))
    # the chosen row's details are below the bottom of the sidebar: scroll down as a user would
    sx, sy = ui.x + ui.width // 2, ui.y + ui.height // 2
    for _ in range(20):
        ev(win, 'WHEELDOWNMOUSE', 'PRESS', sx, sy)
        yield 0.05
    ev(win, 'MOUSEMOVE', 'NOTHING', reg.x + reg.width // 2, reg.y + reg.height // 2)
    yield 0.5
    shot = screenshot(win, "check_row_details.png")
    text += " " + common.words_text(common.ocr_words(common.load_png(shot), ui.x, ui.y, ui.width,
                                                     ui.height))
    print("panel after choosing a row:", text, flush=True)
    want = ["%d violations in %d" % (len(scene.mien.violations), scene.mien.checked),
            # each row names its channel: rows of one requirement on several channels differ
            "%s f " % v.channels, "channels: %s" % v.channels,
            "frames: %s" % frame]
    missing = [w for w in want if w.lower() not in text.lower()]
    res.check(not missing, "the panel shows the count, the rows and the chosen row (missing %s "
              "in %r)" % (missing, text))
    res.check("..." not in text, "no label of the Mien tab is clipped at the default sidebar width")

    # ---- 3. dry run, then Repair as one undo step
    bpy.ops.ed.undo_push(message="checked")
    yield 0.3
    before = all_keys(O())
    with bpy.context.temp_override(window=win, area=area, region=reg):
        r = bpy.ops.mien.repair('EXEC_DEFAULT', True, dry_run=True)
    res.check(r == {'FINISHED'} and all_keys(O()) == before, "the dry run changed nothing")
    res.check(scene.mien.repair_summary.startswith("Repair would change 9 keys"),
              "the dry run lists what would change (%s)" % scene.mien.repair_summary)
    with bpy.context.temp_override(window=win, area=area, region=reg):
        r = bpy.ops.mien.repair('EXEC_DEFAULT', True)
    yield 1.0
    s = common.sessions.get_session()
    left = [x for x in s.model.check().get("violations", [])]
    res.check(r == {'FINISHED'} and left == [], "after Repair nothing is violated (%d left)" % len(left))
    after = all_keys(O())
    changed = sum(1 for p in before if before[p][0] != after[p][0])
    res.check(0 < changed <= 9, "Repair changed only the channels that needed it (%d)" % changed)
    x, y = area.x + area.width // 2, area.y + area.height // 2
    ev(win, 'MOUSEMOVE', 'NOTHING', x, y)
    ev(win, 'Z', 'PRESS', x, y, ctrl=True, unicode='z')
    ev(win, 'Z', 'RELEASE', x, y, ctrl=True)
    yield 2.0
    res.check(all_keys(O()) == before, "one Ctrl+Z brings the take back exactly")
    ev(win, 'Z', 'PRESS', x, y, ctrl=True, shift=True, unicode='Z')
    ev(win, 'Z', 'RELEASE', x, y, ctrl=True, shift=True)
    yield 2.0
    res.check(all_keys(O()) == after, "Ctrl+Shift+Z brings the repaired take back exactly")


common.run(scenario)
