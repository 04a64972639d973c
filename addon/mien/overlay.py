# SPDX-License-Identifier: GPL-3.0-or-later
"""Graph Editor overlay (paper 3.6): the feasible time and value band of each grabbed or selected
key, keys marked by status (key_status.py: the fill is the value's status, the ring the time's),
and where a new key may be inserted on the active channel (paper Figure 8). Drawn in (frame,
value) coordinates (POST_VIEW); the legend of the markers is the panel's (ui.py)."""

import bisect
import math
import time
import weakref

import bpy
import gpu
from gpu_extras.batch import batch_for_shader

from . import compat, engine, key_status, sessions

BAND_COLOR = (1.0, 0.6, 0.1, 0.9)
BOX_COLOR = (1.0, 0.6, 0.1, 0.10)
REGION_COLOR = (0.25, 0.75, 1.0, 0.30)
REGION_EDGE_COLOR = (0.35, 0.8, 1.0, 0.9)
STUCK_COLOR = (1.0, 0.15, 0.15, 1.0)
MAX_SELECTED_FOR_BANDS = 64
BANDS_IN_REDRAW_SECONDS = 0.004  # bands found faster than this are found in the redraw itself
MAX_REGION_FRAMES = 1200  # frames asked for at once; a wider view draws no insertion region
REGION_BLOCK = 64  # frames: the asked range is padded and snapped to these, so small pans reuse it
MAX_BLOCKING_POINTS = 4000  # keys drawn as blocking per redraw (visible part of grabbed channels)

_cache = {"sel": None, "bands": None, "statuses": None, "bands_seconds": 0.0,
          "region_key": None, "region_model": None, "region_span": None, "region": None,
          "region_status": "", "region_note": ""}


def _draw(kind, coords, color, size=1.0):
    """size: line width or point size in pixels (compat picks the shader that honours it)."""
    if not coords:
        return
    shader = compat.overlay_shader(kind)
    batch = batch_for_shader(shader, kind, {"pos": coords})
    shader.bind()
    shader.uniform_float("color", color)
    restore = compat.overlay_size(shader, kind, size)
    batch.draw(shader)
    restore()


def selection_overlay(s):
    """(grabbed [(cp, t, v)], bands [(tmin,tmax,vmin,vmax)], statuses {cp: (ts, vs)})."""
    p = s.pending
    if p is not None and p.bands is not None:
        grabbed = []
        for cp in p.grabbed:
            t, v = p.result.get(cp, p.start[cp])
            grabbed.append((cp, t, v))
        return grabbed, p.bands, p.statuses or {}
    cps = s.selected_cps(selected_curves=True)  # read on every redraw: one flag per curve
    key = (s.version, tuple(cps[:MAX_SELECTED_FOR_BANDS + 1]))
    if _cache["sel"] != key:
        _cache["sel"] = key
        _cache["bands"] = None
        _cache["statuses"] = None
        if 0 < len(cps) <= MAX_SELECTED_FOR_BANDS:
            if _cache["bands_seconds"] <= BANDS_IN_REDRAW_SECONDS:
                _find_bands(s, cps)
            else:
                _find_bands_after_redraw(s, cps, key)
    if _cache["bands"] is None:
        return [], [], {}
    grabbed = []
    for cp in cps:
        t, v = s.channel_of_cp(cp).good.pos(cp)
        grabbed.append((cp, t, v))
    return grabbed, _cache["bands"], _cache["statuses"] or {}


def _find_bands(s, cps):
    """The feasible bands and statuses of the selected keys, into the cache (and how long the
    engine took for them)."""
    t = time.perf_counter()
    flags, window = s.policy()
    try:
        edit = s.model.drag_begin(cps, flags, window)
        try:
            _cache["bands"] = edit.feasible()
            _cache["statuses"] = edit.statuses()
        finally:
            edit.cancel()
    except engine.MienError as e:  # no bands for this selection (asked once per change)
        print("Mien overlay: the feasible ranges of the selected keys: %s" % e.message)
    _cache["bands_seconds"] = time.perf_counter() - t


