"""The cues of a loaded lip-sync track in the Graph Editor (real window): a band per kept cue
along the bottom of the view, over the cue's frames, none over a rest; with enforcement off the
bands are gone. The same 10 s Rhubarb line on the demo head as the headless lip-sync test."""
import os
import sys
import tempfile

import bpy

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import common  # noqa: E402
from mien import lipsync, lipsync_overlay, sessions  # noqa: E402

from test_lipsync import ROOT, START, head_with_blink, write_track  # noqa: E402  (tests/blender)


def band_samples(area, cues):
    """Window points inside the band row: (x, y, cue) at the middle of each cue at least 8
    pixels wide, on the band's lowest rows (the label is drawn above them)."""
    region = common.window_region(area)
    y = region.y + lipsync_overlay.BAND_BOTTOM + 2
    out = []
    for c in cues:
        x0 = region.view2d.view_to_region(c["frame_start"], 0, clip=False)[0]
        x1 = region.view2d.view_to_region(c["frame_end"], 0, clip=False)[0]
        if x1 - x0 >= 8 and 0 <= x0 and x1 <= region.width:
            out.append((region.x + (x0 + x1) / 2, y, c))
    return out


def tint(px, x, y):
    """Blue over red of a 3 x 1 patch: what a cue's band adds."""
    x, y = int(round(x)), int(round(y))
    patch = px[y, x - 1:x + 2, :3]
    return float((patch[:, 2] - patch[:, 0]).mean())


def scenario(res):
    head_with_blink()
    scene = bpy.context.scene
    scene.mien.enabled = True
    s = sessions.get_session()
    s.model.expressions_load(os.path.join(ROOT, "expressions"))
    track = write_track(tempfile.mkdtemp())
    res.check(bpy.ops.mien.lipsync_load(filepath=track, start_frame=START) == {'FINISHED'}, "the track loaded")
    win, area = common.graph_area()
    yield 1.0
    common.view_all(win, area)
    yield 1.0
    (t,) = lipsync.tracks(sessions.get_session().key)
    kept = [c for c in t["cues"] if c["status"] == "kept"]
    rests = [c for c in t["cues"] if c["status"] == "rest"]
    on = common.load_png(common.screenshot(win, "lipsync_bands.png"))
    scene.mien.enabled = False
    yield 1.0
    off = common.load_png(common.screenshot(win, "lipsync_bands_off.png"))

    kept_at = band_samples(area, kept)
    res.check(len(kept_at) >= 30, "most kept cues are wide enough to sample (%d of %d)" % (len(kept_at), len(kept)))
    unbanded = [(c["shape"], c["frame_start"]) for x, y, c in kept_at if tint(on, x, y) - tint(off, x, y) < 0.08]
    res.check(not unbanded, "a blue band under every kept cue, gone with enforcement off (missing: %s)" % unbanded)
    rest_at = band_samples(area, rests)
    res.check(len(rest_at) >= 3, "rests wide enough to sample (%d)" % len(rest_at))
    filled = [c["frame_start"] for x, y, c in rest_at if abs(tint(on, x, y) - tint(off, x, y)) > 0.02]
    res.check(not filled, "no band over a rest (filled at frames %s)" % filled)


common.run(scenario)
