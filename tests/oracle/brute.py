"""A brute-force oracle for the engine's drags: small models on coarse grids (frames 0..T, values
in steps of 0.25), every kind of requirement (time and value ranges, time and value differences,
ratios of values, duration ratios and speeds over free times, same time, a coupled difference,
a symmetric pair, a monotone general expression, a channel's speed template, and the built-in
key order), and an exact answer for every drag by enumerating the grid: a complete search
(forward checking, no relaxation) over the variables the blocking policy leaves free.

Per drag, one grabbed key moved in time or in value, or two keys at once, under a random policy
(none, a local window, Left to Right, Keep Timing, Keep Values, some of them combined, and
Keep Violations on models with a requirement the animation breaks):
- the band (mien_drag_feasible) against the exact one, the projection of every repairable
  position of the grabbed key: wider or narrower by more than a grid step;
- the band's edge: the grabbed key moved onto it along the drag's coordinate, refused;
- dead ends: a target the enumeration repairs that the engine refuses (and why: `reason`);
- every accepted result meets every requirement, with the grabbed keys where they were put;
- a drag past the band with stop-at-boundary: how far from the nearest repairable position on
  the drag's line it stops;
- refusals name a non-empty, minimal set of requirements with no repair.

Run as a script for the counts (`python3 brute.py LIBRARY --drags 10000`); test_brute.py runs
fewer and asserts what holds.
"""
import argparse
import collections
import random
import sys
import time

from oracle import load_engine

VALUE_STEP = 0.25
VALUES = [i * VALUE_STEP for i in range(5)]  # every channel's slider range [0, 1]
NODE_BUDGET = 200000  # an enumeration beyond this is skipped (and counted), never guessed
EPS = 1e-9

KINDS = ("time_range", "value_range", "time_diff", "value_diff", "ratio", "duration_ratio",
         "speed", "same_time", "coupled", "symmetric", "general", "channel_speed")
LINEAR_KINDS = ("time_range", "value_range", "time_diff", "value_diff", "same_time", "coupled",
                "symmetric")


class TooBig(Exception):
    """The enumeration would take longer than NODE_BUDGET nodes."""


class Constraint:
    """A requirement's constraint over grid variables ('t', key) / ('v', key): holds(x) reads
    a dict of them."""

    def __init__(self, rid, variables, holds):
        self.rid = rid
        self.variables = tuple(variables)
        self.holds = holds


def between(lo, hi):
    return lambda y: lo - EPS <= y <= hi + EPS


def linear_ratio(lo, hi):
    """y / e in [lo, hi] as the engine reads it (Table 1 IV: y in [lo, hi] * e, e >= 0)."""
    return lambda y, e: lo * e - EPS <= y <= hi * e + EPS


def quotient(lo, hi):
    """d / e in [lo, hi] with e > 0 (Table 1 III and V)."""
    return lambda d, e: e > 0 and lo * e - EPS <= d <= hi * e + EPS


def slack_interval(rng, measured, unit):
    """An interval holding `measured`, its ends a few `unit`s away (possibly none)."""
    return (measured - unit * rng.choice((0, 0, 1, 2)), measured + unit * rng.choice((0, 0, 1, 2)))


