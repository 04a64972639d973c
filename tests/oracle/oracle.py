"""An outside oracle for the engine's drags: random models whose requirements are linear in the
keys' values (value ranges, differences, speeds over fixed times, ratios of values that are not
negative), solved exactly by linear programming (SciPy's HiGHS), and compared with what the C
ABI answers for the same drags.

Per drag of one key's value, under a random blocking policy (Keep Timing always, so speeds are
linear), with the other keys held or free as the policy says:
- the band: the engine's (mien_drag_feasible) against the exact one (the LP's min and max of
  the grabbed value), wider by more than a grid step or not containing it;
- dead ends: a target inside the exact band that the engine refuses (and why: `reason`);
- the band's edge: a target on the engine's band edge that it refuses;
- the nearest position: a drag past the band with stop-at-boundary, how far short of the exact
  edge it stops;
- two keys of different channels dragged at once, each inside its own exact band: accepted
  exactly when the LP has a repair with both there (a refusal where it has one is a dead end),
  and a refusal names a non-empty, minimal set of requirements that has no repair (the LP with
  only them has none; without any one of them it has one);
- every accepted result meets every requirement.

Run as a script for the counts (`python3 oracle.py LIBRARY --drags 10000`); the tests in
test_oracle.py run fewer drags and assert what the engine guarantees.
"""
import argparse
import collections
import importlib.util
import os
import random
import sys
import time

import numpy
from scipy.optimize import linprog

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
GRID = 1e-4          # the engine's default value grid
TOL = GRID + 1e-7    # one grid step, and float rounding
GRID_SLACK_STEPS = 5  # how far inside a continuous optimum the grid's nearest solution may lie


def load_engine(library):
    """addon/mien/engine.py is plain ctypes; loaded without the add-on package (bpy)."""
    os.environ["MIEN_LIBRARY"] = os.path.abspath(library)
    spec = importlib.util.spec_from_file_location("mien_engine", os.path.join(ROOT, "addon", "mien", "engine.py"))
    engine = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(engine)
    if not engine.load():
        raise RuntimeError("cannot load libmien: %s" % engine.load_error())
    return engine


class Linear:
    """One requirement as rows of A x <= b over the keys' values: coef {key index: a}."""

    def __init__(self, name, rows):
        self.name = name
        self.rows = rows  # [(coef dict, bound)]


