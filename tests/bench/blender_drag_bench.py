"""Time Mien adds per mouse move during a drag, in real Blender, on a Live Link Face take.

  blender -b --factory-startup --python tests/bench/blender_drag_bench.py -- \
      [--blend shared/data/livelinkface/facial_30fps.blend] [--requirements FILE] [--moves 200]

The take (52 channels, ~1900 keys each) gets the requirement set of
examples/requirements/livelinkface-take.toml (ordering, value ranges, speed limits, symmetry).
The take is first repaired (so that drags start from a good animation), then a key is dragged the
way Blender's transform does it: every move rewrites the grabbed keys (start + offset, handles
too) and the depsgraph update runs Mien's handler. Measured: the handler's own time per move
(median, p95, max), for a one-key drag and a drag of keys in several channels, on the full take,
on its first half and on the take repeated --long times (Mien's cost must not grow with the
take's length). "Mien per move" is the whole depsgraph handler Blender calls for the move.
"""
import argparse
import array
import os
import statistics
import sys
import time

import bpy

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
sys.path.insert(0, os.path.join(ROOT, "addon"))

import mien  # noqa: E402
from mien import compat, engine, handlers, sessions  # noqa: E402

argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
ap = argparse.ArgumentParser()
ap.add_argument("--blend", default=os.path.join(ROOT, "..", "shared", "data", "livelinkface",
                                                "facial_30fps.blend"))
ap.add_argument("--requirements", default=os.path.join(ROOT, "examples", "requirements",
                                                       "livelinkface-take.toml"))
ap.add_argument("--moves", type=int, default=200)
ap.add_argument("--long", type=int, default=4, help="also measure the take repeated this often")
ap.add_argument("--profile", action="store_true",
                help="profile the handler (cProfile) and print where the time goes")
ap.add_argument("--only", default="", help="run only this take: full, half or long")
args = ap.parse_args(argv)

if not hasattr(bpy.types.Scene, "mien"):
    mien.register()
if not engine.available():
    print("bench: " + engine.load_error())
    sys.exit(2)


engine_times = []
_update = engine.Edit.update


def _timed_update(self, *a, **kw):
    t = time.perf_counter()
    try:
        return _update(self, *a, **kw)
    finally:
        engine_times.append(time.perf_counter() - t)


engine.Edit.update = _timed_update

# The whole handler Blender calls per mouse move (handlers.on_depsgraph_update: finding the
# object, filtering depsgraph.updates, Session.process, status and conflict bookkeeping).
handler_times = []
handler_engine = []  # the engine's share of each handler call (mien_drag_update)
PROFILE = None
if args.profile:
    import cProfile
    PROFILE = cProfile.Profile()
_handler = handlers.on_depsgraph_update


@bpy.app.handlers.persistent  # stays registered across open_mainfile, like Mien's own
def _timed_handler(scene, depsgraph):
    t = time.perf_counter()
    e0 = len(engine_times)
    try:
        if PROFILE is not None:
            return PROFILE.runcall(_handler, scene, depsgraph)
        return _handler(scene, depsgraph)
    finally:
        handler_times.append(time.perf_counter() - t)
        handler_engine.append(sum(engine_times[e0:]))


_lst = bpy.app.handlers.depsgraph_update_post
_lst[_lst.index(_handler)] = _timed_handler


def pct(xs, p):
    xs = sorted(xs)
    return xs[min(len(xs) - 1, int(round(p / 100.0 * (len(xs) - 1))))]


def fcurves(obj):
    return compat.key_fcurves(obj.data.shape_keys)


def resize_take(obj, factor):
    """factor 0.5: keep the first half of every curve; factor k >= 2: the take repeated k times
    one after the other (each copy shifted by the take's length)."""
    for fc in fcurves(obj):
        kp = fc.keyframe_points
        n = len(kp)
        co = array.array("f", bytes(8 * n))
        kp.foreach_get("co", co)
        if factor < 1:
            m = int(n * factor)
            out = co[:2 * m]
        else:
            span = co[2 * (n - 1)] - co[0] + 1.0
            out = array.array("f")
            for c in range(int(factor)):
                part = array.array("f", co)
                for i in range(0, len(part), 2):
                    part[i] += c * span
                out.extend(part)
            m = len(out) // 2
        kp.clear()
        kp.add(m)
        kp.foreach_set("co", out)
        kp.foreach_set("interpolation", [1] * m)  # LINEAR, as in the take
        fc.update()


def clamp_to_sliders(obj):
    """The capture has a few values above 1.0 (Blender clamps them on playback): clamp them, so
    the take starts inside the shape keys' ranges."""
    kbs = obj.data.shape_keys.key_blocks
    fixed = 0
    for fc in fcurves(obj):
        kb = kbs[fc.data_path.split('"')[1]]
        kp = fc.keyframe_points
        co = array.array("f", bytes(8 * len(kp)))
        kp.foreach_get("co", co)
        for i in range(1, len(co), 2):
            c = min(max(co[i], kb.slider_min), kb.slider_max)
            if c != co[i]:
                co[i] = c
                fixed += 1
        kp.foreach_set("co", co)
        fc.update()
    return fixed


def deselect_all(obj):
    for fc in fcurves(obj):
        n = len(fc.keyframe_points)
        fc.keyframe_points.foreach_set("select_control_point", [False] * n)
        fc.keyframe_points.foreach_set("select_left_handle", [False] * n)
        fc.keyframe_points.foreach_set("select_right_handle", [False] * n)


