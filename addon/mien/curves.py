# SPDX-License-Identifier: GPL-3.0-or-later
"""Reading and writing a Key's shape-key F-curves: the one reader and the one writer every part
of Mien goes through, and what a check takes of the curve between keys.

A channel is a shape key other than the reference (Basis); its keys are the F-curve
``key_blocks["NAME"].value``. Keys are read and written in bulk (foreach_get and foreach_set of
co and the handles) as flat float32 arrays ``[t0, v0, t1, v1, ...]``, as Blender stores them.

This module needs bpy and compat.py only, nothing else of the add-on: mien_check_export.py, which
mien-check runs inside Blender without the add-on, loads it as mien_curves.py (with compat.py as
mien_compat.py), so Check and mien-check read the same curves the same way.
"""

import array
import ctypes


if __package__:
    from . import compat
else:
    import mien_compat as compat  # noqa: F401  (loaded beside mien_check_export.py)

# Keyframe interpolation (the enum's order, the same in every supported Blender): above BEZIER
# are the easing modes (SINE ... ELASTIC), which no formula of the engine evaluates.
CONSTANT, LINEAR, BEZIER = 0, 1, 2

# The between-key sampling rule, shared by Check and mien-check: a segment the engine cannot
# evaluate exactly (an easing mode, or any segment of a curve with active F-modifiers) is
# evaluated by Blender at every 1/SAMPLES_PER_FRAME frame strictly between its keys.
SAMPLES_PER_FRAME = 4

KEY_PROPERTIES = ("interpolation", "handle_left_type", "handle_right_type", "easing")


def data_path(name):
    return compat.shape_key_path(name)


def channel_blocks(key):
    """The Key's shape keys that are channels: all but the reference key, in the Key's order."""
    ref = key.reference_key
    return [kb for kb in key.key_blocks if kb != ref]


def neutral_value(slider_min, slider_max):
    """A channel's rest value: 0 (the shape key off), clamped into its slider range."""
    return min(max(0.0, slider_min), slider_max)


def shape_key_curves(key):
    """{data path: F-curve} of the Key's curves of shape-key values."""
    return {fc.data_path: fc for fc in compat.key_fcurves(key)
            if fc.array_index == 0 and fc.data_path.startswith("key_blocks[")}


def floats(n):
    return array.array("f", [0.0]) * n  # repetition: no zeroed bytes object made first


def flags(n):
    return array.array("b", [0]) * n


def read_co(fc):
    kp = fc.keyframe_points
    co = floats(2 * len(kp))
    if len(co):
        kp.foreach_get("co", co)
    return co


def _key_array(fc):
    """(address, size in bytes) of fc's key array (its BezTriples) in Blender's memory, or None
    when it has no key or its keys do not lie in one array."""
    kp = fc.keyframe_points
    n = len(kp)
    if n == 0:
        return None
    first = kp[0].as_pointer()
    if n == 1:
        stride = _key_stride[0]
        if stride is None:
            return None
    else:
        stride = kp[1].as_pointer() - first
        if stride <= 0 or kp[n - 1].as_pointer() != first + (n - 1) * stride:
            return None
        _key_stride[0] = stride
    return first, n * stride


# sizeof(BezTriple), seen as the distance of neighbouring keys (the same in every curve)
_key_stride = [None]


def key_array_bytes(fc):
    """A copy of the bytes of fc's key array, or None (see _key_array). The keys' positions are a
    function of these bytes, so equal bytes mean equal keys."""
    where = _key_array(fc)
    return None if where is None else ctypes.string_at(*where)


def _c_memcmp():
    """The C library's memcmp (a compare of Blender's memory without copying it first), or None
    where ctypes cannot find it."""
    for name in (None, "msvcrt"):
        try:
            fn = ctypes.CDLL(name).memcmp
        except (OSError, AttributeError, TypeError):
            continue
        fn.argtypes = (ctypes.c_void_p, ctypes.c_char_p, ctypes.c_size_t)
        fn.restype = ctypes.c_int
        return fn
    return None


_memcmp = _c_memcmp()


def key_array_holds(fc, raw):
    """fc's key array holds exactly the bytes raw (from key_array_bytes)."""
    where = _key_array(fc)
    if where is None or where[1] != len(raw):
        return False
    if _memcmp is None:
        return ctypes.string_at(*where) == raw
    return _memcmp(where[0], raw, where[1]) == 0


