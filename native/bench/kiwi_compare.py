#!/usr/bin/python3
"""The same drag on the same constraint system in kiwisolver (Cassowary) and in libmien, both
driven from Python: what an add-on built on a general linear solver would pay per drag.

The system is native/bench/arkit.hpp's take: 52 ARKit channels with N keys each, 3 frames
apart, smooth values; requirements: keys ordered at least one frame apart, values in [0, 1],
speed within +-0.5 per frame between neighbours, and left/right symmetry (paired keys at equal
times with equal values). Cassowary takes it as linear constraints (the speed limit times a
positive duration is linear); libmien as the requirement file below, through its C ABI.

A drag step is one mouse move of a drag of a key in the middle of mouthSmileLeft: in
kiwisolver suggestValue on its edit variables + updateVariables (weak stays hold the other
keys, which is how Cassowary keeps an animation "as it was"); in libmien mien_drag_update
(repair from the good state under the local policy). Both move the key by the same amounts.

Run with Debian's Python, which has python3-kiwisolver:
    /usr/bin/python3 native/bench/kiwi_compare.py --library build/native/libmien.so [--n 200]
"""
import argparse
import importlib.util
import math
import os
import statistics
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))

REQUIREMENTS = """
set = "bench"
source = "physical"

[[requirement]]
name = "slider-range"
scope = "general"
constraint = "v in [0, 1]"

[[requirement]]
name = "speed-limit"
scope = "general"
constraint = "(v1 - v0) / (t1 - t0) in [-0.5/f, 0.5/f]"
"""

SYMMETRY = """
[[requirement]]
name = "symmetry-{left}"
scope = "coupled"
channels = ["{left}", "{right}"]
symmetric = true
"""


def load_engine(library):
    """addon/mien/engine.py is plain ctypes; load it without the add-on package (bpy)."""
    os.environ["MIEN_LIBRARY"] = os.path.abspath(library)
    spec = importlib.util.spec_from_file_location("mien_engine", os.path.join(ROOT, "addon", "mien", "engine.py"))
    engine = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(engine)
    if not engine.load():
        sys.exit("kiwi_compare: cannot load libmien: %s" % engine.load_error())
    return engine


def arkit_names():
    with open(os.path.join(HERE, "arkit.hpp")) as f:
        text = f.read()
    body = text[text.index("kArkit = {") + len("kArkit = {"):text.index("};", text.index("kArkit = {"))]
    return [s.strip().strip('"') for s in body.replace("\n", " ").split(",") if s.strip()]


def make_take(n):
    """Times and values per channel, as arkit.hpp's make_take (left = right)."""
    names = arkit_names()
    pairs = [(names.index(a), names.index(a[:-4] + "Right")) for a in names
             if a.endswith("Left") and a[:-4] + "Right" in names]
    phase = [0.37 * i for i in range(len(names))]
    for left, right in pairs:
        phase[right] = phase[left]
    times = [3.0 * j for j in range(n)]
    values = [[round((0.5 + 0.4 * math.sin(0.3 * j + phase[i])) * 1e4) / 1e4 for j in range(n)]
              for i in range(len(names))]
    return names, pairs, times, values


def moves(v0, steps):
    """The drag's mouse moves: up and down around the start value (both engines get these)."""
    return [v0 + 0.05 + 0.001 * (k % 7) for k in range(steps)]


def run_mien(engine, n, steps):
    names, pairs, times, values = make_take(n)
    t0 = time.perf_counter()
    model = engine.Model(time_min=-10.0, time_max=3.0 * n + 10.0)
    channels = []
    for i, name in enumerate(names):
        c = model.channel_add(name, 0.0, 1.0, 0.0)
        model.channel_set_cps(c, times, values[i])
        channels.append(c)
    text = REQUIREMENTS + "".join(SYMMETRY.format(left=names[a], right=names[b]) for a, b in pairs)
    model.requirements_load_string(text, "kiwi_compare.toml")
    model.propagate()
    build = time.perf_counter() - t0

    smile = channels[names.index("mouthSmileLeft")]
    ids, _, vals = model.channel_get_cps(smile)
    j = n // 2
    cp, v0 = ids[j], vals[j]
    step_times, begin_times = [], []
    for target in moves(v0, steps):
        a = time.perf_counter()
        edit = model.drag_begin([cp], flags=engine.BLOCK_LOCAL, window=6.0)
        b = time.perf_counter()
        edit.update([times[j]], [target])
        c = time.perf_counter()
        edit.cancel()
        begin_times.append(b - a)
        step_times.append(c - b)
    # One edit held over many moves, as during a real drag (begin once, update per move).
    edit = model.drag_begin([cp], flags=engine.BLOCK_LOCAL, window=6.0)
    held = []
    for target in moves(v0, steps):
        a = time.perf_counter()
        edit.update([times[j]], [target])
        held.append(time.perf_counter() - a)
    return {"build": build, "begin": statistics.median(begin_times), "update": statistics.median(step_times),
            "held_update": statistics.median(held), "variables": 2 * n * len(names)}


