# SPDX-License-Identifier: GPL-3.0-or-later
"""ctypes binding of libmien's C ABI (native/include/mien/mien.h).

Independent of bpy: this module can be imported by any Python 3.10+. Every C function of the
header is declared here with its exact signature. Failing calls raise MienError, carrying the
status and mien_last_error(). native_library finds the library ($MIEN_LIBRARY, the add-on's
``lib/`` folder, the extension's user folder) and checks it; load() never raises: when no
library fits, ``load_error()`` names each file tried, why it failed and how to fix it.
"""

import array
import ctypes
import json
import os
from ctypes import (POINTER, byref, c_char_p, c_double, c_float, c_int32, c_int64, c_uint32,
                    c_uint64, c_void_p)

if __package__:
    from . import native_library
else:
    # Loaded as a file of its own, without the add-on package (native/bench/kiwi_compare.py):
    # its sibling module by path.
    import importlib.util as _importlib_util
    _spec = _importlib_util.spec_from_file_location(
        "mien_native_library", os.path.join(os.path.dirname(os.path.abspath(__file__)),
                                            "native_library.py"))
    native_library = _importlib_util.module_from_spec(_spec)
    _spec.loader.exec_module(native_library)

ABI_VERSION = 1  # MIEN_ABI_VERSION this binding was written against

# mien_status
OK = 0
ERROR_INVALID_ARGUMENT = 1
ERROR_NOT_FOUND = 2
ERROR_CONFLICT = 3
ERROR_GAVE_UP = 4
ERROR_PARSE = 5
ERROR_IO = 6
ERROR_BUFFER_TOO_SMALL = 7
ERROR_INTERNAL = 99
STATUS_NAMES = {
    OK: "MIEN_OK", ERROR_INVALID_ARGUMENT: "MIEN_ERROR_INVALID_ARGUMENT",
    ERROR_NOT_FOUND: "MIEN_ERROR_NOT_FOUND", ERROR_CONFLICT: "MIEN_ERROR_CONFLICT",
    ERROR_GAVE_UP: "MIEN_ERROR_GAVE_UP", ERROR_PARSE: "MIEN_ERROR_PARSE",
    ERROR_IO: "MIEN_ERROR_IO", ERROR_BUFFER_TOO_SMALL: "MIEN_ERROR_BUFFER_TOO_SMALL",
    ERROR_INTERNAL: "MIEN_ERROR_INTERNAL",
}

# blocking policy flags
BLOCK_LOCAL = 1 << 0
BLOCK_LEFT_TO_RIGHT = 1 << 1
BLOCK_KEEP_TIMING = 1 << 2
BLOCK_KEEP_VALUES = 1 << 3
BLOCK_KEEP_VIOLATIONS = 1 << 4  # repair what the edit breaks, not what was broken before

# mien_cp_requirements
BINDING_ANY = 0
BINDING_VIOLATED = 1

# variable status
VAR_SET = 0
VAR_BLOCKING = 1
VAR_FROZEN = 2
VAR_FREE = 3

DRAG_STOP_AT_BOUNDARY = 1 << 0

CHOICE_DEFAULT = 0
CHOICE_RANDOM = 1
CHOICE_BEST = 2

# local constraint kinds, with the number of CPs each takes (-1: two or more)
LOCAL_TIME_RANGE = 0
LOCAL_VALUE_RANGE = 1
LOCAL_TIME_DIFF = 2
LOCAL_VALUE_DIFF = 3
LOCAL_VALUE_RATIO = 4
LOCAL_DURATION_RATIO = 5
LOCAL_SPEED = 6
LOCAL_SAME_TIME = 7
LOCAL_ARITY = {LOCAL_TIME_RANGE: 1, LOCAL_VALUE_RANGE: 1, LOCAL_TIME_DIFF: 2,
               LOCAL_VALUE_DIFF: 2, LOCAL_VALUE_RATIO: 2, LOCAL_DURATION_RATIO: 4,
               LOCAL_SPEED: 2, LOCAL_SAME_TIME: -1}


class MienError(Exception):
    """A libmien call failed: ``status`` is the mien_status, ``message`` mien_last_error()."""

    def __init__(self, function, status, message):
        self.function = function
        self.status = status
        self.message = message
        super().__init__("%s: %s (%s)" % (function, message or "no message",
                                          STATUS_NAMES.get(status, status)))


class ConflictError(MienError):
    """MIEN_ERROR_CONFLICT: no acceptable repair; ``conflict`` is mien_conflict_json's dict."""

    def __init__(self, function, status, message, conflict):
        super().__init__(function, status, message)
        self.conflict = conflict or {}

    @property
    def requirements(self):
        return list(self.conflict.get("requirements", []))


class ModelOptions(ctypes.Structure):
    _fields_ = [("time_step", c_double), ("value_step", c_double), ("time_min", c_double),
                ("time_max", c_double), ("fps", c_double), ("search_budget", c_int64)]