def _find_bands_after_redraw(s, cps, key):
    """Where the last bands took long (a long take: mien_drag_begin costs as much as a drag's
    first move), a new selection's bands are found right after the redraw that saw it, so no
    redraw waits for them; the next redraw draws them."""
    session = weakref.ref(s)

    def find():
        s = session()
        if s is None or _cache["sel"] != key or s.pending is not None:
            return None  # the selection or the model changed meanwhile: a later redraw asks
        _find_bands(s, cps)
        sessions.tag_redraw()
        return None

    bpy.app.timers.register(find, first_interval=0.0)


def insertion_overlay(s, context):
    """[(t, vmin, vmax)] of the insertion region over the visible frames of the active channel.

    Asked of the engine only when the model (its object and version), the channel or the visible
    frames outside the range asked last time change; the range is padded by up to half a view
    on each side, so panning reuses it. A view of more than MAX_REGION_FRAMES frames gets
    nothing, and insertion_status() says why, rather than a query that could stall the redraw."""
    status = _cache["region_status"]
    region = _insertion_region(s, context)
    if _cache["region_status"] != status:
        # the panel says why nothing is drawn: redraw it when that changes
        for r in getattr(context.area, "regions", ()):
            if r.type == 'UI':
                r.tag_redraw()
    return region