class SmallModel:
    """1-3 channels of 1-3 keys on frames 0..T and values on the 0.25 grid, with 1-4
    requirements each met by the animation as made."""

    BUILTIN = -1  # the key order's requirement id (core/constraint.hpp kBuiltinOrdering)

    def __init__(self, engine, rng, kinds, horizon=None):
        self.engine = engine
        self.horizon = horizon if horizon is not None else rng.choice((6, 8, 10))
        self.model = engine.Model(time_step=1.0, value_step=VALUE_STEP, time_min=0.0,
                                  time_max=float(self.horizon))
        self.keys = []        # [(cp, channel index, time, value)]
        self.by_channel = []  # channel index -> [key index] in time order
        self.names = []
        symmetric = "symmetric" in kinds and rng.random() < 0.3
        n_channels = rng.randint(2 if symmetric else 1, 3)
        total = rng.randint(max(3, n_channels), 6)
        counts = [1] * n_channels
        for _ in range(total - n_channels):
            counts[rng.randrange(n_channels)] += 1
        counts = [min(c, 3) for c in counts]
        if symmetric:
            counts[1] = counts[0]
        first = None
        for c, n in enumerate(counts):
            name = "c%d" % c
            self.names.append(name)
            ch = self.model.channel_add(name, 0.0, 1.0, 0.0)
            frames = sorted(rng.sample(range(0, self.horizon + 1), n))
            values = [rng.choice(VALUES) for _ in frames]
            if symmetric and c == 1:
                frames, values = first
            first = first or (frames, values)
            cps = self.model.channel_set_cps(ch, [float(f) for f in frames], values)
            self.by_channel.append([])
            for cp, f, v in zip(cps, frames, values):
                self.by_channel[c].append(len(self.keys))
                self.keys.append((cp, c, float(f), v))
        self.constraints = []
        for chan in self.by_channel:  # the built-in order, one time step apart
            for a, b in zip(chan, chan[1:]):
                self.constraints.append(Constraint(self.BUILTIN, [("t", a), ("t", b)],
                                                   lambda ta, tb: tb - ta >= 1 - EPS))
        self.requirements = {}  # engine requirement id -> (name, kind)
        if symmetric:
            self._coupled(rng, "symmetric", "s")
        for r in range(rng.randint(1, 4)):
            kind = rng.choice([k for k in kinds if k != "symmetric"])
            self._add(rng, kind, "r%d" % r)
        if rng.random() < 0.15:  # a channel's range, which the animation may break (Keep Violations)
            c = rng.randrange(len(self.by_channel))
            lo, hi = rng.choice(((0.0, 0.5), (0.5, 1.0)))
            rid = self._toml("broken", 'scope = "channel"\nchannel = "%s"\nconstraint = "v in [%r, %r]"'
                             % (self.names[c], lo, hi), "channel_range")
            for k in self.by_channel[c]:
                self.constraints.append(Constraint(rid, [("v", k)], between(lo, hi)))
        self.scope = {id(c) for c in self.constraints}  # an edit's constraints (free_variables)
        self.left_out = set()  # and those it leaves out (Keep Violations)

    def at(self, key):
        return {("t", key): self.keys[key][2], ("v", key): self.keys[key][3]}

    def start(self):
        x = {}
        for k in range(len(self.keys)):
            x.update(self.at(k))
        return x

    # ---- requirements, each met by the animation as made
    def _local(self, name, kind, code, keys, lo, hi, variables, holds):
        E = self.engine
        rid = self.model.local_add(name, code, [self.keys[k][0] for k in keys], lo, hi,
                                   flags=E.BLOCK_KEEP_TIMING | E.BLOCK_KEEP_VALUES, window=0.0)
        self.requirements[rid] = (name, kind)
        self.constraints.append(Constraint(rid, variables, holds))

    def _add(self, rng, kind, name):
        E = self.engine
        n = len(self.keys)
        t = lambda k: self.keys[k][2]
        v = lambda k: self.keys[k][3]
        multi = [c for c in self.by_channel if len(c) >= 2]
        if kind in ("speed", "duration_ratio", "channel_speed") and not multi:
            kind = "time_diff" if n >= 2 else "time_range"
        if kind in ("coupled", "general") and len(self.by_channel) < 2:
            kind = "value_diff"
        if kind == "time_range":
            k = rng.randrange(n)
            lo, hi = slack_interval(rng, t(k), 1.0)
            self._local(name, kind, E.LOCAL_TIME_RANGE, [k], lo, hi, [("t", k)], between(lo, hi))
        elif kind == "value_range":
            k = rng.randrange(n)
            lo, hi = slack_interval(rng, v(k), VALUE_STEP)
            self._local(name, kind, E.LOCAL_VALUE_RANGE, [k], lo, hi, [("v", k)], between(lo, hi))
        elif kind in ("time_diff", "value_diff"):
            a, b = rng.sample(range(n), 2)
            slot, code, unit = (("t", E.LOCAL_TIME_DIFF, 1.0) if kind == "time_diff"
                                else ("v", E.LOCAL_VALUE_DIFF, VALUE_STEP))
            x = t if slot == "t" else v
            lo, hi = slack_interval(rng, x(b) - x(a), unit)
            self._local(name, kind, code, [a, b], lo, hi, [(slot, b), (slot, a)],
                        lambda xb, xa, f=between(lo, hi): f(xb - xa))
        elif kind == "ratio":
            # v1 / v0 with v0 > 0 as made (a zero denominator forces the numerator to 0)
            dens = [k for k in range(n) if v(k) > 0]
            if not dens:
                return self._add(rng, "value_range", name)
            a = rng.choice(dens)
            b = rng.choice([k for k in range(n) if k != a])
            q = v(b) / v(a)
            lo, hi = max(0.0, q - 0.25 * rng.choice((0, 1, 2))), q + 0.25 * rng.choice((0, 1, 2))
            self._local(name, kind, E.LOCAL_VALUE_RATIO, [a, b], lo, hi, [("v", b), ("v", a)],
                        linear_ratio(lo, hi))
        elif kind == "duration_ratio":
            # (t1 - t0) / (t3 - t2), t3 after t2 in one channel
            chan = rng.choice(multi)
            c, d = sorted(rng.sample(chan, 2))
            rest = [k for k in range(n) if k not in (c, d)]  # four distinct keys
            if len(rest) < 2:
                return self._add(rng, "time_diff", name)
            a, b = rng.sample(rest, 2)
            q = (t(b) - t(a)) / (t(d) - t(c))
            lo, hi = q - 0.25 * rng.choice((0, 1, 2, 4)), q + 0.25 * rng.choice((0, 1, 2, 4))
            self._local(name, kind, E.LOCAL_DURATION_RATIO, [a, b, c, d], lo, hi,
                        [("t", b), ("t", a), ("t", d), ("t", c)],
                        lambda tb, ta, td, tc, f=quotient(lo, hi): f(tb - ta, td - tc))
        elif kind == "speed":
            chan = rng.choice(multi)
            i = rng.randrange(len(chan) - 1)
            a, b = chan[i], chan[i + 1]
            s = (v(b) - v(a)) / (t(b) - t(a))
            lo, hi = slack_interval(rng, s, 0.125)
            self._local(name, kind, E.LOCAL_SPEED, [a, b], lo, hi,
                        [("v", b), ("v", a), ("t", b), ("t", a)],
                        lambda vb, va, tb, ta, f=quotient(lo, hi): f(vb - va, tb - ta))
        elif kind == "same_time":
            frames = collections.defaultdict(list)
            for k in range(n):
                frames[t(k)].append(k)
            groups = [g for g in frames.values() if len({self.keys[k][1] for k in g}) == len(g) > 1]
            if not groups:
                return self._add(rng, "time_diff", name)
            g = rng.choice(groups)
            self._local(name, kind, E.LOCAL_SAME_TIME, g, 0.0, 0.0, [("t", k) for k in g],
                        lambda *ts: max(ts) - min(ts) <= EPS)
        elif kind in ("coupled", "general"):
            self._coupled(rng, kind, name)
        else:  # channel_speed: a template over every pair of neighbours of one channel
            c = self.by_channel.index(rng.choice(multi))
            chan = self.by_channel[c]
            speeds = [(v(b) - v(a)) / (t(b) - t(a)) for a, b in zip(chan, chan[1:])]
            lo, hi = min(speeds) - 0.125 * rng.choice((0, 1, 2)), max(speeds) + 0.125 * rng.choice((0, 1, 2))
            rid = self._toml(name, 'scope = "channel"\nchannel = "%s"\nconstraint = "(v1 - v0) / (t1 - t0) in [%r, %r]"'
                             % (self.names[c], lo, hi), kind)
            for a, b in zip(chan, chan[1:]):
                self.constraints.append(Constraint(rid, [("v", b), ("v", a), ("t", b), ("t", a)],
                                                   lambda vb, va, tb, ta, f=quotient(lo, hi): f(vb - va, tb - ta)))

    def _coupled(self, rng, kind, name):
        """The j-th keys of two channels: equal (symmetric), a value difference, or their sum
        (a general expression, propagated by HC4)."""
        ca, cb = rng.sample(range(len(self.by_channel)), 2) if kind != "symmetric" else (0, 1)
        A, B = self.by_channel[ca], self.by_channel[cb]
        if len(A) == len(B):
            pairs = list(zip(A, B))
        else:  # unequal counts: the keys that share a time (core/model.cpp, Paired tuples)
            pairs = [(a, b) for a in A for b in B if self.keys[a][2] == self.keys[b][2]]
        if not pairs:
            return self._add(rng, "value_diff", name)
        head = 'scope = "coupled"\nchannels = ["%s", "%s"]\n' % (self.names[ca], self.names[cb])
        v = lambda k: self.keys[k][3]
        if kind == "symmetric":
            rid = self._toml(name, head + "symmetric = true", kind)
            for a, b in pairs:
                for slot in ("t", "v"):
                    self.constraints.append(Constraint(rid, [(slot, a), (slot, b)], lambda x, y: abs(x - y) <= EPS))
            return
        measured = [(v(b) - v(a)) if kind == "coupled" else (v(a) + v(b)) for a, b in pairs]
        lo = min(measured) - VALUE_STEP * rng.choice((0, 1, 2))
        hi = max(measured) + VALUE_STEP * rng.choice((0, 1, 2))
        text = "v1 - v0" if kind == "coupled" else "v0 + v1"
        rid = self._toml(name, head + 'constraint = "%s in [%r, %r]"' % (text, lo, hi), kind)
        for a, b in pairs:
            f = between(lo, hi)
            holds = (lambda x, y, f=f: f(y - x)) if kind == "coupled" else (lambda x, y, f=f: f(x + y))
            self.constraints.append(Constraint(rid, [("v", a), ("v", b)], holds))

    def _toml(self, name, body, kind):
        before = {r["id"] for r in self.model.requirements()["requirements"]}
        self.model.requirements_load_string(
            'set = "%s"\nsource = "physical"\n[[requirement]]\nname = "%s"\n%s\n' % (name, name, body), name)
        (rid,) = [r["id"] for r in self.model.requirements()["requirements"] if r["id"] not in before]
        self.requirements[rid] = (name, kind)
        return rid

    # ---- the policy's freedom, as mien_drag_begin decides it (core/edit.cpp collect_free)
    def free_variables(self, grabbed, flags, window):
        """The variables a drag of `grabbed` may change, as mien_drag_begin decides them
        (core/edit.cpp collect_free): those reachable from the grabbed keys' through
        constraints without passing a blocked one. Sets the edit's scope: the constraints over
        them (the others the edit neither reads nor changes), less what Keep Violations
        leaves out (broken as the edit begins, over free variables and no grabbed key)."""
        E = self.engine
        times = [self.keys[g][2] for g in grabbed]

        def blocked(w):
            t = self.keys[w[1]][2]
            return bool((w[0] == "t" and flags & E.BLOCK_KEEP_TIMING)
                        or (w[0] == "v" and flags & E.BLOCK_KEEP_VALUES)
                        or (flags & E.BLOCK_LEFT_TO_RIGHT and t < min(times))
                        or (flags & E.BLOCK_LOCAL and min(abs(t - g) for g in times) > window + 1e-9))

        grabbed_vars = {(s, g) for g in grabbed for s in ("t", "v")}
        seen, free, frontier = set(grabbed_vars), [], list(grabbed_vars)
        while frontier:
            w = frontier.pop()
            for c in self.constraints:
                if w not in c.variables:
                    continue
                for u in c.variables:
                    if u in seen:
                        continue
                    seen.add(u)
                    if not blocked(u):
                        free.append(u)
                        frontier.append(u)
        start = self.start()
        reach = grabbed_vars | set(free)
        self.scope = {id(c) for c in self.constraints if reach & set(c.variables)}
        self.left_out = set()
        if flags & E.BLOCK_KEEP_VIOLATIONS:
            self.left_out = {id(c) for c in self.constraints if c.rid != self.BUILTIN
                             and set(free) & set(c.variables) and not grabbed_vars & set(c.variables)
                             and not c.holds(*(start[w] for w in c.variables))}
        return sorted(free, key=lambda w: (w[1], w[0]))

    def domain(self, var):
        return [float(f) for f in range(self.horizon + 1)] if var[0] == "t" else VALUES

    # ---- the enumeration
    def repair(self, fixed, free, without=(), only=None):
        """A repair: values of the free variables meeting every constraint (those of the
        requirements in `without` left out; with `only`, just those and the key order) with
        `fixed` {var: value} set and everything else held; None when there is none. Complete:
        backtracking over the grid with forward checking, keeping each variable's own value
        first, so the repair found is near the animation as made."""
        start = self.start()
        x = dict(start)
        x.update(fixed)
        active = [c for c in self.constraints if c.rid not in without and self.counts(c)
                  and (only is None or c.rid in only or c.rid == self.BUILTIN)]
        free = [w for w in free if w not in fixed]
        free_set = set(free)
        for c in active:  # constraints over held and fixed variables only
            if not any(w in free_set for w in c.variables) and not c.holds(*(x[w] for w in c.variables)):
                return None
        by_var = collections.defaultdict(list)
        for c in active:
            for w in c.variables:
                if w in free_set:
                    by_var[w].append(c)
        domains = {w: sorted(self.domain(w), key=lambda y, s=start[w]: (abs(y - s), y)) for w in free}
        assigned = set()
        nodes = [0]

        def consistent(w):
            for c in by_var[w]:
                open_vars = [u for u in c.variables if u in free_set and u not in assigned]
                if not open_vars:
                    if not c.holds(*(x[u] for u in c.variables)):
                        return False
                elif len(open_vars) == 1:  # forward check: some value of the last one fits
                    u = open_vars[0]
                    saved = x[u]
                    ok = False
                    for y in domains[u]:
                        x[u] = y
                        if c.holds(*(x[z] for z in c.variables)):
                            ok = True
                            break
                    x[u] = saved
                    if not ok:
                        return False
            return True

        def search(i):
            if i == len(free):
                return True
            w = free[i]
            for y in domains[w]:
                nodes[0] += 1
                if nodes[0] > NODE_BUDGET:
                    raise TooBig()
                x[w] = y
                assigned.add(w)
                if consistent(w) and search(i + 1):
                    return True
                assigned.discard(w)
            x[w] = start[w]
            return False

        return {w: x[w] for w in free} if search(0) else None

    def positions(self, key, free):
        """Every (time, value) of `key` with a repair."""
        return {(t, v) for t in self.domain(("t", key)) for v in VALUES
                if self.repair({("t", key): t, ("v", key): v}, free) is not None}

    def broken(self, changes):
        """Requirement names a result breaks (the key order as 'order')."""
        x = self.start()
        for k, (cp, _c, _t, _v) in enumerate(self.keys):
            if cp in changes:
                x[("t", k)], x[("v", k)] = changes[cp]
        return sorted({self.requirements.get(c.rid, ("order",))[0] for c in self.constraints
                       if self.counts(c) and not c.holds(*(x[w] for w in c.variables))})

    def counts(self, c):
        """Is constraint `c` part of the current edit's problem?"""
        return id(c) in self.scope and id(c) not in self.left_out

    def kinds(self):
        return {kind for _name, kind in self.requirements.values()}


