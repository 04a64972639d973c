# SPDX-License-Identifier: GPL-3.0-or-later
"""Telling what an edit did by comparing key arrays (no bpy: plain arrays in, indices out).

Keys of one channel are given as flat float32 arrays ``co = [t0, v0, t1, v1, ...]`` and
selection flags ``sel`` (one byte per key), in Blender's array order. Edited keys are found by
selection and by comparison with a snapshot taken before the edit, never by array index alone:
while a drag is in progress Blender re-sorts the array as a key passes a neighbour.
"""

import array

# Where a key the engine placed counts as where it was put: within half a grid step.
TIME_TOL = 0.5 + 1e-4      # half the default time grid (1 frame)
VALUE_TOL = 0.5e-4 + 1e-6  # half the default value grid (1e-4), plus float32 rounding


def near(a, b, tol):
    return abs(a - b) <= tol


def same(a, b):
    """Equality of two arrays at C speed (array == array goes through Python floats)."""
    return len(a) == len(b) and a.tobytes() == b.tobytes()


def same_ids(a, b):
    """Whether two sequences of CP ids (lists or ranges, which never compare equal to each
    other with ==) hold the same ids in the same order."""
    if a is b:
        return True
    if type(a) is type(b):
        return a == b
    if len(a) != len(b):
        return False
    return not a or (a[0] == b[0] and a[-1] == b[-1] and list(a) == list(b))


def diff_span(a, b):
    """First and last differing element index (end exclusive) of two equal-length arrays,
    found with C-speed comparisons of their bytes (array == array compares element by element
    through Python floats, far slower). (0, 0) when equal."""
    n = len(a)
    if n != len(b):
        raise ValueError("arrays differ in length")
    ba, bb = a.tobytes(), b.tobytes()
    if ba == bb:
        return 0, 0
    w = a.itemsize
    ma, mb = ba, bb  # bytes slices copy, but compare with memcmp
    lo, hi = 0, n  # ba[:lo*w] == bb[:lo*w]; find the largest such lo
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if ma[:mid * w] == mb[:mid * w]:
            lo = mid
        else:
            hi = mid
    first = lo if ma[:(lo + 1) * w] != mb[:(lo + 1) * w] else lo + 1
    lo, hi = 0, n - first
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if ma[(n - mid) * w:] == mb[(n - mid) * w:]:
            lo = mid
        else:
            hi = mid
    last = n - lo if ma[(n - lo - 1) * w:] != mb[(n - lo - 1) * w:] else n - lo - 1
    return first, max(last, first + 1)