class RandomModel:
    """Channels of keys (random frames and values in [0, 1]) and local requirements over them,
    each met by the animation as made, with some slack, so that the animation starts valid."""

    def __init__(self, engine, rng, kinds):
        self.engine = engine
        self.model = engine.Model()
        self.keys = []        # [(cp, channel, time, value)]
        self.by_channel = []  # channel -> [key index]
        for c in range(rng.randint(2, 5)):
            ch = self.model.channel_add("c%d" % c, 0.0, 1.0, 0.0)
            n = rng.randint(3, 12)
            frames = sorted(rng.sample(range(0, 80), n))
            values = [round(rng.uniform(0.05, 0.95), 4) for _ in frames]
            cps = self.model.channel_set_cps(ch, [float(f) for f in frames], values)
            idx = []
            for cp, f, v in zip(cps, frames, values):
                idx.append(len(self.keys))
                self.keys.append((cp, ch, float(f), v))
            self.by_channel.append(idx)
        self.requirements = {}  # engine requirement id -> Linear
        self.speeds = []
        for r in range(rng.randint(2, 10)):
            self._add(rng, rng.choice(kinds), "r%d" % r)

    def value(self, i):
        return self.keys[i][3]

    def _add(self, rng, kind, name):
        E = self.engine
        # a speed or ratio held to one number is a point that values on the grid rarely meet:
        # their intervals are kept wider than the grid, differences and ranges may be exact
        slack = rng.choice((0.02, 0.1, 0.3) if kind in ("speed", "ratio") else (0.0, 0.02, 0.1, 0.3))
        if kind == "range":
            i = rng.randrange(len(self.keys))
            lo, hi = max(0.0, self.value(i) - slack), min(1.0, self.value(i) + slack)
            rows = [({i: 1.0}, hi), ({i: -1.0}, -lo)]
            cps, code = [i], E.LOCAL_VALUE_RANGE
        elif kind == "difference":
            i, j = rng.sample(range(len(self.keys)), 2)
            d = self.value(j) - self.value(i)
            lo, hi = d - slack, d + slack
            rows = [({j: 1.0, i: -1.0}, hi), ({j: -1.0, i: 1.0}, -lo)]
            cps, code = [i, j], E.LOCAL_VALUE_DIFF
        elif kind == "speed":
            chan = rng.choice([c for c in self.by_channel if len(c) >= 2])
            k = rng.randrange(len(chan) - 1)
            i, j = chan[k], chan[k + 1]
            dt = self.keys[j][2] - self.keys[i][2]
            s = (self.value(j) - self.value(i)) / dt
            lo, hi = s - slack / 10, s + slack / 10
            # (vj - vi) / dt in [lo, hi], dt fixed (Keep Timing)
            rows = [({j: 1.0, i: -1.0}, hi * dt), ({j: -1.0, i: 1.0}, -lo * dt)]
            cps, code = [i, j], E.LOCAL_SPEED
        else:  # ratio vj / vi in [lo, hi] with vi, vj >= 0: lo vi <= vj <= hi vi
            i, j = rng.sample(range(len(self.keys)), 2)
            q = self.value(j) / self.value(i)
            lo, hi = max(0.0, q * (1 - slack)), q * (1 + slack)
            rows = [({j: 1.0, i: -hi}, 0.0), ({j: -1.0, i: lo}, 0.0)]
            cps, code = [i, j], E.LOCAL_VALUE_RATIO
        if kind == "speed":
            self.speeds.append(Linear(name, rows))
        rid = self.model.local_add(name, code, [self.keys[k][0] for k in cps], lo, hi,
                                   flags=E.BLOCK_KEEP_TIMING | E.BLOCK_KEEP_VALUES, window=0.0)
        self.requirements[rid] = Linear(name, rows)

    # ---- the policy's freedom, as mien_drag_begin decides it (core/edit.cpp collect_free)
    def free_keys(self, grabbed, flags, window):
        E = self.engine
        t0 = self.keys[grabbed][2]
        free = []
        for i, (_cp, _ch, t, _v) in enumerate(self.keys):
            if i == grabbed:
                continue
            if flags & E.BLOCK_KEEP_VALUES:
                continue
            if flags & E.BLOCK_LEFT_TO_RIGHT and t < t0:
                continue
            if flags & E.BLOCK_LOCAL and abs(t - t0) > window + 1e-9:
                continue
            free.append(i)
        return free

    def lp(self, grabbed, free, objective=0.0, fixed=None, without=(), also=None):
        """The LP over the grabbed key's and the free keys' values, the others held: minimise
        objective * grabbed value (0: feasibility). fixed: the grabbed value, if set; also:
        {key: value} of further keys set. Returns the optimum grabbed value, or None when
        infeasible."""
        also = also or {}
        cols = [grabbed] + [k for k in also if k != grabbed] + [k for k in free if k not in also]
        col = {k: n for n, k in enumerate(cols)}
        A, b = [], []
        for rid, req in self.requirements.items():
            if rid in without:
                continue
            for coef, bound in req.rows:
                row = numpy.zeros(len(cols))
                rhs = bound
                for k, a in coef.items():
                    if k in col:
                        row[col[k]] += a
                    else:
                        rhs -= a * self.value(k)  # a held key: a constant
                if not row.any():
                    if rhs < -1e-9:
                        return None  # held keys alone break it
                    continue
                A.append(row)
                b.append(rhs)
        bounds = [(0.0, 1.0)] * len(cols)
        if fixed is not None:
            bounds[0] = (fixed, fixed)
        for k, v in also.items():
            bounds[col[k]] = (v, v)
        c = numpy.zeros(len(cols))
        c[0] = objective
        res = linprog(c, A_ub=numpy.array(A) if A else None, b_ub=numpy.array(b) if b else None,
                      bounds=bounds, method="highs")
        if res.status != 0:
            return None
        return res.x[0]

    def exact_band(self, grabbed, free):
        lo = self.lp(grabbed, free, 1.0)
        hi = self.lp(grabbed, free, -1.0)
        return lo, hi


POLICIES = ("none", "local", "left_to_right", "keep_values")