def policies(engine):
    E = engine
    return {
        "none": (0, 0.0), "local": (E.BLOCK_LOCAL, 3.0), "left_to_right": (E.BLOCK_LEFT_TO_RIGHT, 0.0),
        "keep_timing": (E.BLOCK_KEEP_TIMING, 0.0), "keep_values": (E.BLOCK_KEEP_VALUES, 0.0),
        "local+keep_timing": (E.BLOCK_LOCAL | E.BLOCK_KEEP_TIMING, 2.0),
        "left_to_right+keep_values": (E.BLOCK_LEFT_TO_RIGHT | E.BLOCK_KEEP_VALUES, 0.0),
        "keep_violations": (E.BLOCK_KEEP_VIOLATIONS, 0.0),
        "local+keep_violations": (E.BLOCK_LOCAL | E.BLOCK_KEEP_VIOLATIONS, 3.0),
    }


def attempt(engine, drags, edit, times, values, flags=0):
    """(accepted, changes, conflict) of one drag update; refusals are counted by reason."""
    drags.note("updates")
    try:
        edit.update(times, values, flags)
        return True, edit.changes(), None
    except engine.ConflictError as e:
        drags.note("refused_" + str(e.conflict.get("reason")))
        return False, {}, e.conflict


class Drags:
    """Counts and examples of what the drags found."""

    def __init__(self):
        self.counts = collections.Counter()
        self.examples = collections.defaultdict(list)

    def note(self, what, example=None, by=1):
        self.counts[what] += by
        if example is not None and len(self.examples[what]) < 20:
            self.examples[what].append(example)