def run_kiwi(n, steps):
    import kiwisolver as kiwi
    names, pairs, times, values = make_take(n)
    t0 = time.perf_counter()
    solver = kiwi.Solver()
    tv = [[kiwi.Variable("t%d_%d" % (i, j)) for j in range(n)] for i in range(len(names))]
    vv = [[kiwi.Variable("v%d_%d" % (i, j)) for j in range(n)] for i in range(len(names))]
    for i in range(len(names)):
        for j in range(n):
            t, v = tv[i][j], vv[i][j]
            solver.addConstraint(v >= 0)
            solver.addConstraint(v <= 1)
            solver.addConstraint((t == times[j]) | "weak")  # stays: keep the animation as it was
            solver.addConstraint((v == values[i][j]) | "weak")
            if j:
                dt, dv = t - tv[i][j - 1], v - vv[i][j - 1]
                solver.addConstraint(dt >= 1)
                solver.addConstraint(dv <= 0.5 * dt)
                solver.addConstraint(dv >= -0.5 * dt)
    for a, b in pairs:
        for j in range(n):
            solver.addConstraint(tv[a][j] == tv[b][j])
            solver.addConstraint(vv[a][j] == vv[b][j])
    solver.updateVariables()
    build = time.perf_counter() - t0

    i, j = names.index("mouthSmileLeft"), n // 2
    v = vv[i][j]
    v0 = values[i][j]
    a = time.perf_counter()
    solver.addEditVariable(v, "strong")
    begin = time.perf_counter() - a
    step_times = []
    for target in moves(v0, steps):
        a = time.perf_counter()
        solver.suggestValue(v, target)
        solver.updateVariables()
        step_times.append(time.perf_counter() - a)
    ok = abs(v.value() - moves(v0, steps)[-1]) < 1e-6
    return {"build": build, "begin": begin, "update": statistics.median(step_times), "moved": ok}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--library", default=os.path.join(ROOT, "build", "native", "libmien.so"))
    ap.add_argument("--n", type=int, default=200, help="keys per channel (default 200)")
    ap.add_argument("--steps", type=int, default=200, help="mouse moves per drag (default 200)")
    ap.add_argument("--skip-kiwi", action="store_true")
    args = ap.parse_args()
    engine = load_engine(args.library)
    m = run_mien(engine, args.n, args.steps)
    print("52 channels x %d keys (%d variables), %d drag steps" % (args.n, m["variables"], args.steps))
    print("libmien    build+propagate %9.3f s   drag begin %8.3f ms   drag step (begin+update) %8.3f ms"
          "   update in a held drag %8.3f ms"
          % (m["build"], 1e3 * m["begin"], 1e3 * (m["begin"] + m["update"]), 1e3 * m["held_update"]))
    if args.skip_kiwi:
        return
    k = run_kiwi(args.n, args.steps)
    print("kiwisolver build           %9.3f s   addEditVariable %8.3f ms   drag step (suggest+update) %8.3f ms%s"
          % (k["build"], 1e3 * k["begin"], 1e3 * k["update"], "" if k["moved"] else "   (key did not follow!)"))
    print("ratio      build %.0fx faster, drag step %.1fx faster (begin+update), %.1fx (held drag)"
          % (k["build"] / m["build"], k["update"] / (m["begin"] + m["update"]), k["update"] / m["held_update"]))


if __name__ == "__main__":
    main()