def policy_flags(engine, name, rng):
    E = engine
    base = E.BLOCK_KEEP_TIMING
    if name == "local":
        return base | E.BLOCK_LOCAL, float(rng.choice((6, 12, 24)))
    if name == "left_to_right":
        return base | E.BLOCK_LEFT_TO_RIGHT, 24.0
    if name == "keep_values":
        return base | E.BLOCK_KEEP_VALUES, 24.0
    return base, 24.0


def _attempt(engine, counts, edit, times, values, flags=0):
    """(accepted, reached, changes, conflict) of one drag update; refusals counted by reason."""
    counts["updates"] += 1
    try:
        reached = edit.update(times, values, flags)
        return True, reached, edit.changes(), None
    except engine.ConflictError as e:
        counts["refused_" + str(e.conflict.get("reason"))] += 1
        return False, 0.0, {}, e.conflict


def one_drag(engine, m, rng, policy, counts, examples):
    E = engine
    g = rng.randrange(len(m.keys))
    cp, _ch, t, v0 = m.keys[g]
    flags, window = policy_flags(engine, policy, rng)
    free = m.free_keys(g, flags, window)
    lo, hi = m.exact_band(g, free)
    counts["drags"] += 1
    if lo is None or hi is None:
        counts["lp_infeasible_start"] += 1  # the start itself breaks a held requirement
        return
    edit = m.model.drag_begin([cp], flags, window)
    try:
        tmin, tmax, vmin, vmax = edit.feasible()[0]
        # the band: sound (holds the exact one) and tight (no wider than a grid step)
        # an exact end between grid points that a ratio binds may only be met a few steps in:
        # the engine is sound on the grid, the LP is continuous
        short = max(vmin - lo, hi - vmax)
        if short > TOL:
            steps = int(round(short / GRID))
            counts["band_narrower"] += 1
            counts["band_narrower_max_steps"] = max(counts["band_narrower_max_steps"], steps)
            if steps > GRID_SLACK_STEPS:
                counts["band_unsound"] += 1
                examples["band_unsound"].append((policy, lo, hi, vmin, vmax))
        # the grabbed key's own time is free (only the others' are kept): where a speed binds
        # it, the value band is wider than the fixed-time LP's, rightly
        speed_on_grabbed = any(g in coef for req in m.speeds for coef, _b in req.rows)
        if (vmin < lo - TOL or vmax > hi + TOL) and (tmin == tmax or not speed_on_grabbed):
            counts["band_wider"] += 1
            examples["band_wider"].append((policy, lo, hi, vmin, vmax))
        # dead ends: inside the exact band, on the grid, two steps in from its ends
        if hi - lo > 4 * GRID:
            target = round(rng.uniform(lo + 2 * GRID, hi - 2 * GRID), 4)
            ok, _r, changes, conflict = _attempt(engine, counts, edit, [t], [target])
            counts["inside"] += 1
            if ok and abs(changes.get(cp, (t, v0))[1] - target) > TOL:
                counts["inside_clamped"] += 1  # accepted short of a reachable target
                examples["inside_clamped"].append((policy, lo, hi, vmin, vmax, target))
            if ok and broken_by(m, changes):
                counts["accepted_invalid"] += 1
                examples["accepted_invalid"].append((policy, broken_by(m, changes)))
            if not ok:
                counts["dead_end"] += 1
                counts["dead_end_" + conflict.get("reason", "?")] += 1
                examples["dead_end"].append((policy, lo, hi, target, conflict.get("reason")))
        # the band's edge (the engine's own)
        for edge in (vmin, vmax):
            e = min(max(edge, lo), hi)  # an unsound band is counted above, not twice
            ok, *_rest = _attempt(engine, counts, edit, [t], [e])
            counts["edge"] += 1
            if not ok:
                counts["edge_refused"] += 1
        # past the band, stopping at the boundary: how near the exact edge
        for beyond, edge in ((min(1.0, hi + 0.2), hi), (max(0.0, lo - 0.2), lo)):
            if abs(beyond - edge) < 2 * GRID:
                continue
            ok, _r, changes, _c = _attempt(engine, counts, edit, [t], [beyond], E.DRAG_STOP_AT_BOUNDARY)
            counts["past"] += 1
            got = changes.get(cp, (t, v0))[1] if ok else v0
            short = abs(got - edge)
            if short > 2 * TOL:
                counts["past_short"] += 1
                counts["past_short_steps"] = max(counts["past_short_steps"], int(round(short / GRID)))
    finally:
        edit.cancel()


