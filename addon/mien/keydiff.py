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
    Blender re-sorted the array mid-drag). Returns (cur_ids, moved reference indices) or None."""
    n = len(ref_ids)
    if len(cur_co) != 2 * n or len(cur_sel) != n:
        return None
    f, l = key_span(ref_co, cur_co)
    cur_ids = list(ref_ids)
    if l <= f:
        return cur_ids, []
    cu = [i for i in range(f, l) if not cur_sel[i]]
    cs = [i for i in range(f, l) if cur_sel[i]]
    skipped = []
    g = f
    for b in cu:
        tb, vb = cur_co[2 * b], cur_co[2 * b + 1]
        while g < l and (ref_co[2 * g] != tb or ref_co[2 * g + 1] != vb):
            skipped.append(g)
            g += 1
        if g >= l:
            return None
        cur_ids[b] = ref_ids[g]
        g += 1
    skipped.extend(range(g, l))
    if len(skipped) != len(cs):
        return None
    for a, b in zip(skipped, cs):
        cur_ids[b] = ref_ids[a]
    return cur_ids, skipped


def index_moves(exp_co, cur_co):
    """Indices whose key differs, for equal-length channels edited in place (scripts, typed
    values): Blender does not re-sort those arrays until FCurve.update()."""
    f, l = key_span(exp_co, cur_co)
    return [i for i in range(f, l)
            if exp_co[2 * i] != cur_co[2 * i] or exp_co[2 * i + 1] != cur_co[2 * i + 1]]


def time_diff(exp_co, cur_co):
    """Keys inserted and removed, by time: (inserted current indices, removed expected indices,
    pairs (expected index, current index) of keys present in both). The keys equal at both ends
    are matched at C speed; only those between are compared by time."""
    head, tail = common_ends(exp_co, cur_co)
    ne, nc = len(exp_co) // 2, len(cur_co) // 2
    et = {}
    for i in range(head, ne - tail):
        et.setdefault(exp_co[2 * i], i)
    ct = {}
    for i in range(head, nc - tail):
        ct.setdefault(cur_co[2 * i], i)
    inserted = [i for t, i in sorted(ct.items()) if t not in et]
    removed = [i for t, i in sorted(et.items()) if t not in ct]
    common = ([(i, i) for i in range(head)] + [(et[t], ct[t]) for t in sorted(et) if t in ct]
              + [(ne - tail + k, nc - tail + k) for k in range(tail)])
    return inserted, removed, common


def common_ends(a, b):
    """(keys equal at the start, keys equal at the end) of two key arrays of any lengths, found
    by C-speed comparisons of their bytes; the two never overlap."""
    ba, bb = a.tobytes(), b.tobytes()
    w = 2 * a.itemsize
    n = min(len(a), len(b)) // 2
    head = _longest(n, lambda k: ba[:k * w] == bb[:k * w])
    tail = _longest(n - head, lambda k: ba[len(ba) - k * w:] == bb[len(bb) - k * w:])
    return head, tail


def _longest(n, holds):
    """The largest k <= n for which holds(k), given that holds(0) and holds(k) implies holds(j)
    for every j < k (bisection)."""
    lo, hi = 0, n + 1
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if holds(mid):
            lo = mid
        else:
            hi = mid
    return lo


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