class KeyMemo:
    """The keys last read of each F-curve, with the bytes its key array held at that read: while
    the array holds the same bytes its keys are those, and they are not read again (a compare of
    memory is several times cheaper than reading every key through RNA). What finds the one
    changed curve of an update that does not say which curve changed."""

    __slots__ = ("_seen",)

    def __init__(self):
        self._seen = {}  # data path -> (key array bytes, co)

    def read_co(self, fc):
        """read_co(fc), from the memo when fc's key array is unchanged since it was read."""
        seen = self._seen.get(fc.data_path)
        if seen is not None and key_array_holds(fc, seen[0]):
            return array.array("f", seen[1])  # a copy: callers may keep or change it
        co = read_co(fc)
        self.note(fc, co)
        return co

    def note(self, fc, co):
        """co was just read of fc (nothing has run since): remember it with fc's bytes."""
        raw = key_array_bytes(fc)
        if raw is None:
            self._seen.pop(fc.data_path, None)
        else:
            self._seen[fc.data_path] = (raw, array.array("f", co))


def read_sel(fc):
    kp = fc.keyframe_points
    sel = flags(len(kp))
    if len(sel):
        kp.foreach_get("select_control_point", sel)
    return sel


def read_handles(fc):
    """(handle_left, handle_right) of every key, laid out as co."""
    kp = fc.keyframe_points
    hl, hr = floats(2 * len(kp)), floats(2 * len(kp))
    if len(kp):
        kp.foreach_get("handle_left", hl)
        kp.foreach_get("handle_right", hr)
    return hl, hr


def read_fcurve(fc, with_handles=True, with_selection=True):
    """(co, sel, handle_left, handle_right) of every key; the handles None without with_handles,
    sel None without with_selection."""
    co, sel = read_co(fc), read_sel(fc) if with_selection else None
    if not with_handles:
        return co, sel, None, None
    return (co, sel) + read_handles(fc)


def read_key(kp, j):
    """(t, v) of key j of keyframe points kp, or None when it is not selected: a drag's grabbed
    keys are read alone, so a mouse move costs the same on any take."""
    k = kp[j]
    if not k.select_control_point:
        return None
    t, v = k.co
    return t, v


def read_ints(fc, prop):
    kp = fc.keyframe_points
    a = array.array("i", bytes(4 * len(kp)))
    if len(a):
        kp.foreach_get(prop, a)
    return a


def read_full(fc):
    """Everything write_full needs to make an F-curve's keys exactly as they are now."""
    co, sel, hl, hr = read_fcurve(fc)
    out = {"co": co, "hl": hl, "hr": hr, "sel": sel}
    for prop in KEY_PROPERTIES:
        out[prop] = read_ints(fc, prop)
    return out


def resize(fc, n):
    """Give fc exactly n keys: the last ones removed, or new ones added at the end."""
    kp = fc.keyframe_points
    for j in range(len(kp) - 1, n - 1, -1):
        kp.remove(kp[j], fast=True)
    if len(kp) < n:
        kp.add(n - len(kp))


def write_keys(fc, co, hl, hr, sel=None):
    """The one writer: every key's position and handles (and selection) from flat arrays of
    fc's length, in bulk. No FCurve.update(), which would recalculate automatic handles."""
    kp = fc.keyframe_points
    kp.foreach_set("co", co)
    kp.foreach_set("handle_left", hl)
    kp.foreach_set("handle_right", hr)
    if sel is not None:
        kp.foreach_set("select_control_point", sel)


def remove_key_slots(fc, slots):
    """Remove the keys at array indices `slots` (no FCurve.update())."""
    kp = fc.keyframe_points
    for j in sorted(slots, reverse=True):
        kp.remove(kp[j], fast=True)


def insert_key(fc, t, v, free_handles=False):
    """A new key, with the handles Blender gives it (or FREE ones, to be written next)."""
    k = fc.keyframe_points.insert(t, v, options={'FAST'})
    if free_handles:
        k.handle_left_type = 'FREE'
        k.handle_right_type = 'FREE'


