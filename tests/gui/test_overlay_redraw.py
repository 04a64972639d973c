"""Every overlay on over a real Live Link Face take, in a real window: a redraw stays under a
frame at 60 Hz (16 ms of Mien's draw handler, timed inside Blender).

The take (facial_30fps.blend, 52 channels of 1913 keys, a key on every frame) gets the
requirements of examples/requirements/livelinkface-take.toml; every other key of JawOpen is
taken out between frames 900 and 1100 (before enforcement is on), so the insertion region has
room to show. The Graph Editor shows JawOpen around those frames; a click on one of its keys
makes it the active channel and selects the key (feasible bands, statuses, blocking keys), and
both overlays are switched on. Then the view is panned and zoomed and a key is dragged, so the
insertion region is asked again for new frames and a new model version; each redraw's time in
Mien's draw handler is recorded: the median wall time and the CPU time of every redraw but the
slowest must stay under 16 ms, and each mouse move of the drag redraws the Graph Editor once.
"""
import os
import statistics
import sys
import time

import bpy

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import common  # noqa: E402
from common import ev, key_to_window  # noqa: E402
from mien import overlay  # noqa: E402

TAKE = os.path.join(common.ROOT, "..", "shared", "data", "livelinkface", "facial_30fps.blend")
REQUIREMENTS = os.path.join(common.ROOT, "examples", "requirements", "livelinkface-take.toml")
GOAL_MS = 16.0
JAW = 'key_blocks["JawOpen"].value'

draw_ms = []   # wall time of each call of Mien's draw handler
cpu_ms = []    # the main thread's CPU time in it: what Mien costs, whatever else runs
region_sizes = []
banded = []


def timed_draw():
    t, c = time.perf_counter(), time.thread_time()
    overlay.draw_callback()
    draw_ms.append(1000 * (time.perf_counter() - t))
    cpu_ms.append(1000 * (time.thread_time() - c))
    s = common.sessions.get_session(create=False)
    if s is not None:
        region_sizes.append(len(overlay.insertion_overlay(s, bpy.context)))
        banded.append(len(overlay.selection_overlay(s)[1]))


def load_take():
    with bpy.data.libraries.load(TAKE) as (src, dst):
        dst.objects = ["LLF_Face"]
    obj = dst.objects[0]
    bpy.context.scene.collection.objects.link(obj)
    bpy.context.view_layer.objects.active = obj
    obj.select_set(True)
    bpy.context.scene.render.fps = 30
    key = obj.data.shape_keys
    for fc in common.compat.key_fcurves(key):
        kp = fc.keyframe_points
        kb = key.key_blocks[fc.data_path.split('"')[1]]
        for k in kp:  # the capture's few values above 1.0, into the slider range
            if k.co[1] > kb.slider_max:
                k.co = (k.co[0], kb.slider_max)
        if fc.data_path == JAW:
            for j in range(len(kp) - 1, -1, -1):
                if 900 < kp[j].co[0] < 1100 and int(kp[j].co[0]) % 2:
                    kp.remove(kp[j], fast=True)
        else:
            fc.hide = True  # JawOpen alone on screen: a click finds its keys
        fc.update()
        n = len(kp)
        for prop in ("select_control_point", "select_left_handle", "select_right_handle"):
            kp.foreach_set(prop, [False] * n)
    return obj