def begin(engine, m, cps, flags, window, drags, label):
    """mien_drag_begin, or None when it refuses (the keys that stay break a requirement)."""
    try:
        return m.model.drag_begin(cps, flags, window)
    except engine.ConflictError as e:
        drags.note("begin_refused")
        if e.conflict.get("reason") != "already_violated":
            drags.note("begin_refused_why", (label, e.conflict.get("reason")))
        return None


def clamp(position, band):
    """Where the engine puts a grabbed key asked to go to `position`: onto its band."""
    tmin, tmax, vmin, vmax = band
    return (min(max(position[0], tmin), tmax), min(max(position[1], vmin), vmax))


def check_result(m, drags, accepted, changes, conflict, targets, feasible, fixed, free, label):
    """What one update answered against the enumeration's `feasible`."""
    if accepted:
        bad = m.broken(changes)
        moved = [k for k, pos in targets.items() if changes.get(m.keys[k][0], m.keys[k][2:]) != pos]
        if bad or moved:
            drags.note("accepted_invalid", (label, bad, moved))
        elif not feasible:
            drags.note("oracle_missed", label)  # the enumeration should have found this one
        return
    if feasible:
        drags.note("dead_end", (label, conflict.get("reason")))
        drags.note("dead_end_" + str(conflict.get("reason")))
        return
    check_conflict(m, drags, conflict, fixed, free, label)