class BlockingPolicy(ctypes.Structure):
    _fields_ = [("flags", c_uint32), ("window", c_double)]


_P = c_void_p  # opaque model / edit pointers
_pd = POINTER(c_double)
_pi32 = POINTER(c_int32)
_pi64 = POINTER(c_int64)

# Keyframe interpolation of a segment (mien_check_curve.interpolation); above BEZIER: easing
INTERP_CONSTANT = 0
INTERP_LINEAR = 1
INTERP_BEZIER = 2


class CheckCurve(ctypes.Structure):
    """mien_check_curve: one channel's F-curve for mien_check_curves."""
    _fields_ = [("channel", c_int32), ("n", c_int32), ("co", _pd), ("handle_left", _pd),
                ("handle_right", _pd), ("interpolation", _pi32), ("m", c_int32), ("samples", _pd)]

# name: (restype, argtypes). restype None for void; c_int32 for mien_status.
_SIGNATURES = {
    "mien_abi_version": (c_uint32, []),
    "mien_version_string": (c_char_p, []),
    "mien_last_error": (c_char_p, []),
    "mien_memory_kept": (c_int64, []),
    "mien_memory_release": (None, []),
    "mien_model_options_default": (None, [POINTER(ModelOptions)]),
    "mien_model_create": (c_int32, [POINTER(ModelOptions), POINTER(_P)]),
    "mien_model_destroy": (None, [_P]),
    "mien_channel_add": (c_int32, [_P, c_char_p, c_double, c_double, c_double, _pi32]),
    "mien_channel_count": (c_int32, [_P, _pi32]),
    "mien_channel_find": (c_int32, [_P, c_char_p, _pi32]),
    "mien_channel_name": (c_int32, [_P, c_int32, POINTER(c_char_p)]),
    "mien_channel_cp_count": (c_int32, [_P, c_int32, _pi32]),
    "mien_channel_get_cps": (c_int32, [_P, c_int32, _pi64, _pd, _pd, c_int32]),
    "mien_channel_set_cps": (c_int32, [_P, c_int32, _pd, _pd, c_int32, _pi64]),
    "mien_channels_set_keys": (c_int32, [_P, c_int32, _pi32, POINTER(POINTER(c_float)), _pi32, _pi64]),
    "mien_cp_channel": (c_int32, [_P, c_int64, _pi32]),
    "mien_cp_get": (c_int32, [_P, c_int64, _pd, _pd]),
    "mien_cp_requirements": (c_int32, [_P, _pi64, c_int32, c_int32, _pi64, c_int32, _pi32]),
    "mien_model_propagate": (c_int32, [_P]),
    "mien_channel_get_feasible": (c_int32, [_P, c_int32, _pd, _pd, _pd, _pd, c_int32]),
    "mien_drag_begin": (c_int32, [_P, _pi64, c_int32, POINTER(BlockingPolicy), POINTER(_P)]),
    "mien_drag_feasible": (c_int32, [_P, _pd, _pd, _pd, _pd, c_int32]),
    "mien_drag_update": (c_int32, [_P, _pd, _pd, c_int32, c_uint32, _pd]),
    "mien_edit_status_count": (c_int32, [_P, _pi32]),
    "mien_edit_status": (c_int32, [_P, _pi64, _pi32, _pi32, c_int32]),
    "mien_edit_change_count": (c_int32, [_P, _pi32]),
    "mien_edit_changes": (c_int32, [_P, _pi64, _pd, _pd, c_int32]),
    "mien_edit_commit": (c_int32, [_P]),
    "mien_edit_cancel": (None, [_P]),
    "mien_change": (c_int32, [_P, _pi64, _pd, _pd, c_int32, POINTER(BlockingPolicy)]),
    "mien_cp_insert": (c_int32, [_P, c_int32, c_double, c_double, POINTER(BlockingPolicy), _pi64]),
    "mien_cp_remove": (c_int32, [_P, c_int64, POINTER(BlockingPolicy)]),
    "mien_model_changed_channels": (c_int32, [_P, _pi32, c_int32, _pi32]),
    "mien_insertion_region": (c_int32, [_P, c_int32, c_double, c_double, _pd, _pd, _pd,
                                        c_int32, _pi32]),
    "mien_solve": (c_int32, [_P, c_int32, c_uint64, POINTER(_P)]),
    "mien_solve_keeping": (c_int32, [_P, c_int32, c_uint64, c_uint32, c_double, POINTER(c_int64), c_int32,
                                     POINTER(_P)]),
    "mien_conflict_json": (c_int32, [_P, POINTER(c_char_p)]),
    "mien_requirements_load_file": (c_int32, [_P, c_char_p]),
    "mien_requirements_load_string": (c_int32, [_P, c_char_p, c_char_p]),
    "mien_set_posed": (c_int32, [_P, c_char_p, c_int32]),
    "mien_source_posed": (c_int32, [_P, c_char_p, c_int32]),
    "mien_requirement_posed": (c_int32, [_P, c_int64, c_int32]),
    "mien_requirement_remove": (c_int32, [_P, c_int64]),
    "mien_requirements_json": (c_int32, [_P, POINTER(c_char_p)]),
    "mien_rig_map": (c_int32, [_P, c_char_p, c_char_p]),
    "mien_local_add": (c_int32, [_P, c_char_p, c_int32, _pi64, c_int32, c_double, c_double,
                                 POINTER(BlockingPolicy), _pi64]),
    "mien_expressions_load": (c_int32, [_P, c_char_p]),
    "mien_expressions_json": (c_int32, [_P, POINTER(c_char_p)]),
    "mien_expression_insert": (c_int32, [_P, c_char_p, c_double, c_int32, c_uint64, c_double,
                                         POINTER(BlockingPolicy), _pi64]),
    "mien_action_remove": (c_int32, [_P, c_int64]),
    "mien_actions_json": (c_int32, [_P, POINTER(c_char_p)]),
    "mien_check_json": (c_int32, [_P, POINTER(c_char_p)]),
    "mien_check_samples": (c_int32, [_P, c_int32, _pd, _pd, c_int32]),
    "mien_check_curves": (c_int32, [_P, POINTER(CheckCurve), c_int32]),
    "mien_state_json": (c_int32, [_P, POINTER(c_char_p)]),
    "mien_state_restore": (c_int32, [_P, c_char_p]),
}