def key_span(co_a, co_b):
    """Range of key indices [first, last) outside which two channels are identical."""
    f, l = diff_span(co_a, co_b)
    return (f // 2, (l + 1) // 2) if l > f else (0, 0)


def selected_indices(sel):
    """Indices of selected keys (sel: array of bytes), fast when few are selected."""
    raw = sel.tobytes()
    out = []
    i = raw.find(b"\x01")
    while i >= 0:
        out.append(i)
        i = raw.find(b"\x01", i + 1)
    return out


def match_move(ref_ids, ref_co, cur_co, cur_sel):
    """Which CP each current key is, when the selected keys moved and the others did not.

    Unselected current keys must appear, in order, among the reference keys with unchanged
    coordinates; the reference keys they skip are the moved ones and are matched, by rank, to
    the selected current keys (a translation or positive scaling keeps their order even when
    Blender re-sorted the array mid-drag). Returns (cur_ids, moved reference indices) or None;
    cur_ids is ref_ids itself where every key kept its place (no copy of a long channel's ids,
    and same_ids is then an identity test)."""
    n = len(ref_ids)
    if len(cur_co) != 2 * n or len(cur_sel) != n:
        return None
    f, l = key_span(ref_co, cur_co)
    if l <= f:
        return ref_ids, []
    cu = [i for i in range(f, l) if not cur_sel[i]]
    cs = [i for i in range(f, l) if cur_sel[i]]
    skipped = []
    placed = []  # (current index, reference index) of the unselected keys
    g = f
    for b in cu:
        tb, vb = cur_co[2 * b], cur_co[2 * b + 1]
        while g < l and (ref_co[2 * g] != tb or ref_co[2 * g + 1] != vb):
            skipped.append(g)
            g += 1
        if g >= l:
            return None
        placed.append((b, g))
        g += 1
    skipped.extend(range(g, l))
    if len(skipped) != len(cs):
        return None
    placed.extend(zip(cs, skipped))
    if all(b == a for b, a in placed):
        return ref_ids, skipped
    cur_ids = list(ref_ids)
    for b, a in placed:
        cur_ids[b] = ref_ids[a]
    return cur_ids, skipped


def index_moves(exp_co, cur_co):
    """Indices whose key differs, for equal-length channels edited in place (scripts, typed
    values): Blender does not re-sort those arrays until FCurve.update()."""
    return [i for i in differing_items(exp_co, cur_co, 2)
            if exp_co[2 * i] != cur_co[2 * i] or exp_co[2 * i + 1] != cur_co[2 * i + 1]]


def differing_items(a, b, width=1):
    """Indices of the items (`width` elements each) whose bytes differ in two arrays of equal
    length; runs of equal items are passed over by byte compares, so the Python work is for
    the items that differ."""
    if len(a) != len(b):
        raise ValueError("arrays differ in length")
    ba, bb = a.tobytes(), b.tobytes()
    w = width * a.itemsize
    n = len(a) // width
    out = []
    i = 0
    while i < n:
        i += _equal_items(ba, bb, i, i, n - i, w)
        if i < n:
            out.append(i)
            i += 1
    return out


def _equal_items(ba, bb, i, j, n, w):
    """How many items of w bytes, from item i of ba and item j of bb on, are equal (at most n):
    compares of byte slices that double in length until one differs, then halve, so that the
    cost grows with the run found rather than with the arrays."""
    lo, step = 0, 1
    while lo < n:
        hi = min(n, lo + step)
        if ba[(i + lo) * w:(i + hi) * w] == bb[(j + lo) * w:(j + hi) * w]:
            lo, step = hi, 2 * step
            continue
        while hi - lo > 1:  # items before lo are equal; one in [lo, hi) differs
            mid = (lo + hi) // 2
            if ba[(i + lo) * w:(i + mid) * w] == bb[(j + lo) * w:(j + mid) * w]:
                lo = mid
            else:
                hi = mid
        return lo
    return n


def time_diff(exp_co, cur_co):
    """Keys inserted and removed, by time: (inserted current indices, removed expected indices,
    pairs (expected index, current index) of keys at the same time whose values differ).
    exp_co is in increasing time (a good state, the model's CPs). Both are walked in time
    order, runs of equal keys passed over by byte compares, so the cost grows with the keys
    that differ; current keys not in increasing time are matched by their times (the first
    key at a time counts)."""
    found = _time_merge(exp_co, cur_co)
    return found if found is not None else _time_diff_unsorted(exp_co, cur_co)


def _time_merge(exp_co, cur_co):
    """time_diff of keys in increasing time, or None where a key examined is not later than
    the one before it. Every neighbouring pair is examined or lies inside a run equal to the
    expected keys, which are in time order, so None is returned whenever the order is broken."""
    ba, bb = exp_co.tobytes(), cur_co.tobytes()
    w = 2 * exp_co.itemsize
    ne, nc = len(exp_co) // 2, len(cur_co) // 2
    inserted, removed, moved = [], [], []
    i = j = 0
    while True:
        if j and j < nc and not cur_co[2 * j - 2] < cur_co[2 * j]:
            return None
        if i >= ne or j >= nc:
            break
        run = _equal_items(ba, bb, i, j, min(ne - i, nc - j), w)
        if run:
            i += run
            j += run
            continue
        te, tc = exp_co[2 * i], cur_co[2 * j]
        if te == tc:
            if exp_co[2 * i + 1] != cur_co[2 * j + 1]:
                moved.append((i, j))
            i += 1
            j += 1
        elif te < tc:
            removed.append(i)
            i += 1
        else:
            inserted.append(j)
            j += 1
    for k in range(j + 1, nc):
        if not cur_co[2 * k - 2] < cur_co[2 * k]:
            return None
    removed.extend(range(i, ne))
    inserted.extend(range(j, nc))
    return inserted, removed, moved


def _time_diff_unsorted(exp_co, cur_co):
    """time_diff by dictionaries of the keys' times (any order)."""
    et = {}
    for i in range(len(exp_co) // 2):
        et.setdefault(exp_co[2 * i], i)
    ct = {}
    for i in range(len(cur_co) // 2):
        ct.setdefault(cur_co[2 * i], i)
    inserted = [i for t, i in sorted(ct.items()) if t not in et]
    removed = [i for t, i in sorted(et.items()) if t not in ct]
    moved = [(et[t], ct[t]) for t in sorted(et) if t in ct and exp_co[2 * et[t] + 1] != cur_co[2 * ct[t] + 1]]
    return inserted, removed, moved


def is_sorted_times(co):
    """The keys' times strictly increase (at C speed: sorting sorted data is one pass)."""
    ts = co[0::2].tolist()
    return ts == sorted(ts) and len(set(ts)) == len(ts)


def same_keys(times, values, co):
    """The times and values (doubles, e.g. the engine's CPs) are the keys co as Blender stores
    them (float32), compared at C speed."""
    return (len(times) == len(co) // 2
            and array.array("f", times).tobytes() == co[0::2].tobytes()
            and array.array("f", values).tobytes() == co[1::2].tobytes())


def f32(x):
    """Round a double to the nearest float32, as Blender stores key coordinates."""
    return array.array("f", [x])[0]


def beyond_neighbours(changed, grabbed, channel_of, keys_of):
    """{channel index: [CP, ...]} of the changed CPs that are neither grabbed nor next to a
    grabbed CP in its channel: what a repair moved that the animator may not expect.
    channel_of: {CP: channel index}; keys_of(i): (CP ids in array order, {CP: slot})."""
    near = set(grabbed)
    for i in {channel_of[cp] for cp in grabbed if cp in channel_of}:
        ids, slot = keys_of(i)
        for cp in grabbed:
            j = slot.get(cp)
            if j is None:
                continue
            near.update(ids[max(0, j - 1):j + 2])
    out = {}
    for cp in changed:
        if cp not in near and cp in channel_of:
            out.setdefault(channel_of[cp], []).append(cp)
    return out