def check_conflict(m, drags, conflict, fixed, free, label):
    drags.note("conflicts")
    names = conflict.get("requirements") or []
    ids = [i for i in conflict.get("requirement_ids", []) if i in m.requirements]
    if not names:
        drags.note("conflict_empty", (label, conflict.get("reason")))
        return
    try:
        if m.repair(fixed, free, only=set(ids)) is not None:
            drags.note("conflict_not_a_conflict", (label, names))
        elif any(m.repair(fixed, free, only=set(ids) - {r}) is None for r in ids):
            drags.note("conflict_not_minimal", (label, names))
    except TooBig:
        drags.note("oracle_too_big")


def one_key(engine, m, rng, policy, drags):
    E = engine
    g = rng.randrange(len(m.keys))
    cp, _c, t0, v0 = m.keys[g]
    flags, window = policies(engine)[policy]
    free = m.free_variables([g], flags, window)
    kinds = m.kinds()
    label = (policy, sorted(kinds), g)
    feasible = m.positions(g, free)
    if not feasible:  # the keys that stay break a requirement: the grab is refused
        drags.note("start_infeasible")
        edit = begin(engine, m, [cp], flags, window, drags, label)
        if edit is not None:
            drags.note("begin_accepted_without_repair", label)
            edit.cancel()
        return
    drags.note("drags")
    for kind in kinds:  # what the drags covered
        drags.note("kind_" + kind)
    drags.note("policy_" + policy)
    linear = kinds <= set(LINEAR_KINDS)
    edit = begin(engine, m, [cp], flags, window, drags, label)
    if edit is None:
        return
    try:
        tmin, tmax, vmin, vmax = edit.feasible()[0]
        exact = (min(p[0] for p in feasible), max(p[0] for p in feasible),
                 min(p[1] for p in feasible), max(p[1] for p in feasible))
        for name, got, want, step in (("time", (tmin, tmax), exact[:2], 1.0),
                                      ("value", (vmin, vmax), exact[2:], VALUE_STEP)):
            drags.note("bands")
            if got[0] > want[0] + EPS or got[1] < want[1] - EPS:
                drags.note("band_unsound", (label, name, got, want))
            wider = max(want[0] - got[0], got[1] - want[1])
            if wider > step - EPS:  # wider than the exact band by a grid step or more
                drags.note("band_wider_linear" if linear else "band_wider", (label, name, got, want))
        # the drag's coordinate: the time (the value kept) or the value (the time kept)
        coordinate = rng.choice(("time", "value"))
        drags.note("drags_in_" + coordinate)
        line = [p for p in feasible if (p[1] == v0 if coordinate == "time" else p[0] == t0)]
        along = (lambda p: p[0]) if coordinate == "time" else (lambda p: p[1])
        position = (lambda s: (s, v0)) if coordinate == "time" else (lambda s: (t0, s))
        domain = m.domain(("t", g)) if coordinate == "time" else VALUES
        lo_edge, hi_edge = (tmin, tmax) if coordinate == "time" else (vmin, vmax)
        # the band's own edges, on the drag's line: a refusal there is a band that promised
        # room (wider than exact), a dead end (a repair exists), or the band being a projection
        # (the edge is reached only with the grabbed key's other coordinate elsewhere)
        exact_edges = exact[:2] if coordinate == "time" else exact[2:]
        for edge, exact_edge in zip((lo_edge, hi_edge), exact_edges):
            target = position(edge)
            ok, changes, conflict = attempt(engine, drags, edit, [target[0]], [target[1]])
            drags.note("edges")
            if ok:
                continue
            drags.note("edge_refused", (label, coordinate, target, conflict.get("reason")))
            if target in feasible:
                drags.note("edge_dead_end", (label, coordinate, target, conflict.get("reason")))
            elif abs(edge - exact_edge) > EPS:
                drags.note("edge_refused_band_wider", (label, coordinate, target))
            else:
                drags.note("edge_refused_elsewhere_only", (label, coordinate, target))
        # a target on the grid anywhere on the line: the engine clamps it to the band first
        wanted = position(rng.choice(domain))
        target = clamp(wanted, (tmin, tmax, vmin, vmax))
        fixed = {("t", g): target[0], ("v", g): target[1]}
        ok, changes, conflict = attempt(engine, drags, edit, [wanted[0]], [wanted[1]])
        drags.note("targets")
        if wanted in feasible and target != wanted:
            drags.note("dead_end", (label, "clamped", wanted, target))
        check_result(m, drags, ok, changes, conflict, {g: target}, target in feasible, fixed, free, label)
        # past the band, stopping at the boundary: as near the target as the line allows
        here = t0 if coordinate == "time" else v0
        for beyond in (domain[-1], domain[0]):
            if position(beyond) in feasible:
                continue  # not past
            ahead = [along(p) for p in line if (along(p) - here) * (beyond - here) >= 0]
            if not ahead:
                continue  # no repair at all on the line that way
            nearest = min(ahead, key=lambda a: abs(a - beyond))
            if abs(nearest - here) < EPS:
                continue  # no room that way
            target = position(beyond)
            ok, changes, _c = attempt(engine, drags, edit, [target[0]], [target[1]], E.DRAG_STOP_AT_BOUNDARY)
            drags.note("past")
            if not ok:
                drags.note("past_refused", (label, coordinate, target))
                continue
            got = changes.get(cp, (t0, v0))
            bad = m.broken(changes)
            if bad:
                drags.note("accepted_invalid", (label, "past", bad))
            short = abs(along(got) - nearest)
            if short > (1.0 if coordinate == "time" else VALUE_STEP) + EPS:
                drags.note("past_short", (label, coordinate, target, got, nearest))
    finally:
        edit.cancel()