# ---- selections: copy and paste, scaling, repetition (paper 3.6) ----
PASTE_OVERWRITE_RANGE = 1 << 0
PASTE_PAIR_IN_ORDER = 1 << 1
PASTE_PLAIN = 1 << 2
SCALE_VALUE_AROUND_NEUTRAL = 1 << 0
SCALE_FIT = 1 << 1
SCALE_STOP_AT_BOUNDARY = 1 << 2
REPEAT_REPLACE_KEYS = 1 << 0


class PasteOptions(ctypes.Structure):
    _fields_ = [("start", c_double), ("duration", c_double), ("flags", c_uint32),
                ("targets", _pi32), ("n_targets", c_int32), ("profiles_json", c_char_p)]


class Scale(ctypes.Structure):
    _fields_ = [("time_factor", c_double), ("time_pivot", c_double), ("value_factor", c_double),
                ("value_pivot", c_double), ("flags", c_uint32)]


_SIGNATURES.update({
    "mien_channel_profile": (c_int32, [_P, c_int32, _pd, _pd, _pd]),
    "mien_selection_copy": (c_int32, [_P, _pi64, c_int32, POINTER(c_char_p)]),
    "mien_paste_options_default": (None, [POINTER(PasteOptions)]),
    "mien_selection_paste": (c_int32, [_P, c_char_p, POINTER(PasteOptions), POINTER(BlockingPolicy),
                                       POINTER(c_char_p)]),
    "mien_selection_scale": (c_int32, [_P, _pi64, c_int32, POINTER(Scale), POINTER(BlockingPolicy),
                                       _pd]),
    "mien_selection_scale_range": (c_int32, [_P, _pi64, c_int32, POINTER(Scale),
                                             POINTER(BlockingPolicy), c_double, _pd]),
    "mien_selection_scale_preview": (c_int32, [_P, _pi64, c_int32, POINTER(Scale),
                                               POINTER(BlockingPolicy), _pd]),
    "mien_selection_scale_preview_end": (c_int32, [_P, c_int32]),
    "mien_expression_repeat": (c_int32, [_P, c_char_p, c_double, c_double, c_double, c_double,
                                         c_int32, c_uint64, c_double, c_uint32,
                                         POINTER(BlockingPolicy), POINTER(c_char_p)]),
})

_lib = None
_load_error = ""
_load_tried = ""
_library_path = ""


def addon_library_path():
    """Where the add-on carries its own copy of the library."""
    return os.path.join(os.path.dirname(os.path.abspath(__file__)), "lib",
                        native_library.library_file_name())


def candidate_paths():
    """The files load() tries, in order (native_library.candidate_paths says which)."""
    return [p for p, _ in native_library.candidate_paths(
        os.path.dirname(os.path.abspath(__file__)), __package__)]


def load(path=None):
    """Load libmien once. Returns True on success; otherwise load_error() explains."""
    global _lib, _load_error, _load_tried, _library_path
    if _lib is not None and path is None:
        return True
    _lib = None
    try:
        _lib, _library_path = native_library.load_first(
            [path] if path else candidate_paths(), ABI_VERSION, _SIGNATURES)
    except native_library.LoadFailure as e:
        tag = native_library.platform_tag() or "this platform"
        _load_tried = str(e)
        _load_error = (_load_tried +
                       ". Fix: install the Mien extension built for %s (mien-VERSION-%s.zip), or "
                       "build libmien (cmake --build BUILD --target mien) and copy %s into the "
                       "add-on's lib/ folder (%s), or set MIEN_LIBRARY to its path before "
                       "starting Blender; then press Reload Library in the Mien panel."
                       % (tag, tag, native_library.library_file_name(),
                          os.path.dirname(addon_library_path())))
        return False
    _load_error = _load_tried = ""
    return True


