# SPDX-License-Identifier: GPL-3.0-or-later
"""The cues of the loaded lip-sync tracks drawn in the Graph Editor: a band per cue along the
bottom of the view, labelled with its mouth shape (dropped cues dimmed, rests not filled)."""

import bpy
import blf
import gpu
from gpu_extras.batch import batch_for_shader

from . import compat, engine, lipsync, overlay, sessions

BAND_HEIGHT = 18  # pixels
BAND_BOTTOM = 28  # pixels above the region's bottom: clear of the horizontal scroll bar
KEPT_COLORS = ((0.30, 0.55, 0.95, 0.35), (0.20, 0.45, 0.85, 0.35))  # alternating
DROPPED_COLOR = (0.5, 0.5, 0.5, 0.18)
LABEL_COLOR = (1.0, 1.0, 1.0, 0.9)


def cue_bands(items, to_x):
    """[(x0, x1, color, label)] of every cue of the tracks, in region pixels (to_x(frame))."""
    out = []
    for t in items:
        for i, c in enumerate(t["cues"]):
            status = c.get("status")
            if status == "rest" or status == "merged":
                continue
            color = DROPPED_COLOR if status == "dropped" else KEPT_COLORS[i % 2]
            out.append((to_x(c["frame_start"]), to_x(c["frame_end"]), color, c["shape"]))
    return out


def draw_callback():
    context = bpy.context
    props = getattr(context.scene, "mien", None)
    if props is None or not props.enabled or not engine.available():
        return
    s = sessions.get_session(context, create=False)
    items = lipsync.tracks(s.key) if s is not None else []
    if not items:
        return
    region = context.region
    view = region.view2d

    def to_x(frame):
        return view.view_to_region(frame, 0, clip=False)[0]

    shader = compat.overlay_shader('TRIS')
    gpu.state.blend_set('ALPHA')
    try:
        for x0, x1, color, label in cue_bands(items, to_x):
            if x1 < 0 or x0 > region.width:
                continue
            y0, y1 = BAND_BOTTOM, BAND_BOTTOM + BAND_HEIGHT
            batch = batch_for_shader(shader, 'TRIS', {"pos": [(x0, y0), (x1, y0), (x1, y1),
                                                             (x0, y0), (x1, y1), (x0, y1)]})
            shader.bind()
            shader.uniform_float("color", color)
            batch.draw(shader)
            if x1 - x0 > 8:
                blf.position(0, x0 + 2, y0 + 4, 0)
                blf.color(0, *LABEL_COLOR)
                blf.draw(0, label)
    finally:
        gpu.state.blend_set('NONE')


_drawing = overlay.GraphEditorDrawing(draw_callback, 'POST_PIXEL')
register = _drawing.register
unregister = _drawing.unregister
