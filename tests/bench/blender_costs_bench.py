"""What Mien adds to everything around a drag, in real Blender, on long Live Link Face takes.

  blender -b --factory-startup --python tests/bench/blender_costs_bench.py -- \
      [--addon DIR] [--takes long,x4] [--repeat 3]

Takes: "one" is the facial capture as it is (52 x 1913 keys, 64 s); "long" is the two real
captures one after the other (facial_30fps.blend, then apfel_30fps.blend one second later: 52
channels, 3804 keys each, 129 s); "4029" is "long" with the facial capture's first 225 keys
after it, one second later again (52 x 4029 keys, the key count of a 134 s take at 30 Hz,
137 s here for the tracking gaps); "x4" is the facial take repeated four times (52 x 7652
keys). All get the requirements of
examples/requirements/livelinkface-take.toml and are repaired first. Measured, as Mien's own
handler time (the depsgraph, undo and redo handlers and the session use right after, where a
dropped session is built again):
  enforcement on      the first session (no state on the Key yet), switched off and on again,
                      and on after the file is opened (the sessions dropped, the take's
                      requirements saved on the Key); apart, what each build leaves to
                      Blender's idle moments (its timer, run here as Blender would until it
                      is done): its time in all and its longest call, the longest pause
  drag                its first mouse move, the median of the further moves, the commit once
                      the transform is confirmed (what the commit timer does)
  delete / insert     ten keys deleted in one update, ten inserted (per key); then one key
                      deleted in an update of its own, and one inserted
  undo / redo         Ctrl+Z and Ctrl+Shift+Z of that drag, of that delete and of withdrawing
                      the requirement set (bpy.ops.ed.undo with the steps pushed as Blender's
                      UI pushes them); Blender's own part is the operator's time minus Mien's
--addon picks the add-on folder to measure (another checkout's, to compare old and new in one
series with the same libmien: MIEN_LIBRARY).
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
DATA = os.path.join(ROOT, "..", "shared", "data", "livelinkface")
argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
ap = argparse.ArgumentParser()
ap.add_argument("--addon", default=os.path.join(ROOT, "addon"))
ap.add_argument("--data", default=DATA)
ap.add_argument("--requirements", default=os.path.join(ROOT, "examples", "requirements",
                                                       "livelinkface-take.toml"))
ap.add_argument("--takes", default="long,x4")
ap.add_argument("--repeat", type=int, default=3, help="undo/redo rounds per take")
ap.add_argument("--profile", action="store_true", help="print where undo and redo spend their time")
args = ap.parse_args(argv)
SET_NAME = "livelinkface-take"  # the requirement set of --requirements, withdrawn and undone
sys.path.insert(0, os.path.abspath(args.addon))

import mien  # noqa: E402
from mien import compat, engine, handlers, sessions  # noqa: E402

if not hasattr(bpy.types.Scene, "mien"):
    mien.register()
if not engine.available():
    print("bench: " + engine.load_error())
    sys.exit(2)

# ---------------------------------------------------------------------- Mien's handler time
mien_time = [0.0]
mien_cpu = [0.0]  # the same, CPU time of Blender's main thread (the machine is shared)


def _timed(fn):
    @bpy.app.handlers.persistent  # stays registered across open_mainfile, like Mien's own
    def wrapper(*a):
        c, t = time.thread_time(), time.perf_counter()  # the CPU clock outside the wall interval
        try:
            return fn(*a)
        finally:
            mien_time[0] += time.perf_counter() - t
            mien_cpu[0] += time.thread_time() - c  # read after the wall clock, as above
    return wrapper


for name, fn in handlers.HANDLERS:
    lst = getattr(bpy.app.handlers, name)
    lst[lst.index(fn)] = _timed(fn)


def mien_part(action):
    """(Mien's seconds, wall seconds) of action() followed by the session's next use."""
    mien_time[0] = mien_cpu[0] = 0.0
    t = time.perf_counter()
    action()
    wall = time.perf_counter() - t
    c, t = time.thread_time(), time.perf_counter()  # the CPU clock outside the wall interval
    sessions.get_session()  # the panel's first draw after undo: a dropped session is built here
    use = time.perf_counter() - t
    cpu_times.append(mien_cpu[0] + time.thread_time() - c)
    return mien_time[0] + use, wall + use


cpu_times = []  # CPU seconds of each timed step, in the order measured (printed as CPU)


def update():
    bpy.context.view_layer.update()


# ---------------------------------------------------------------------- takes
def fcurves(obj):
    return {fc.data_path: fc for fc in compat.key_fcurves(obj.data.shape_keys)}


def read_co(fc):
    co = array.array("f", bytes(8 * len(fc.keyframe_points)))
    fc.keyframe_points.foreach_get("co", co)
    return co


def set_keys(fc, co):
    kp = fc.keyframe_points
    kp.clear()
    kp.add(len(co) // 2)
    kp.foreach_set("co", co)
    kp.foreach_set("interpolation", [1] * (len(co) // 2))  # LINEAR, as in the takes
    fc.update()


def build_take(kind):
    bpy.ops.wm.open_mainfile(filepath=os.path.join(args.data, "facial_30fps.blend"))
    sessions.drop_sessions()
    obj = bpy.data.objects["LLF_Face"]
    bpy.context.view_layer.objects.active = obj
    joined = kind in ("long", "4029")
    if joined:
        with bpy.data.libraries.load(os.path.join(args.data, "apfel_30fps.blend")) as (src, dst):
            dst.objects = ["LLF_Face"]
        other = fcurves(dst.objects[0])
    for path, fc in fcurves(obj).items():
        co = read_co(fc)
        out = array.array("f", co)
        parts = [read_co(other[path])] if joined else [co] * 3 if kind == "x4" else []
        if kind == "4029":
            parts.append(co[:2 * (4029 - len(co) // 2 - len(parts[0]) // 2)])
        gap = 31.0 if joined else 1.0  # from the last key: a second after its next frame, or that frame
        for part in parts:
            base = part[0] - (out[-2] + gap)
            out.extend(x - base if i % 2 == 0 else x for i, x in enumerate(part))
        kbs = obj.data.shape_keys.key_blocks
        kb = kbs[path.split('"')[1]]
        for i in range(1, len(out), 2):  # the captures' few values above 1.0 into the slider range
            out[i] = min(max(out[i], kb.slider_min), kb.slider_max)
        set_keys(fc, out)
    if joined:
        bpy.data.objects.remove(dst.objects[0])
    deselect_all(obj)
    return obj


def deselect_all(obj):
    for fc in fcurves(obj).values():
        n = len(fc.keyframe_points)
        for prop in ("select_control_point", "select_left_handle", "select_right_handle"):
            fc.keyframe_points.foreach_set(prop, [False] * n)


def ms(x):
    return "%.1f" % (1000 * x)


# ---------------------------------------------------------------------- steps
def enforcement_on(obj):
    scene = bpy.context.scene
    scene.mien.window = 24
    # the process's CPU clock: a build's engine part runs on a thread of its own (nothing else
    # runs in a background Blender meanwhile); read outside the wall interval
    c, t = time.process_time(), time.perf_counter()
    scene.mien.enabled = True
    first = time.perf_counter() - t
    cpu_times.append(time.process_time() - c)
    idle[:] = [run_idle_timers()]
    s = sessions.get_session()
    s.model.requirements_load_file(args.requirements)
    edit = s.model.solve(engine.CHOICE_BEST, 0)
    s.apply_edit(edit)
    s = edit = None  # opening a file leaves nothing of its sessions: the engine frees their models
    times = [first]
    for reopened in (False, True):
        scene.mien.enabled = False
        if reopened:
            sessions.drop_sessions()  # what opening the file does (handlers.on_load_post)
        prof = _profiler()
        c, t = time.process_time(), time.perf_counter()  # as above
        if prof:
            prof.runcall(setattr, scene.mien, "enabled", True)
        else:
            scene.mien.enabled = True
        times.append(time.perf_counter() - t)
        cpu_times.append(time.process_time() - c)
        _print_profile(prof, "tottime", 20)
        idle.append(run_idle_timers())
    return times


idle = []  # (seconds, longest call) of the timer each switching on leaves for Blender's idle moments


def run_idle_timers():
    """Run what a build leaves to the timer that Blender calls at its idle moments (a script in
    the background has no event loop to call it), as the events after the switch would, until
    it says nothing is left: (its time in all, apart from the switch's; its longest call, the
    longest pause an idle moment makes)."""
    total = longest = 0.0
    finish = getattr(sessions, "_finish_builds", None)  # None in an add-on that leaves nothing
    if finish is not None and bpy.app.timers.is_registered(finish):
        bpy.app.timers.unregister(finish)
        again = 0.0
        while again is not None:
            t = time.perf_counter()
            again = finish()
            step = time.perf_counter() - t
            total += step
            longest = max(longest, step)
    return total, longest


def _profiler():
    if not args.profile:
        return None
    import cProfile
    return cProfile.Profile()


def _print_profile(prof, order, lines):
    if prof is not None:
        import pstats
        pstats.Stats(prof).sort_stats(order).print_stats(lines)


def drag(obj, channel, index, moves=40):
    deselect_all(obj)
    fc = fcurves(obj)['key_blocks["%s"].value' % channel]
    k = fc.keyframe_points[index]
    k.select_control_point = True
    co, hl, hr = tuple(k.co), tuple(k.handle_left), tuple(k.handle_right)
    update()
    per = []
    prof = None
    if args.profile:
        import cProfile
        prof = cProfile.Profile()
    for m in range(1, moves + 1):
        dv = 0.01 * m
        k.co = (co[0], co[1] + dv)
        k.handle_left = (hl[0], hl[1] + dv)
        k.handle_right = (hr[0], hr[1] + dv)
        mien_time[0] = mien_cpu[0] = 0.0
        prof.runcall(update) if prof and m == 1 else update()
        per.append(mien_time[0])
        if m == 1:
            cpu_times.append(mien_cpu[0])
    # the commit once the transform is confirmed, as the timer makes it (handlers._poll_pending)
    s = sessions.get_session()
    c, t = time.thread_time(), time.perf_counter()  # the CPU clock outside the wall interval
    prof.runcall(s.commit_pending, True) if prof else s.commit_pending(True)
    commit = time.perf_counter() - t
    cpu_times.append(time.thread_time() - c)
    if prof is not None:
        import pstats
        pstats.Stats(prof).sort_stats("tottime").print_stats(15)
    return per[0], statistics.median(per[1:]), commit


def delete_keys(obj, channel, frames):
    fc = fcurves(obj)['key_blocks["%s"].value' % channel]
    kp = fc.keyframe_points
    for f in sorted(frames, reverse=True):
        j = next(j for j, k in enumerate(kp) if k.co[0] == f)
        kp.remove(kp[j], fast=True)
    mien_time[0] = 0.0
    prof = _profiler()
    prof.runcall(update) if prof else update()
    _print_profile(prof, "cumulative", 25)
    return mien_time[0] / len(frames)


def insert_keys(obj, channel, frames):
    kb = obj.data.shape_keys.key_blocks[channel]
    for f in frames:
        kb.value = 0.1
        kb.keyframe_insert("value", frame=f)
    mien_time[0] = 0.0
    update()
    return mien_time[0] / len(frames)


def undo_redo(rounds):
    out = {"undo": [], "redo": [], "undo_wall": [], "redo_wall": []}
    prof = None
    if args.profile:
        import cProfile
        prof = cProfile.Profile()
    for _ in range(rounds):
        for what, op in (("undo", bpy.ops.ed.undo), ("redo", bpy.ops.ed.redo)):
            mien_s, wall = prof.runcall(mien_part, op) if prof else mien_part(op)
            update()
            out[what].append(mien_s)
            out[what + "_wall"].append(wall)
    if prof is not None:
        import pstats
        pstats.Stats(prof).sort_stats("cumtime").print_stats(25)
    return out


def bench(kind):
    obj = build_take(kind)
    n = len(next(iter(fcurves(obj).values())).keyframe_points)
    first_on, again_on, reopened_on = enforcement_on(obj)
    print("%s: 52 x %d keys; enforcement on %s ms, off and on again %s ms, on after the file "
          "is opened (its requirements on the Key) %s ms; then at idle moments %s ms, the longest "
          "pause %s ms" % (kind, n, ms(first_on), ms(again_on), ms(reopened_on),
                           " / ".join(ms(x) for x, _ in idle), " / ".join(ms(x) for _, x in idle)),
          flush=True)
    bpy.ops.ed.undo_push(message="ready")
    first, move, commit = drag(obj, "JawOpen", n // 2)
    bpy.ops.ed.undo_push(message="Move Keyframes")
    print("  drag: first move %s ms, further moves median %s ms, commit %s ms"
          % (ms(first), ms(move), ms(commit)), flush=True)
    u = undo_redo(args.repeat)
    print("  undo of the drag: Mien %s ms (whole undo %s ms); redo: Mien %s ms (whole %s ms)" % (
        "/".join(ms(x) for x in u["undo"]), "/".join(ms(x) for x in u["undo_wall"]),
        "/".join(ms(x) for x in u["redo"]), "/".join(ms(x) for x in u["redo_wall"])), flush=True)
    frames = [float(int(n // 3 + 25 * j)) for j in range(10)]
    per_del = delete_keys(obj, "MouthSmileLeft", frames)
    bpy.ops.ed.undo_push(message="Delete Keyframes")
    d = undo_redo(args.repeat)
    per_ins = insert_keys(obj, "MouthSmileLeft", frames)
    bpy.ops.ed.undo_push(message="Insert Keyframes")
    print("  delete 10 keys: %s ms per key; insert 10: %s ms per key" % (ms(per_del), ms(per_ins)))
    one = [float(int(n // 3 + 12))]  # between two of those ten
    del_one = delete_keys(obj, "MouthSmileLeft", one)
    ins_one = insert_keys(obj, "MouthSmileLeft", one)
    print("  delete one key: %s ms; insert one: %s ms" % (ms(del_one), ms(ins_one)))
    print("  undo of the delete: Mien %s ms (whole undo %s ms); redo: Mien %s ms (whole %s ms)" % (
        "/".join(ms(x) for x in d["undo"]), "/".join(ms(x) for x in d["undo_wall"]),
        "/".join(ms(x) for x in d["redo"]), "/".join(ms(x) for x in d["redo_wall"])), flush=True)
    s = sessions.get_session()  # what the Pose Requirement Set operator does: withdraw the set
    s.model.set_posed(SET_NAME, False)
    s.model_changed()
    bpy.ops.ed.undo_push(message="Pose Requirement Set")
    w = undo_redo(args.repeat)
    print("  undo of withdrawing the set: Mien %s ms (whole undo %s ms); redo: Mien %s ms (whole %s ms)" % (
        "/".join(ms(x) for x in w["undo"]), "/".join(ms(x) for x in w["undo_wall"]),
        "/".join(ms(x) for x in w["redo"]), "/".join(ms(x) for x in w["redo_wall"])), flush=True)
    print("RESULT %s on %s %s reopened-on %s idle %s idle-pause %s first-move %s move %s commit %s delete/key %s "
          "insert/key %s delete-one %s insert-one %s undo %s redo %s undo-delete %s redo-delete %s undo-withdraw %s redo-withdraw %s" % (
              kind, ms(first_on), ms(again_on), ms(reopened_on), "/".join(ms(x) for x, _ in idle),
              "/".join(ms(x) for _, x in idle), ms(first), ms(move), ms(commit), ms(per_del),
              ms(per_ins), ms(del_one), ms(ins_one), ms(statistics.median(u["undo"])), ms(statistics.median(u["redo"])),
              ms(statistics.median(d["undo"])), ms(statistics.median(d["redo"])),
              ms(statistics.median(w["undo"])), ms(statistics.median(w["redo"]))), flush=True)


print("add-on: %s, library: %s" % (os.path.dirname(mien.__file__), engine.library_path()))
for kind in args.takes.split(","):
    del cpu_times[:]
    bench(kind)
    # on x3 (first, again, reopened), first move, commit, then undo/redo of the drag and the delete
    print("CPU %s %s" % (kind, " ".join(ms(x) for x in cpu_times)), flush=True)