def two_keys(engine, m, rng, policy, drags):
    if len(m.keys) < 2:
        return
    a, b = rng.sample(range(len(m.keys)), 2)
    flags, window = policies(engine)[policy]
    free = m.free_variables([a, b], flags, window)
    targets = {}
    for k in (a, b):
        _cp, _c, t, v = m.keys[k]
        targets[k] = ((rng.choice(m.domain(("t", k))), v) if rng.random() < 0.5 else (t, rng.choice(VALUES)))
    fixed = {}
    for k, (t, v) in targets.items():
        fixed[("t", k)], fixed[("v", k)] = t, v
    label = (policy, sorted(m.kinds()), a, b, "pair")
    edit = begin(engine, m, [m.keys[a][0], m.keys[b][0]], flags, window, drags, label)
    if edit is None:
        return
    try:
        ok, changes, conflict = attempt(engine, drags, edit, [targets[a][0], targets[b][0]],
                                        [targets[a][1], targets[b][1]])
        bands = edit.feasible()
    finally:
        edit.cancel()
    wanted_feasible = m.repair(fixed, free) is not None
    targets = {k: clamp(targets[k], band) for k, band in zip((a, b), bands)}
    for k, (t, v) in targets.items():
        fixed[("t", k)], fixed[("v", k)] = t, v
    feasible = m.repair(fixed, free) is not None
    if wanted_feasible and not feasible:
        drags.note("dead_end", (label, "clamped"))
    drags.note("pairs")
    drags.note("pairs_feasible" if feasible else "pairs_infeasible")
    before = drags.counts["dead_end"]
    check_result(m, drags, ok, changes, conflict, targets, feasible, fixed, free, label)
    if drags.counts["dead_end"] > before:
        drags.note("pair_dead_end")