def unload():
    global _lib
    _lib = None


def available():
    return _lib is not None


def load_error():
    return _load_error


def load_error_short():
    """load_error() without the fix: what was tried and why it failed (for a report popup,
    which shows one line; the panel and the console give the whole text)."""
    return _load_tried or _load_error


def library_path():
    return _library_path


def lib():
    if _lib is None:
        raise MienError("load", ERROR_IO, _load_error or "libmien is not loaded")
    return _lib


def version_string():
    return lib().mien_version_string().decode()


def abi_version():
    return int(lib().mien_abi_version())


def kept_memory():
    """Bytes of freed models' large blocks the library keeps for the next model (a model built
    again then needs no fresh pages from the system)."""
    return int(lib().mien_memory_kept())


def release_kept_memory():
    """Give those blocks back to the system: for when no model is to be built soon."""
    lib().mien_memory_release()


def _c_array(values, typecode, ctype):
    """A ctypes array over the numbers in `values`, in bulk: an array(typecode) is used as it
    is, any other sequence is converted to one (the ctypes array keeps it alive)."""
    a = values if isinstance(values, array.array) and values.typecode == typecode else array.array(typecode, values)
    return (ctype * len(a)).from_buffer(a)


def _dbl(values):
    return _c_array(values, "d", c_double) if len(values) else (c_double * 1)()


def _i64(values):
    return _c_array(values, "q", c_int64) if len(values) else (c_int64 * 1)()


def _array_ptr(values, keep, typecode, ctype):
    """A ctype* over `values` (as _c_array), kept alive in `keep`; None for a missing or
    empty one."""
    if values is None or len(values) == 0:
        return None
    a = _c_array(values, typecode, ctype)
    keep.append(a)
    return ctypes.cast(a, POINTER(ctype))


def _dbuf(values, keep):
    return _array_ptr(values, keep, "d", c_double)


def _i32buf(values, keep):
    return _array_ptr(values, keep, "i", c_int32)


# Native objects alive, by kind: what the leak tests count after failing calls.
_live = {"models": 0, "edits": 0}


def live_objects():
    """{"models": n, "edits": m}: the mien_model and mien_edit objects not yet destroyed."""
    return dict(_live)


def policy_struct(flags=BLOCK_LOCAL, window=24.0):
    return BlockingPolicy(int(flags), float(window))


