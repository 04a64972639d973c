#!/usr/bin/python3
"""Copy and paste, scaling and repetition (paper 3.6) on a real take, through the C ABI from
Python as the add-on calls them: a blink and a smile copied from a small model and pasted into
the Live Link Face take (52 channels, a key every frame, overwriting the pasted span); a fit
scale x1.5 of the pasted keys to its boundary; their feasible factor range; one live preview
of a modal drag of them (the mean of 20, x1.025 to x1.5) and taking the drag back; blinks
repeated every 2-6 s over the take's length on an empty 52-channel model, and over the take
itself, each blink replacing the take's eye keys in its span. Each figure is the median of
`--runs` fresh models (min and max beside it).

    /usr/bin/python3 native/bench/selection_bench.py --library build/native/libmien.so
"""
import argparse
import csv
import importlib.util
import os
import statistics
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
TAKE = os.path.join(os.path.dirname(ROOT), "shared", "data", "livelinkface", "facial.csv")
EXPRESSIONS = os.path.join(ROOT, "expressions")


def load_engine(library):
    spec = importlib.util.spec_from_file_location("engine", os.path.join(ROOT, "addon", "mien", "engine.py"))
    engine = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(engine)
    if not engine.load(library):
        raise SystemExit(engine.load_error())
    return engine


def read_take(path):
    """(names, rows): the 52 blendshape columns of the tracked rows."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0][2:54], [r for r in rows[1:] if r[1] != "0"]


def take_model(engine, names, rows):
    m = engine.Model(fps=30)
    frames = [float(i + 1) for i in range(len(rows))]
    for j, name in enumerate(names):
        c = m.channel_add(name, 0.0, 1.1, 0.0)
        m.channel_set_cps(c, frames, [min(1.1, max(0.0, float(r[2 + j]))) for r in rows])
    m.expressions_load(EXPRESSIONS)
    return m


def clip(engine):
    m = engine.Model(fps=30)
    for n in ("eyeBlinkLeft", "eyeBlinkRight", "mouthSmileLeft", "mouthSmileRight"):
        m.channel_add(n, 0.0, 1.0, 0.0)
    m.expressions_load(EXPRESSIONS)
    m.expression_insert("blink", 10)
    m.expression_insert("smile", 30)
    return m.selection_copy([cp for a in m.actions()["actions"] for cp in a["cps"]])


def timed(fn):
    t = time.perf_counter()
    fn()
    return time.perf_counter() - t


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--library", default=os.path.join(ROOT, "build", "native", "libmien.so"))
    ap.add_argument("--runs", type=int, default=7)
    args = ap.parse_args()
    engine = load_engine(args.library)
    names, rows = read_take(TAKE)
    c = clip(engine)
    figures = {"paste": [], "fit scale": [], "factor range": [], "preview": [], "preview end": [],
               "repeat": [], "repeat on take": []}
    for k in range(args.runs):
        m = take_model(engine, names, rows)
        figures["paste"].append(timed(lambda: m.selection_paste(c, 300 + 100 * k)))
        cps = [cp for ch in m.selection_paste(c, 1200)["channels"] for cp in ch["cps"]]
        flags = engine.SCALE_STOP_AT_BOUNDARY | engine.SCALE_FIT
        figures["factor range"].append(timed(lambda: m.selection_scale_range(cps, 1200.0)))
        # A modal drag: 20 live previews from x1.025 to x1.5, each from the state before the drag.
        factors = [1 + 0.025 * i for i in range(1, 21)]
        drag = timed(lambda: [m.selection_scale_preview(cps, f, 1200.0, 1.0, 0.0, flags) for f in factors])
        figures["preview"].append(drag / len(factors))
        figures["preview end"].append(timed(lambda: m.selection_scale_preview_end(False)))
        figures["fit scale"].append(timed(lambda: m.selection_scale(cps, 1.5, 1200.0, 1.0, 0.0, flags)))
        m.close()
        m = take_model(engine, names, rows)
        figures["repeat on take"].append(timed(lambda: m.expression_repeat(
            "blink", 1, len(rows), 60, 180, engine.CHOICE_RANDOM, k, replace_keys=True)))
        m.close()
        e = engine.Model(fps=30)
        for n in names:
            e.channel_add(n, 0.0, 1.0, 0.0)
        e.expressions_load(EXPRESSIONS)
        figures["repeat"].append(timed(lambda: e.expression_repeat(
            "blink", 1, len(rows), 60, 180, engine.CHOICE_RANDOM, k)))
        e.close()
    print("take: 52 x %d keys; %d runs" % (len(rows), args.runs))
    for name, ts in figures.items():
        print("%-13s median %6.2f ms  (min %.2f, max %.2f)" % (
            name, 1000 * statistics.median(ts), 1000 * min(ts), 1000 * max(ts)))


if __name__ == "__main__":
    main()