def scenario(res):
    obj = load_take()
    scene = bpy.context.scene
    scene.mien.window = 24
    scene.mien.enabled = True
    s = common.sessions.get_session()
    s.model.requirements_load_file(REQUIREMENTS)
    s.model_changed()
    win, area = common.graph_area()
    yield 1.0
    jaw = common.compat.find_fcurve(obj.data.shape_keys, JAW)
    # the view: JawOpen's keys from 880 to 1120
    for k in jaw.keyframe_points:
        k.select_control_point = 880 <= k.co[0] <= 1120
    reg = common.window_region(area)
    with bpy.context.temp_override(window=win, area=area, region=reg):
        bpy.ops.graph.view_selected()
    yield 1.0
    for k in jaw.keyframe_points:
        k.select_control_point = False
    target = next(k for k in jaw.keyframe_points if k.co[0] == 1000.0)
    x, y = key_to_window(area, 1000.0, target.co[1])
    yield from common.click(win, x, y)
    res.check(target.select_control_point, "the click selected JawOpen's key at frame 1000")

    overlay.unregister()  # Mien's draw handler, timed: the same callback
    handle = bpy.types.SpaceGraphEditor.draw_handler_add(timed_draw, (), 'WINDOW', 'POST_VIEW')
    try:
        scene.mien.show_overlay = True
        scene.mien.show_insertion = True
        for _ in range(5):
            area.tag_redraw()
            yield 0.1
        cx, cy = area.x + area.width // 2, area.y + area.height // 2
        for wheel in ['WHEELDOWNMOUSE'] * 6 + ['WHEELUPMOUSE'] * 6:  # pan along the time
            ev(win, wheel, 'PRESS', cx, cy, ctrl=True)
            yield 0.1
        for wheel in ['WHEELOUTMOUSE'] * 3 + ['WHEELINMOUSE'] * 3:  # zoom out and back in
            ev(win, wheel, 'PRESS', cx, cy)
            yield 0.1
        # a drag: the model's version changes, so the insertion region is asked again
        version = s.version
        moved = []
        x, y = key_to_window(area, 1000.0, target.co[1])
        ev(win, 'MOUSEMOVE', 'NOTHING', x, y)
        ev(win, 'G', 'PRESS', x, y, unicode='g')
        ev(win, 'G', 'RELEASE', x, y)
        yield 0.2
        counter = common.RedrawCounter(bpy.types.SpaceGraphEditor, area)
        try:
            for i in range(1, 6):
                moved.append((yield from common.redraws_of_move(counter, win, x, y + 6 * i)))
        finally:
            counter.remove()
        ev(win, 'LEFTMOUSE', 'PRESS', x, y + 30)
        ev(win, 'LEFTMOUSE', 'RELEASE', x, y + 30)
        yield 1.0
        for _ in range(5):
            area.tag_redraw()
            yield 0.1
        common.screenshot(win, "overlay_redraw.png")
    finally:
        bpy.types.SpaceGraphEditor.draw_handler_remove(handle, 'WINDOW')
        overlay.register()
    res.check(len(draw_ms) >= 20, "the overlay was drawn on every redraw (%d redraws)"
              % len(draw_ms))
    res.check(max(banded or [0]) > 0, "the selected key's feasible bands were drawn")
    res.check(max(region_sizes or [0]) > 0, "the insertion region had frames to show (at most %d)"
              % max(region_sizes or [0]))
    res.check(common.sessions.get_session().version > version, "the drag changed the model")
    res.check(moved == [1] * 5, "the Graph Editor redraws once per mouse move of the drag (%s)"
              % moved)
    ms, cpu = sorted(draw_ms), sorted(cpu_ms)
    print("Mien's draw handler per redraw: median %.2f ms, slowest %s ms; CPU median %.2f ms, "
          "slowest %s ms (load %s)" % (
              statistics.median(ms), ", ".join("%.1f" % x for x in ms[-5:]), statistics.median(cpu),
              ", ".join("%.1f" % x for x in cpu[-5:]), os.getloadavg()), flush=True)
    res.check(statistics.median(ms) < GOAL_MS, "a redraw with every overlay on: median %.2f ms "
              "(goal %g ms)" % (statistics.median(ms), GOAL_MS))
    # a busy machine stretches wall times at random (another process holds the core, the
    # software renderer's threads wait): the CPU time spent in the handler is Mien's own cost
    res.check(cpu[-2] < GOAL_MS, "every redraw but the slowest costs under %g ms of CPU (%.2f ms)"
              % (GOAL_MS, cpu[-2]))

common.run(scenario)