class Model:
    """A mien_model*. Destroyed with close() or when collected."""

    def __init__(self, time_step=None, value_step=None, fps=None, time_min=None, time_max=None,
                 search_budget=None):
        L = lib()
        opts = ModelOptions()
        L.mien_model_options_default(byref(opts))
        for name, v in (("time_step", time_step), ("value_step", value_step), ("fps", fps),
                        ("time_min", time_min), ("time_max", time_max),
                        ("search_budget", search_budget)):
            if v is not None:
                setattr(opts, name, v)
        self._lib = L
        self._h = _P()
        self._check("mien_model_create", L.mien_model_create(byref(opts), byref(self._h)))
        _live["models"] += 1

    # ---- plumbing ----
    def _check(self, fn, status):
        if status == OK:
            return
        msg = self._lib.mien_last_error().decode("utf-8", "replace")
        if status == ERROR_CONFLICT:
            raise ConflictError(fn, status, msg, self.conflict())
        raise MienError(fn, status, msg)

    def _string(self, fn_name):
        out = c_char_p()
        self._check(fn_name, getattr(self._lib, fn_name)(self._h, byref(out)))
        return (out.value or b"").decode("utf-8", "replace")

    def _json(self, fn_name):
        text = self._string(fn_name)
        return json.loads(text) if text else {}

    def close(self):
        h, self._h = self._h, None
        if h:
            self._lib.mien_model_destroy(h)
            _live["models"] -= 1

    def __del__(self):
        if getattr(self, "_h", None):  # not when mien_model_create failed
            self.close()

    # ---- channels and CPs ----
    def channel_add(self, name, value_min, value_max, neutral):
        out = c_int32()
        self._check("mien_channel_add", self._lib.mien_channel_add(
            self._h, name.encode(), value_min, value_max, neutral, byref(out)))
        return out.value

    def channel_count(self):
        out = c_int32()
        self._check("mien_channel_count", self._lib.mien_channel_count(self._h, byref(out)))
        return out.value

    def channel_name(self, channel):
        out = c_char_p()
        self._check("mien_channel_name", self._lib.mien_channel_name(self._h, channel, byref(out)))
        return out.value.decode()

    def channel_cp_count(self, channel):
        out = c_int32()
        self._check("mien_channel_cp_count",
                    self._lib.mien_channel_cp_count(self._h, channel, byref(out)))
        return out.value

    def channel_get_cps(self, channel):
        """(ids, times, values) as lists, ordered by time."""
        n = self.channel_cp_count(channel)
        ids = (c_int64 * max(n, 1))()
        ts = (c_double * max(n, 1))()
        vs = (c_double * max(n, 1))()
        self._check("mien_channel_get_cps",
                    self._lib.mien_channel_get_cps(self._h, channel, ids, ts, vs, n))
        return list(ids[:n]), list(ts[:n]), list(vs[:n])

    def channel_set_cps(self, channel, times, values):
        n = len(times)
        if len(values) != n:
            raise ValueError("times and values differ in length")
        ids = (c_int64 * max(n, 1))()
        self._check("mien_channel_set_cps", self._lib.mien_channel_set_cps(
            self._h, channel, _dbl(times), _dbl(values), n, ids))
        return list(ids[:n])

    def channels_set_keys(self, channels, keys):
        """Load several channels in one change (mien_channels_set_keys). keys: per channel an
        array("f") of [t0, v0, t1, v1, ...] as Blender stores keys, used without a copy.
        Returns the first CP id of each channel (its keys' ids follow it in time order; -1 for
        a channel given no key)."""
        n = len(channels)
        if len(keys) != n:
            raise ValueError("channels and keys differ in length")
        pointers = (POINTER(c_float) * max(n, 1))()
        counts = (c_int32 * max(n, 1))()
        held = []  # the ctypes views over the arrays, alive until the call returns
        for i, co in enumerate(keys):
            if len(co) % 2:
                raise ValueError("keys of channel %d: an odd number of floats" % channels[i])
            counts[i] = len(co) // 2
            if len(co):
                view = _c_array(co, "f", c_float)
                held.append(view)
                pointers[i] = ctypes.cast(view, POINTER(c_float))
        first = (c_int64 * max(n, 1))()
        self._check("mien_channels_set_keys", self._lib.mien_channels_set_keys(
            self._h, n, (c_int32 * max(n, 1))(*channels), pointers, counts, first))
        return list(first[:n])

    def cp_get(self, cp):
        t, v = c_double(), c_double()
        self._check("mien_cp_get", self._lib.mien_cp_get(self._h, cp, byref(t), byref(v)))
        return t.value, v.value

    def cp_requirements(self, cps, violated=False):
        """Ids of the posed requirements binding any of the CPs (violated: only those broken
        there now), ascending."""
        cps = list(cps)
        arr = (c_int64 * max(len(cps), 1))(*cps)
        which = BINDING_VIOLATED if violated else BINDING_ANY
        n = c_int32()
        self._check("mien_cp_requirements", self._lib.mien_cp_requirements(
            self._h, arr, len(cps), which, None, 0, byref(n)))
        out = (c_int64 * max(n.value, 1))()
        self._check("mien_cp_requirements", self._lib.mien_cp_requirements(
            self._h, arr, len(cps), which, out, n.value, byref(n)))
        return list(out[:n.value])

    # ---- feasibility ----
    def propagate(self):
        self._check("mien_model_propagate", self._lib.mien_model_propagate(self._h))

    # ---- edits ----
    def drag_begin(self, cps, flags=BLOCK_LOCAL, window=24.0):
        pol = policy_struct(flags, window)
        out = _P()
        self._check("mien_drag_begin", self._lib.mien_drag_begin(
            self._h, _i64(cps), len(cps), byref(pol), byref(out)))
        return Edit(self, out, list(cps))

    def change(self, cps, times, values, flags=BLOCK_LOCAL, window=24.0):
        pol = policy_struct(flags, window)
        self._check("mien_change", self._lib.mien_change(
            self._h, _i64(cps), _dbl(times), _dbl(values), len(cps), byref(pol)))

    def cp_insert(self, channel, time, value, flags=BLOCK_LOCAL, window=24.0):
        pol = policy_struct(flags, window)
        out = c_int64()
        self._check("mien_cp_insert", self._lib.mien_cp_insert(
            self._h, channel, time, value, byref(pol), byref(out)))
        return out.value

    def cp_remove(self, cp, flags=BLOCK_LOCAL, window=24.0):
        pol = policy_struct(flags, window)
        self._check("mien_cp_remove", self._lib.mien_cp_remove(self._h, cp, byref(pol)))

    def changed_channels(self):
        cap = max(self.channel_count(), 1)
        out = (c_int32 * cap)()
        n = c_int32()
        self._check("mien_model_changed_channels",
                    self._lib.mien_model_changed_channels(self._h, out, cap, byref(n)))
        return list(out[:n.value])

    def insertion_region(self, channel, t_from, t_to, capacity=None):
        """[(time, vmin, vmax)] per time grid point; vmin > vmax where nothing fits."""
        if capacity is None:
            capacity = int(abs(t_to - t_from)) + 2
        for _ in range(3):
            ts = (c_double * capacity)()
            lo = (c_double * capacity)()
            hi = (c_double * capacity)()
            n = c_int32()
            st = self._lib.mien_insertion_region(self._h, channel, t_from, t_to, ts, lo, hi,
                                                 capacity, byref(n))
            if st == ERROR_BUFFER_TOO_SMALL and n.value > capacity:
                capacity = n.value
                continue
            self._check("mien_insertion_region", st)
            return [(ts[i], lo[i], hi[i]) for i in range(n.value)]
        raise MienError("mien_insertion_region", ERROR_BUFFER_TOO_SMALL, "buffer kept growing")

    def solve(self, choice=CHOICE_BEST, seed=0):
        out = _P()
        self._check("mien_solve", self._lib.mien_solve(self._h, choice, seed, byref(out)))
        return Edit(self, out, [])

    def solve_keeping(self, flags, from_time=0.0, kept=(), choice=CHOICE_BEST, seed=0):
        """A solution that keeps what `flags` (KEEP_TIMING, KEEP_VALUES, LEFT_TO_RIGHT from
        `from_time`) and the `kept` CPs protect."""
        out = _P()
        ids = _i64(list(kept))
        self._check("mien_solve_keeping", self._lib.mien_solve_keeping(
            self._h, choice, seed, int(flags), float(from_time), ids, len(kept), byref(out)))
        return Edit(self, out, [])

    def conflict(self):
        out = c_char_p()
        if self._lib.mien_conflict_json(self._h, byref(out)) != OK or not out.value:
            return {}
        try:
            return json.loads(out.value.decode("utf-8", "replace"))
        except ValueError:
            return {"message": out.value.decode("utf-8", "replace")}

    # ---- requirements ----
    def requirements_load_file(self, path):
        self._check("mien_requirements_load_file",
                    self._lib.mien_requirements_load_file(self._h, os.fsencode(path)))

    def requirements_load_string(self, text, origin):
        self._check("mien_requirements_load_string", self._lib.mien_requirements_load_string(
            self._h, text.encode(), origin.encode()))

    def set_posed(self, set_name, posed):
        self._check("mien_set_posed", self._lib.mien_set_posed(self._h, set_name.encode(), int(bool(posed))))

    def source_posed(self, source, posed):
        self._check("mien_source_posed",
                    self._lib.mien_source_posed(self._h, source.encode(), int(bool(posed))))

    def requirements(self):
        return self._json("mien_requirements_json")

    def local_add(self, name, kind, cps, lo, hi, flags=BLOCK_LOCAL, window=24.0):
        pol = policy_struct(flags, window)
        out = c_int64()
        self._check("mien_local_add", self._lib.mien_local_add(
            self._h, name.encode(), kind, _i64(cps), len(cps), lo, hi, byref(pol), byref(out)))
        return out.value

    # ---- expressions ----
    def expressions_load(self, path):
        self._check("mien_expressions_load",
                    self._lib.mien_expressions_load(self._h, os.fsencode(path)))

    def expressions(self):
        return self._json("mien_expressions_json")

    def expression_insert(self, name, start, choice=CHOICE_DEFAULT, seed=0, intensity=1.0,
                          flags=BLOCK_LOCAL, window=24.0):
        pol = policy_struct(flags, window)
        out = c_int64()
        self._check("mien_expression_insert", self._lib.mien_expression_insert(
            self._h, name.encode(), start, choice, seed, intensity, byref(pol), byref(out)))
        return out.value

    def actions(self):
        return self._json("mien_actions_json")

    # ---- checking ----
    def check(self):
        return self._json("mien_check_json")

    def check_curves(self, curves):
        """Between-key check from F-curves, every channel in one mien_check_curves call: the
        exact extremes of their Bezier segments and the given samples are checked by the next
        check(). curves: (channel, co, handle_left, handle_right, interpolation, samples) each;
        co, the handles and samples flat [frame, value, ...] sequences (array('f') from
        foreach_get is fine), the handles and interpolation None when no segment is evaluated
        natively (interpolation INTERP_*, one per key), samples possibly empty."""
        curves = list(curves)
        keep = []
        arr = (CheckCurve * max(len(curves), 1))()
        for i, (channel, co, hl, hr, interp, samples) in enumerate(curves):
            c = arr[i]
            c.channel = channel
            c.n = len(co) // 2
            c.co = _dbuf(co, keep)
            c.handle_left = _dbuf(hl, keep)
            c.handle_right = _dbuf(hr, keep)
            c.interpolation = _i32buf(interp, keep)
            c.m = len(samples) // 2 if samples is not None else 0
            c.samples = _dbuf(samples, keep)
        self._check("mien_check_curves", self._lib.mien_check_curves(self._h, arr, len(curves)))

    # ---- persistence ----
    def state_json(self):
        return self._string("mien_state_json")

    def state_restore(self, text):
        self._check("mien_state_restore", self._lib.mien_state_restore(self._h, text.encode()))

    # ---- selections: copy and paste, scaling, repetition ----
    def _out_json(self, fn, *args):
        out = c_char_p()
        self._check(fn, getattr(self._lib, fn)(self._h, *args, byref(out)))
        text = (out.value or b"").decode("utf-8", "replace")
        return json.loads(text) if text else {}

    def channel_profile(self, channel):
        """(min, neutral, max) that copy and paste map channel's values between."""
        out = [c_double(0.0) for _ in range(3)]
        self._check("mien_channel_profile", self._lib.mien_channel_profile(self._h, channel, *map(byref, out)))
        return tuple(x.value for x in out)

    def selection_copy(self, cps):
        """The CPs as a clip (a dict: the JSON of mien_selection_copy)."""
        return self._out_json("mien_selection_copy", _i64(cps), len(cps))

    def selection_paste(self, clip, start, duration=0.0, flags=PASTE_OVERWRITE_RANGE, targets=(),
                        profiles=None, policy_flags=BLOCK_LOCAL, window=24.0):
        """Paste a clip (dict or JSON text); returns mien_selection_paste's result dict."""
        text = clip if isinstance(clip, str) else json.dumps(clip)
        opts = PasteOptions()
        self._lib.mien_paste_options_default(byref(opts))
        opts.start, opts.duration, opts.flags = float(start), float(duration), int(flags)
        keep = _c_array(list(targets), "i", c_int32) if targets else None
        opts.targets = ctypes.cast(keep, _pi32) if keep is not None else None
        opts.n_targets = len(targets)
        opts.profiles_json = json.dumps(profiles).encode() if profiles else None
        pol = policy_struct(policy_flags, window)
        return self._out_json("mien_selection_paste", text.encode(), byref(opts), byref(pol))

    def _scaled(self, function, cps, factors, flags, policy_flags, window):
        spec = Scale(*factors, int(flags))
        pol = policy_struct(policy_flags, window)
        reached = c_double(0.0)
        self._check(function, getattr(self._lib, function)(
            self._h, _i64(cps), len(cps), byref(spec), byref(pol), byref(reached)))
        return reached.value

    def selection_scale(self, cps, time_factor=1.0, time_pivot=0.0, value_factor=1.0,
                        value_pivot=0.0, flags=0, policy_flags=BLOCK_LOCAL, window=24.0):
        """Returns the fraction of the way to the factors that was made (1 = all)."""
        return self._scaled("mien_selection_scale", cps,
                            (time_factor, time_pivot, value_factor, value_pivot),
                            flags, policy_flags, window)

    def selection_scale_range(self, cps, time_pivot=0.0, value_pivot=0.0, flags=0, limit=16.0,
                              policy_flags=BLOCK_LOCAL, window=24.0):
        """(time_lo, time_hi, value_lo, value_hi): the feasible factors."""
        spec = Scale(1.0, time_pivot, 1.0, value_pivot, int(flags))
        pol = policy_struct(policy_flags, window)
        out = (c_double * 4)()
        self._check("mien_selection_scale_range", self._lib.mien_selection_scale_range(
            self._h, _i64(cps), len(cps), byref(spec), byref(pol), float(limit), out))
        return tuple(out)

    def selection_scale_preview(self, cps, time_factor=1.0, time_pivot=0.0, value_factor=1.0,
                                value_pivot=0.0, flags=0, policy_flags=BLOCK_LOCAL, window=24.0):
        """Scale from the state before the first preview, up to the boundary; the change stays
        open until selection_scale_preview_end. Returns the fraction of the way made."""
        return self._scaled("mien_selection_scale_preview", cps,
                            (time_factor, time_pivot, value_factor, value_pivot),
                            flags, policy_flags, window)

    def selection_scale_preview_end(self, keep):
        """Keep the open preview, or take it back exactly."""
        self._check("mien_selection_scale_preview_end",
                    self._lib.mien_selection_scale_preview_end(self._h, 1 if keep else 0))

    def expression_repeat(self, name, start, end, min_interval, max_interval,
                          choice=CHOICE_DEFAULT, seed=0, intensity=1.0, flags=BLOCK_LOCAL,
                          window=24.0, replace_keys=False):
        """Returns {"actions", "spacing", "starts"}. replace_keys: each occurrence replaces the
        keys of its channels within its span."""
        pol = policy_struct(flags, window)
        return self._out_json("mien_expression_repeat", name.encode(), float(start), float(end),
                              float(min_interval), float(max_interval), int(choice), int(seed),
                              float(intensity), REPEAT_REPLACE_KEYS if replace_keys else 0,
                              byref(pol))