def select_keys(fc, sel):
    """Select exactly the keys flagged in sel, with their handles."""
    kp = fc.keyframe_points
    kp.foreach_set("select_control_point", sel)
    kp.foreach_set("select_left_handle", sel)
    kp.foreach_set("select_right_handle", sel)


class _BezTripleHead(ctypes.Structure):
    """The first member of Blender's BezTriple (DNA_curve_types.h): left handle, key and right
    handle, three floats each; unchanged since 2.5."""
    _fields_ = [("vec", (ctypes.c_float * 3) * 3)]


# None until a keyframe's memory has been compared with what RNA reads of it; then whether
# keys may be written in place
_in_place = [None]


def _layout_matches(key):
    """Whether the key's memory holds what RNA says of it (None: cannot tell, all equal)."""
    head = _BezTripleHead.from_address(key.as_pointer())
    rna = (tuple(key.handle_left), tuple(key.co), tuple(key.handle_right))
    if rna[0] == rna[1] == rna[2]:
        return None
    raw = tuple((head.vec[i][0], head.vec[i][1]) for i in range(3))
    return raw == tuple((float(x), float(y)) for x, y in rna)


def write_key(kp, j, co, hl, hr):
    """Key j from the same flat arrays, alone: a drag's few keys cost the same on any take.

    Written in place, as Blender's own transform does, rather than through RNA: an RNA write
    queues an animation notifier after the depsgraph update the drag is handled in, which
    redraws the editor a second time per mouse move, and foreach_set would rewrite the whole
    curve. The in-place write is used only once the memory layout was seen to match RNA's
    values; otherwise RNA writes are used."""
    key = kp[j]
    if _in_place[0] is None:
        _in_place[0] = _layout_matches(key)
    if _in_place[0]:
        head = _BezTripleHead.from_address(key.as_pointer())
        for i, xy in enumerate((hl, co, hr)):
            head.vec[i][0], head.vec[i][1] = xy[2 * j], xy[2 * j + 1]
        return
    key.co = (co[2 * j], co[2 * j + 1])
    key.handle_left = (hl[2 * j], hl[2 * j + 1])
    key.handle_right = (hr[2 * j], hr[2 * j + 1])


def write_full(fc, data):
    """Make an F-curve's keys exactly `data` (from read_full)."""
    resize(fc, len(data["co"]) // 2)
    kp = fc.keyframe_points
    for prop in KEY_PROPERTIES:
        kp.foreach_set(prop, data[prop])
    write_keys(fc, data["co"], data["hl"], data["hr"], data["sel"])


def sample_times(t0, t1, per_frame=SAMPLES_PER_FRAME):
    """The frames strictly between t0 and t1 at which a sampled segment is evaluated."""
    step = 1.0 / per_frame
    out = []
    j = 1
    while t0 + j * step < t1 - 1e-6:
        out.append(t0 + j * step)
        j += 1
    return out


class BetweenKeys:
    """What a check takes of one F-curve beyond its keys (Check's mien_check_curves call and
    mien-check's export alike). ``co`` every key; ``interpolation``, ``handle_left`` and
    ``handle_right`` when some segment is Bezier and exact (no active F-modifier), else None;
    ``samples`` flat [frame, value, ...] by fc.evaluate under the sampling rule above;
    ``modified``: active F-modifiers change the curve, so every segment is sampled."""

    __slots__ = ("co", "interpolation", "handle_left", "handle_right", "samples", "modified")

    def __init__(self, fc, per_frame=SAMPLES_PER_FRAME):
        co = read_co(fc)
        n = len(co) // 2
        interp = read_ints(fc, "interpolation")
        self.co = co
        self.modified = any(not m.mute for m in fc.modifiers)
        self.interpolation = self.handle_left = self.handle_right = None
        if not self.modified and BEZIER in interp[:n - 1]:
            _co, _sel, self.handle_left, self.handle_right = read_fcurve(fc)
            self.interpolation = interp
        self.samples = array.array("d")
        for j in range(n - 1):
            if not self.modified and interp[j] <= BEZIER:
                continue  # constant and linear stay between their keys; Bezier is exact
            for t in sample_times(co[2 * j], co[2 * j + 2], per_frame):
                self.samples.append(t)
                self.samples.append(fc.evaluate(t))