def broken_by(m, changes):
    """Names of the requirements a result breaks (beyond float rounding)."""
    vals = [changes.get(cp, (t, v))[1] for cp, _ch, t, v in m.keys]
    out = []
    for req in m.requirements.values():
        for coef, bound in req.rows:
            if sum(a * vals[k] for k, a in coef.items()) > bound + 1e-6:
                out.append(req.name)
                break
    return out


def two_key_drag(engine, m, rng, policy, counts, examples):
    """Two keys of different channels, each to a point of its own exact band."""
    chans = [c for c in m.by_channel if c]
    ca, cb = rng.sample(range(len(chans)), 2)
    a, b = rng.choice(chans[ca]), rng.choice(chans[cb])
    flags, window = policy_flags(engine, policy, rng)
    free_a, free_b = m.free_keys(a, flags, window), m.free_keys(b, flags, window)
    free = sorted((set(free_a) | set(free_b)) - {a, b})
    band_a = m.exact_band(a, [k for k in free_a if k != b] + [b])
    band_b = m.exact_band(b, [k for k in free_b if k != a] + [a])
    if None in band_a or None in band_b:
        return
    targets = {a: round(rng.uniform(*band_a), 4), b: round(rng.uniform(*band_b), 4)}
    targets = {k: min(max(v, band[0]), band[1]) for (k, v), band in zip(targets.items(), (band_a, band_b))}
    feasible = m.lp(a, free, also=targets) is not None
    counts["pairs"] += 1
    cps = [m.keys[a][0], m.keys[b][0]]
    edit = m.model.drag_begin(cps, flags, window)
    try:
        ok, _r, changes, conflict = _attempt(engine, counts, edit, [m.keys[a][2], m.keys[b][2]],
                                             [targets[a], targets[b]])
    finally:
        edit.cancel()
    if ok:
        counts["pairs_accepted"] += 1
        bad = broken_by(m, changes)
        if bad:
            counts["accepted_invalid"] += 1
            examples["accepted_invalid"].append((policy, bad))
        return
    counts["pairs_refused"] += 1
    if feasible:
        counts["pair_dead_end"] += 1
        counts["pair_dead_end_" + conflict.get("reason", "?")] += 1
        return
    ids = [i for i in conflict.get("requirement_ids", []) if i in m.requirements]
    counts["conflicts"] += 1
    if not conflict.get("requirements"):
        counts["conflict_empty"] += 1
        return
    if len(ids) != len(conflict["requirements"]):
        counts["conflict_names_builtin"] += 1  # the key order or the slider range named
        return
    others = [r for r in m.requirements if r not in ids]
    if m.lp(a, free, also=targets, without=others) is not None:
        counts["conflict_not_a_conflict"] += 1
        examples["conflict_not_a_conflict"].append((policy, [m.requirements[i].name for i in ids]))
    elif any(m.lp(a, free, also=targets, without=others + [r]) is None for r in ids):
        counts["conflict_not_minimal"] += 1
        examples["conflict_not_minimal"].append((policy, [m.requirements[i].name for i in ids]))


def run(engine, drags, seed=1, kinds=("range", "difference", "speed", "ratio")):
    rng = random.Random(seed)
    counts = collections.Counter()
    examples = collections.defaultdict(list)
    start = time.perf_counter()
    while counts["drags"] < drags:
        m = RandomModel(engine, rng, kinds)
        try:
            for _ in range(10):
                if counts["drags"] >= drags:
                    break
                one_drag(engine, m, rng, rng.choice(POLICIES), counts, examples)
                two_key_drag(engine, m, rng, rng.choice(POLICIES), counts, examples)
        finally:
            m.model.close()
    counts["seconds"] = round(time.perf_counter() - start, 1)
    return counts, examples


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("library")
    ap.add_argument("--drags", type=int, default=1000)
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args()
    engine = load_engine(args.library)
    counts, examples = run(engine, args.drags, args.seed)
    for k in sorted(counts):
        print("%-28s %s" % (k, counts[k]))
    for k, ex in examples.items():
        print(k, ex[:5])


if __name__ == "__main__":
    sys.exit(main())