class Edit:
    """A mien_edit*: a pending drag, repair or solution. Commit or cancel it."""

    def __init__(self, model, handle, grabbed):
        self.model = model
        self._lib = model._lib
        self._h = handle
        self.grabbed = grabbed
        _live["edits"] += 1

    def _check(self, fn, status):
        self.model._check(fn, status)

    @property
    def alive(self):
        return bool(self._h)

    def feasible(self):
        """Per grabbed CP: (tmin, tmax, vmin, vmax)."""
        n = len(self.grabbed)
        arrs = [(c_double * max(n, 1))() for _ in range(4)]
        self._check("mien_drag_feasible", self._lib.mien_drag_feasible(self._h, *arrs, n))
        return [(arrs[0][i], arrs[1][i], arrs[2][i], arrs[3][i]) for i in range(n)]

    def update(self, times, values, flags=DRAG_STOP_AT_BOUNDARY):
        """Returns how far along the move the repair got (1 = all the way)."""
        reached = c_double(0.0)
        self._check("mien_drag_update", self._lib.mien_drag_update(
            self._h, _dbl(times), _dbl(values), len(times), flags, byref(reached)))
        return reached.value

    def _per_cp(self, count_fn, fill_fn, item):
        """{cp: (a, b)} from a count call and a call filling the CPs and two arrays of `item`."""
        n = c_int32()
        self._check(count_fn, getattr(self._lib, count_fn)(self._h, byref(n)))
        k = n.value
        cps = (c_int64 * max(k, 1))()
        a = (item * max(k, 1))()
        b = (item * max(k, 1))()
        self._check(fill_fn, getattr(self._lib, fill_fn)(self._h, cps, a, b, k))
        return {cps[i]: (a[i], b[i]) for i in range(k)}

    def statuses(self):
        """{cp: (time_status, value_status)}; CPs not listed are blocking."""
        return self._per_cp("mien_edit_status_count", "mien_edit_status", c_int32)

    def changes(self):
        """{cp: (time, value)} for CPs whose time or value differ from the model."""
        return self._per_cp("mien_edit_change_count", "mien_edit_changes", c_double)

    def commit(self):
        """Write the result into the model. The edit is gone afterwards, committed or not: a
        failed commit (raising MienError) leaves the model unchanged and destroys the edit."""
        if not self._h:
            raise MienError("mien_edit_commit", ERROR_INVALID_ARGUMENT,
                            "the edit was committed or cancelled already")
        status = self._lib.mien_edit_commit(self._h)
        if status == OK:  # mien_edit_commit destroyed it
            self._h = None
            _live["edits"] -= 1
            return
        try:
            self._check("mien_edit_commit", status)
        finally:
            self.cancel()

    def cancel(self):
        h, self._h = self._h, None
        if h:
            self._lib.mien_edit_cancel(h)
            _live["edits"] -= 1

    def __del__(self):
        self.cancel()