def run(engine, drags_wanted, seed=1, kinds=KINDS, policy_names=None):
    rng = random.Random(seed)
    drags = Drags()
    names = policy_names or sorted(policies(engine))
    start = time.perf_counter()
    while drags.counts["drags"] < drags_wanted:
        m = SmallModel(engine, rng, kinds)
        try:
            for _ in range(4):
                if drags.counts["drags"] >= drags_wanted:
                    break
                try:
                    one_key(engine, m, rng, rng.choice(names), drags)
                    two_keys(engine, m, rng, rng.choice(names), drags)
                except TooBig:
                    drags.note("oracle_too_big")
                except engine.MienError as e:  # a status other than a conflict
                    drags.note("error_" + engine.STATUS_NAMES.get(e.status, str(e.status)), str(e))
        finally:
            m.model.close()
    drags.counts["seconds"] = round(time.perf_counter() - start, 1)
    return drags


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("library")
    ap.add_argument("--drags", type=int, default=1000)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--kinds", default=",".join(KINDS))
    args = ap.parse_args()
    engine = load_engine(args.library)
    drags = run(engine, args.drags, args.seed, tuple(args.kinds.split(",")))
    for k in sorted(drags.counts):
        print("%-28s %s" % (k, drags.counts[k]))
    for k, ex in sorted(drags.examples.items()):
        print(k, ex[:4])


if __name__ == "__main__":
    sys.exit(main())