def prepare(obj):
    scene = bpy.context.scene
    scene.mien.window = 24
    scene.mien.enabled = True
    t = time.perf_counter()
    s = sessions.get_session()
    t_build = time.perf_counter() - t
    t = time.perf_counter()
    s.model.requirements_load_file(args.requirements)
    t_load = time.perf_counter() - t
    before = len(s.model.check().get("violations", []))
    t = time.perf_counter()
    try:
        if before == 0:
            raise engine.MienError("mien_solve", 0, "nothing to repair: the take meets every requirement")
        edit = s.model.solve(engine.CHOICE_BEST, 0)
        changes = s.apply_edit(edit)
    except engine.MienError as e:
        print("  repair of the whole take failed: %s" % e.message)
        changes = {}
    t_repair = time.perf_counter() - t
    after = s.model.check().get("violations", [])
    after = [v for v in after if v.get("kind") != "slider_range"]
    print("  session built in %.0f ms, requirements loaded in %.0f ms, %d violations, repair of "
          "%d keys in %.0f ms, %d requirement violations left" % (
              1000 * t_build, 1000 * t_load, before, len(changes), 1000 * t_repair, len(after)))
    return s


def drag(obj, s, grabbed, moves, label):
    """grabbed: [(channel name, key index)]; moved by a common offset per move."""
    deselect_all(obj)
    kps = []
    for ch, idx in grabbed:
        fc = compat.find_fcurve(obj.data.shape_keys, 'key_blocks["%s"].value' % ch)
        k = fc.keyframe_points[idx]
        k.select_control_point = True
        kps.append((k, tuple(k.co), tuple(k.handle_left), tuple(k.handle_right)))
    bpy.context.view_layer.update()
    s.timings.clear()
    engine_times.clear()
    handler_times.clear()
    handler_engine.clear()
    python = []
    handler = []
    total = []
    for m in range(1, moves + 1):
        # up and down by up to 0.4 and sideways by up to 3 frames: past the feasible range
        dv = 0.4 * ((m % 40) / 20.0 if (m % 40) < 20 else (40 - m % 40) / 20.0)
        dt = float(((m // 7) % 7) - 3)
        for k, co, hl, hr in kps:
            k.co = (co[0] + dt, co[1] + dv)
            k.handle_left = (hl[0] + dt, hl[1] + dv)
            k.handle_right = (hr[0] + dt, hr[1] + dv)
        n0 = len(handler_times)
        t = time.perf_counter()
        bpy.context.view_layer.update()
        total.append(time.perf_counter() - t)
        if len(handler_times) > n0:
            handler.append(sum(handler_times[n0:]))  # every handler call this move caused
            python.append(handler[-1] - sum(handler_engine[n0:]))
    t = time.perf_counter()
    s.finish_transform()  # what the timer does once the transform's operator is registered
    t_commit = time.perf_counter() - t
    first = 1000 * handler[0] if handler else 0.0
    handler = handler[1:]  # the first move starts the edit (reads every channel once): apart
    ms = [1000 * x for x in handler]
    em = [1000 * x for x in engine_times[1:]] or [0.0]
    py = [1000 * x for x in python[1:]]
    print("  %-34s first move (starts the edit) %.1f ms, commit after the confirm %.1f ms" % (
        "", first, 1000 * t_commit))
    if py:
        print("  %-34s Python part (handler minus engine) per move: median %.2f ms, p95 %.2f ms, "
              "max %.2f ms" % ("", statistics.median(py), pct(py, 95), max(py)))
    print("  %-34s engine (mien_drag_update) per move: median %.2f ms, p95 %.2f ms, max %.2f ms" % (
        "", statistics.median(em), pct(em, 95), max(em)))
    print("  %-34s moves %4d  Mien per move: median %.2f ms, p95 %.2f ms, max %.2f ms "
          "(update incl. Blender: median %.2f ms)" % (
              label, len(ms), statistics.median(ms), pct(ms, 95), max(ms),
              1000 * statistics.median(total)))
    return statistics.median(ms), pct(ms, 95)


def bench(label, factor=1):
    bpy.ops.wm.open_mainfile(filepath=args.blend)
    sessions.drop_sessions()
    obj = bpy.data.objects["LLF_Face"]
    bpy.context.view_layer.objects.active = obj
    if factor != 1:
        resize_take(obj, factor)
    fixed = clamp_to_sliders(obj)
    n = len(fcurves(obj)[0].keyframe_points)
    print("%s: %d channels, %d keys per channel (%d values clamped into the slider range)" % (
        label, len(fcurves(obj)), n, fixed))
    s = prepare(obj)
    mid = n // 2
    r1 = drag(obj, s, [("JawOpen", mid)], args.moves, "one key (JawOpen)")
    r2 = drag(obj, s, [("EyeBlinkLeft", mid - 40), ("EyeBlinkRight", mid - 40),
                       ("MouthSmileLeft", mid + 30), ("MouthSmileRight", mid + 30),
                       ("JawOpen", mid + 60)], args.moves, "five keys in five channels")
    return r1, r2


takes = {"full": ("full take", 1), "half": ("half take", 0.5),
         "long": ("take x%d" % args.long, args.long)}
results = [(label, bench(label, f)) for k, (label, f) in takes.items()
           if not args.only or args.only == k]
if PROFILE is not None:
    import pstats
    st = pstats.Stats(PROFILE)
    st.sort_stats("tottime").print_stats(18)
    st.print_callers("_farray|foreach_get")
for kind, j in (("one-key", 0), ("five-key", 1)):
    print("RESULT %s Mien per move (whole handler): " % kind + "; ".join(
        "%s median %.2f ms p95 %.2f ms" % (label, r[j][0], r[j][1]) for label, r in results))