# ---- lip-sync from speech timing tracks (mien.h's lip-sync block) ----
_SIGNATURES.update({
    "mien_lipsync_read": (c_int32, [_P, c_char_p, c_char_p, c_double, POINTER(c_char_p)]),
    "mien_lipsync_insert": (c_int32, [_P, c_char_p, c_char_p, c_double, c_int32, c_uint64,
                                      POINTER(c_char_p)]),
    "mien_lipsync_remove": (c_int32, [_P, c_char_p]),
    "mien_lipsync_check": (c_int32, [_P, c_char_p, c_char_p, c_double, POINTER(c_char_p)]),
})


def _lipsync_json(model, fn, *args):
    out = c_char_p()
    model._check(fn, getattr(model._lib, fn)(model._h, *args, byref(out)))
    return json.loads(out.value.decode("utf-8")) if out.value else {}


def lipsync_read(model, track, mapping, start_frame):
    """The track as planned at start_frame: its cues, kept, rest or dropped (no change)."""
    return _lipsync_json(model, "mien_lipsync_read", os.fsencode(track), os.fsencode(mapping),
                         float(start_frame))


def lipsync_insert(model, track, mapping, start_frame, choice=CHOICE_DEFAULT, seed=0):
    """Insert the track's visemes and pose its requirements; the track with the actions."""
    return _lipsync_json(model, "mien_lipsync_insert", os.fsencode(track), os.fsencode(mapping),
                         float(start_frame), choice, seed)


def lipsync_remove(model, origin):
    model._check("mien_lipsync_remove", model._lib.mien_lipsync_remove(model._h, origin.encode()))


def lipsync_check(model, track, mapping, start_frame):
    """Which cues the current animation misses."""
    return _lipsync_json(model, "mien_lipsync_check", os.fsencode(track), os.fsencode(mapping),
                         float(start_frame))


# ---------------------------------------------------------------------- one requirement's pose
def requirement_posed(model, requirement, posed):
    """Pose or withdraw one requirement by its id (mien_requirement_posed)."""
    model._check("mien_requirement_posed",
                 model._lib.mien_requirement_posed(model._h, int(requirement), int(bool(posed))))