def _insertion_region(s, context):
    _cache["region_status"] = ""
    fc = getattr(context, "active_editable_fcurve", None)
    if fc is None:
        return []
    idx = next((i for i, ch in enumerate(s.channels) if ch.path == fc.data_path), None)
    if idx is None:
        return []
    region = context.region
    v2d = region.view2d
    t0, _ = v2d.region_to_view(0, 0)
    t1, _ = v2d.region_to_view(region.width, 0)
    t0, t1 = math.floor(t0), math.ceil(t1)
    if t1 - t0 > MAX_REGION_FRAMES:
        _cache["region_status"] = "Insertion region: zoom in to see it (%d frames visible, at most %d)" % (
            t1 - t0, MAX_REGION_FRAMES)
        return []
    model = _cache["region_model"]() if _cache["region_model"] is not None else None
    key = (s.version, idx, s.channels[idx].cid)
    span = _cache["region_span"]
    if model is s.model and _cache["region_key"] == key and span[0] <= t0 and t1 <= span[1]:
        _cache["region_status"] = _cache["region_note"]
        return _cache["region"]
    pad = min((t1 - t0) // 2, (MAX_REGION_FRAMES - (t1 - t0)) // 2)
    q0 = (t0 - pad) // REGION_BLOCK * REGION_BLOCK
    q1 = -(-(t1 + pad) // REGION_BLOCK) * REGION_BLOCK
    if q1 - q0 > MAX_REGION_FRAMES:
        q0, q1 = t0, t1
    # a weak reference: a session rebuilt after undo starts its version again, and its model
    # must not be taken for the old one (nor kept alive by this cache)
    _cache["region_model"] = weakref.ref(s.model)
    _cache["region_key"] = key
    _cache["region_span"] = (q0, q1)
    try:
        _cache["region"] = s.model.insertion_region(s.channels[idx].cid, float(q0), float(q1))
    except engine.MienError as e:
        _cache["region"] = []
        _cache["region_status"] = "Insertion region: %s" % e.message
    if not _cache["region_status"]:
        _cache["region_status"] = empty_region_note(_cache["region"], s.channels[idx].name)
    _cache["region_note"] = _cache["region_status"]
    return _cache["region"]


def empty_region_note(region, channel):
    """Why an insertion region draws nothing ('' when it draws something)."""
    if not region:
        return "Insertion region: every visible frame of %s holds a key already" % channel
    if all(lo > hi for _t, lo, hi in region):
        return ("Insertion region: no key can be added to %s in view without breaking the "
                "posed requirements" % channel)
    return ""


def insertion_status():
    """Why the last redraw drew no insertion region though it is on ('' when it drew one)."""
    return _cache["region_status"]


def _pixel_size(region):
    """Size of one pixel in (frame, value) units."""
    v2d = region.view2d
    x0, y0 = v2d.region_to_view(0, 0)
    x1, y1 = v2d.region_to_view(1, 1)
    return abs(x1 - x0) or 1.0, abs(y1 - y0) or 1e-3


def _visible_frames(region):
    v2d = region.view2d
    t0, _ = v2d.region_to_view(0, 0)
    t1, _ = v2d.region_to_view(region.width, 0)
    return t0, t1


def blocking_points(s, grabbed, statuses, t0, t1, width_px=1000):
    """Keys of the channels holding grabbed keys that the edit does not list: those are blocking
    (mien_edit_status: every CP not listed is blocking). Only those near the grabbed keys (the
    local window and a little more) when the visible keys are dense (a capture with a key on
    every frame would be painted red all along), else every visible one."""
    pts = []
    chans = sorted({s.cp_channel[cp] for cp, _t, _v in grabbed if cp in s.cp_channel})
    _flags, window = s.policy()
    reach = max(window, 4.0) + 6.0
    near_lo = max(t0, min(t for _cp, t, _v in grabbed) - reach)
    near_hi = min(t1, max(t for _cp, t, _v in grabbed) + reach)
    for i in chans:
        ch = s.channels[i]
        shown = ch.shown if ch.shown is not None else ch.good
        if shown is None:
            continue
        times = shown.co[0::2]
        lo = bisect.bisect_left(times, t0)
        hi = bisect.bisect_right(times, t1)
        if (hi - lo) * 12 > width_px:  # more than one key per 12 pixels
            lo = bisect.bisect_left(times, near_lo)
            hi = bisect.bisect_right(times, near_hi)
        ids = shown.ids
        for j in range(lo, min(hi, lo + MAX_BLOCKING_POINTS)):
            if ids[j] not in statuses:
                pts.append((shown.co[2 * j], shown.co[2 * j + 1]))
        if len(pts) >= MAX_BLOCKING_POINTS:
            break
    return pts


def key_markers(s, grabbed, statuses, t0, t1, width_px=1000):
    """[(ring status, fill status, t, v)] of the keys the overlay marks (key_status.marker):
    the keys the edit lists, where they are shown now, and the blocking keys around them."""
    out = []
    if grabbed:
        for t, v in blocking_points(s, grabbed, statuses, t0, t1, width_px):
            out.append((key_status.BLOCKING, key_status.BLOCKING, t, v))
    p = s.pending
    for cp, (ts, vs) in statuses.items():
        if cp not in s.cp_channel:
            continue
        good = s.channel_of_cp(cp).good.pos(cp)
        now = (p.result.get(cp) if p is not None else None) or good
        ring, fill = key_status.marker(ts, vs, *key_status.moved(good, now))
        out.append((ring, fill, now[0], now[1]))
    return out


def marker_sizes(s, grabbed, t0, t1, frames_per_pixel):
    """Ring and fill diameters for the densest visible channel holding a marked key."""
    ring, fill = key_status.RING_MAX, key_status.RING_MAX - key_status.FILL_INSET
    for i in sorted({s.cp_channel[cp] for cp, _t, _v in grabbed if cp in s.cp_channel}):
        ch = s.channels[i]
        shown = ch.shown if ch.shown is not None else ch.good
        if shown is None:
            continue
        times = shown.co[0::2]
        lo, hi = bisect.bisect_left(times, t0), bisect.bisect_right(times, t1)
        r, f = key_status.marker_sizes(times[lo:hi], frames_per_pixel)
        ring, fill = min(ring, r), min(fill, f)
    return ring, fill


def status_color(status):
    """The legend's colour of a status (the user may have changed it in the panel)."""
    legend = getattr(bpy.context.window_manager, "mien_legend", None)
    if legend is not None:
        return tuple(getattr(legend, key_status.NAMES[status].lower()))
    return key_status.DEFAULT_COLORS[status]


def _draw_markers(s, grabbed, statuses, region, px):
    t0, t1 = _visible_frames(region)
    marks = key_markers(s, grabbed, statuses, t0, t1, region.width)
    if not marks:
        return
    ring, fill = marker_sizes(s, grabbed, t0, t1, px)
    for status, _label, _meaning in reversed(key_status.LEGEND):
        color = status_color(status)
        _draw('POINTS', [(t, v) for r, _f, t, v in marks if r == status], color, ring)
    for status, _label, _meaning in reversed(key_status.LEGEND):
        color = status_color(status)
        _draw('POINTS', [(t, v) for _r, f, t, v in marks if f == status], color, fill)


def draw_callback():
    context = bpy.context
    scene = context.scene
    props = getattr(scene, "mien", None)
    if props is None or not props.enabled or not engine.available():
        return
    if not (props.show_overlay or props.show_insertion):
        return
    s = sessions.get_session(context, create=False)
    if s is None:
        return
    try:
        s.resolve()
        gpu.state.blend_set('ALPHA')
        region = context.region
        px, py = _pixel_size(region)
        if props.show_insertion:
            # one cell per time grid point, touching its neighbours: the feasible region reads as
            # one area with its lower and upper edge drawn (paper Figure 8)
            tris, edges = [], []
            for t, lo, hi in insertion_overlay(s, context):
                if lo <= hi:
                    a, b = t - 0.5, t + 0.5
                    top = hi if hi - lo >= 2 * py else lo + 2 * py
                    tris += [(a, lo), (b, lo), (b, top), (a, lo), (b, top), (a, top)]
                    edges += [(a, lo), (b, lo), (a, top), (b, top)]
            _draw('TRIS', tris, REGION_COLOR)
            _draw('LINES', edges, REGION_EDGE_COLOR)
        if props.show_overlay:
            grabbed, bands, statuses = selection_overlay(s)
            boxes, lines = [], []
            for (cp, t, v), (tmin, tmax, vmin, vmax) in zip(grabbed, bands):
                boxes += [(tmin, vmin), (tmax, vmin), (tmax, vmax),
                          (tmin, vmin), (tmax, vmax), (tmin, vmax)]
                # time band: horizontal at the key's value; value band: vertical at its time
                lines += [(tmin, v), (tmax, v), (t, vmin), (t, vmax)]
                ht = 6 * px  # end ticks 12 pixels long, however far the view is zoomed
                hv = 6 * py
                lines += [(tmin, v - hv), (tmin, v + hv), (tmax, v - hv), (tmax, v + hv),
                          (t - ht, vmin), (t + ht, vmin), (t - ht, vmax), (t + ht, vmax)]
            _draw('TRIS', boxes, BOX_COLOR)
            _draw('LINES', lines, BAND_COLOR, 2.0)
            _draw_markers(s, grabbed, statuses, region, px)
            p = s.pending
            if p is not None and p.failed:
                # no acceptable repair: a red cross on each grabbed key, held at its good place
                cross = []
                for cp, t, v in grabbed:
                    a, b = 8 * px, 8 * py
                    cross += [(t - a, v - b), (t + a, v + b), (t - a, v + b), (t + a, v - b)]
                _draw('LINES', cross, STUCK_COLOR, 3.0)
    except (engine.MienError, ReferenceError) as e:  # a session whose data went away mid-draw
        print("Mien overlay: %s" % e)
    finally:
        gpu.state.blend_set('NONE')


class GraphEditorDrawing:
    """One draw callback in the Graph Editor's main region, added once and never in background
    mode (no window draws there)."""

    def __init__(self, callback, stage):
        self._callback = callback
        self._stage = stage  # 'POST_VIEW': (frame, value) coordinates; 'POST_PIXEL': pixels
        self._handle = None

    def register(self):
        if self._handle is None and not bpy.app.background:
            self._handle = bpy.types.SpaceGraphEditor.draw_handler_add(
                self._callback, (), 'WINDOW', self._stage)

    def unregister(self):
        if self._handle is not None:
            bpy.types.SpaceGraphEditor.draw_handler_remove(self._handle, 'WINDOW')
            self._handle = None


_drawing = GraphEditorDrawing(draw_callback, 'POST_VIEW')
register = _drawing.register
unregister = _drawing.unregister
