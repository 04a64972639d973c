# SPDX-License-Identifier: GPL-3.0-or-later
"""Lip-sync tracks on a Key: loading one (the engine inserts the visemes and poses the track's
storyboard requirements), the list the panel and the Graph Editor bands show, removing one as a
set, and the sound strip of a track that names its sound file.

The engine keeps the requirements and actions in its saved state; the Key keeps, as the ID
property ``mien_lipsync``, what the panel and the bands need: each track's cues as planned.
"""

import json
import os

from . import compat, engine, sessions

TRACKS_PROPERTY = "mien_lipsync"
STRIP_PREFIX = "Mien lip-sync: "


def default_mapping():
    """The shipped mapping: beside the add-on in the extension, in the source tree otherwise."""
    here = os.path.dirname(os.path.abspath(__file__))
    for path in (os.path.join(here, "lipsync-maps", "default.toml"),
                 os.path.join(here, "..", "..", "lipsync", "default.toml")):
        if os.path.isfile(path):
            return os.path.normpath(path)
    return ""


def tracks(key):
    """The tracks loaded on this Key, as stored (list of dicts)."""
    text = key.get(TRACKS_PROPERTY) if key is not None else None
    try:
        return json.loads(text) if text else []
    except ValueError:
        return []


def _store(key, items):
    key[TRACKS_PROPERTY] = json.dumps(items)


def _summary(info, mapping):
    keys = ("shape", "line", "frame_start", "frame_end", "status", "reason", "peak", "window")
    cues = [{k: c[k] for k in keys if k in c} for c in info["cues"]]
    counts = {}
    for c in info["cues"]:
        counts[c["status"]] = counts.get(c["status"], 0) + 1
    return {"origin": info["origin"], "set": info["set"], "track": info["track"],
            "format": info["format"], "sound": info.get("sound", ""), "mapping": mapping,
            "start_frame": info["start_frame"], "hold_frames": info["hold_frames"], "choice": info.get("choice", 0),
            "seed": info.get("seed", 0), "actions": len(info.get("actions", [])),
            "counts": counts, "notes": info.get("notes", []), "cues": cues}


def load_track(s, scene, path, mapping, start_frame, choice=engine.CHOICE_DEFAULT, seed=0):
    """Insert a track's visemes on the session's Key (replacing an earlier load of the same
    file) and show them; returns (the stored summary, the sound strip or None). Raises
    engine.MienError with nothing changed when the engine refuses."""
    sessions.flush()
    info = engine.lipsync_insert(s.model, path, mapping, start_frame, choice, seed)
    summary = _summary(info, mapping)
    strip = place_sound(scene, path, summary)
    items = [t for t in tracks(s.key) if t["origin"] != summary["origin"]] + [summary]
    _store(s.key, items)
    s.model_changed()
    sessions.tag_redraw()
    return summary, strip


def remove_track(s, origin):
    """Remove a track's visemes and requirements as one."""
    sessions.flush()
    engine.lipsync_remove(s.model, origin)
    _store(s.key, [t for t in tracks(s.key) if t["origin"] != origin])
    s.model_changed()
    sessions.tag_redraw()


def sound_path(track_path, sound):
    """The sound file a track names, relative to the track's folder, if it exists."""
    if not sound:
        return ""
    path = sound if os.path.isabs(sound) else os.path.join(os.path.dirname(track_path), sound)
    return os.path.normpath(path) if os.path.isfile(path) else ""


def place_sound(scene, track_path, summary):
    """A sound strip at the track's start frame when the track names a sound file that exists
    (an earlier strip of the same track is replaced); None when there is none, or when this
    Blender has no sound support (a bpy build without Audaspace)."""
    path = sound_path(track_path, summary.get("sound"))
    if not path:
        return None
    strips = compat.sequencer_strips(scene)
    name = STRIP_PREFIX + os.path.basename(summary["track"])
    old = strips.get(name)
    if old is not None:
        strips.remove(old)
    used = {st.channel for st in strips}
    channel = next(c for c in range(1, 129) if c not in used)
    try:
        return strips.new_sound(name, path, channel, int(round(summary["start_frame"])))
    except RuntimeError as e:  # "Blender compiled without Audaspace support"
        summary.setdefault("notes", []).append("no sound strip: %s" % e)
        return None
