"""The Mien part of the demo: the add-on enabled, requirements posed, expressions laid on the
timeline, the animation checked, and the data for the report and the plot collected.

Everything goes through the installed add-on (its operators, as a user or a script in Blender
would call them); nothing here talks to libmien behind the add-on's back except reading
feasible intervals and the report for the outputs.
"""

from __future__ import annotations

import json
import os

import bpy

# Requirement sets posed by the demo (examples/requirements/; see docs/requirements-format.md).
REQUIREMENT_FILES = [
    "examples/requirements/arkit-physical.toml",     # source: physical
    "examples/requirements/repertoire.toml",         # source: repertoire
    "examples/requirements/storyboard.toml",         # source: storyboard (shot 12, 6 s)
]

# The timeline of shot 12 (6 s at 30 fps): she listens (a blink, raised brows, another blink),
# then answers with a broad smile ("Yes, I'd love to": the lip-sync track below), blinks, and
# ends on a happy face.
# (expression, start in seconds, variant, seed, intensity)
TIMELINE = [
    ("brow_raise", 0.90, "RANDOM", 7, 0.8),
    ("wink", 5.20, "DEFAULT", 0, 1.0),
]
# Her blinks, one repeated track (paper 3.6): from 0.3 s to 4.8 s every 2-2.2 s (seeded random
# intervals, clear of the smile's peak), each blink an action of its own, their spacing a
# requirement.
BLINK_TRACK = {"from_s": 0.30, "to_s": 4.80, "min_s": 2.0, "max_s": 2.2, "seed": 3}
# Her smile, performed on another rig (Live Link Face's spelling, sliders up to 1.25) and pasted
# onto the head at 3.1 s: values rescaled so that the two rigs' ranges correspond.
PASTED_SMILE = {"expression": "broad_smile", "at_s": 3.10, "slider_max": 1.25,
                "channels": ["MouthSmileLeft", "MouthSmileRight", "CheekSquintLeft", "CheekSquintRight"]}

# Her answer's timing track (Rhubarb TSV, written for the demo): its 0 s is the shot's frame 1.
LIPSYNC_TRACK = "examples/demo/line.tsv"

PLOT_CHANNELS = [
    "mouthSmileLeft", "mouthSmileRight", "cheekSquintLeft", "eyeBlinkLeft", "eyeBlinkRight",
    "browInnerUp", "browOuterUpLeft", "browOuterUpRight", "jawOpen", "mouthClose", "mouthFunnel",
]


class DemoError(RuntimeError):
    pass


def enable_addon():
    import addon_utils

    errors = []
    mod = addon_utils.enable("mien", default_set=True, handle_error=lambda e: errors.append(e))
    if mod is None:
        raise DemoError("the Mien add-on could not be enabled (%s); tools/demo.sh installs it "
                        "into Blender's user add-on folder first" % (errors or "not found"))
    from mien import engine  # the add-on's own package
    if not engine.available():
        raise DemoError("Mien is enabled but its engine did not load: " + engine.load_error())
    return mod


def _call(op, what, **kw):
    result = op(**kw)
    if result != {"FINISHED"}:
        raise DemoError("%s failed: %s" % (what, result))


def run(scene, head, repo, out, timer):
    mod = enable_addon()
    from mien import checking, engine, sessions

    addon_dir = os.path.dirname(os.path.abspath(mod.__file__))
    info = {
        "addon": addon_dir,
        "library": engine.library_path(),
        "library_version": engine.version_string(),
        "blender": bpy.app.version_string,
    }
    timer.step("enable add-on")

    ctx = bpy.context
    ctx.view_layer.objects.active = head
    props = scene.mien
    props.enabled = True  # live enforcement: later edits of keys stay inside the requirements

    # the expression library first: requirements of scope "expression" refer to expressions
    expressions_dir = os.path.join(addon_dir, "expressions")
    props.expressions_path = expressions_dir
    _call(bpy.ops.mien.load_expressions, "loading the expression library")
    s = sessions.get_session(ctx)
    if s is None:
        raise DemoError("no Mien session for %s: %s" % (head.name, sessions.session_error(head)))
    library = [e["name"] for e in s.model.expressions().get("expressions", [])]

    for rel in REQUIREMENT_FILES:
        path = os.path.join(repo, rel)
        _call(bpy.ops.mien.load_requirements, "loading %s" % rel, filepath=path)
    timer.step("library and requirements")

    fps = scene.render.fps / scene.render.fps_base
    inserted = []
    for name, start_s, variant, seed, intensity in TIMELINE:
        if name not in library:
            raise DemoError("expression %r is not in the library (%s)" % (name, ", ".join(library)))
        frame = int(round(start_s * fps)) + 1
        scene.frame_set(frame)
        props.expression = name
        props.expression_choice = variant
        props.seed = seed
        props.intensity = intensity
        _call(bpy.ops.mien.insert_expression, "inserting %s at frame %d" % (name, frame))
        inserted.append({"expression": name, "frame": frame, "variant": variant, "seed": seed,
                         "intensity": intensity})
    inserted += lay_blink_track(scene, s, props, fps)
    inserted.append(paste_smile(scene, head, props, fps))
    sessions.flush()
    s = sessions.get_session(ctx)
    timer.step("lay %d expressions" % len(inserted))
    _call(bpy.ops.mien.lipsync_load, "loading the lip-sync track",
          filepath=os.path.join(repo, LIPSYNC_TRACK), start_frame=1)
    from mien import lipsync
    (line,) = lipsync.tracks(s.key)
    timer.step("lip-sync: %d visemes" % line["actions"])

    _call(bpy.ops.mien.check, "Check Requirements")
    panel_violations = len(props.violations)
    report = checking.run_check(s, props)
    timer.step("check")

    requirements = s.model.requirements()
    actions = s.model.actions().get("actions", [])
    write_reports(out, report, requirements, actions, inserted, info)
    violations = report.get("violations", [])
    if violations or panel_violations:
        raise DemoError("the demo's own animation violates its requirements: %d violations "
                        "(see %s)" % (len(violations), os.path.join(out, "check_report.txt")))

    channels, smile_frame, spans = collect_plot(scene, s, actions)
    return {
        "info": info,
        "requirement_files": REQUIREMENT_FILES,
        "expressions": inserted,
        "actions": len(actions),
        "violations": len(violations),
        "checked_constraints": report.get("checked"),
        "checked_keys": report.get("keys"),
        "state_chars": len(s.model.state_json()),
        "smile_frame": smile_frame,
        "plot_channels": channels,
        "plot_actions": spans,
        "lipsync": {"track": LIPSYNC_TRACK, "set": line["set"], "visemes": line["actions"],
                    "counts": line["counts"]},
        "plot_cues": [(c["frame_start"], c["frame_end"], c["shape"]) for c in line["cues"]
                      if c["status"] == "kept"],
    }


def lay_blink_track(scene, s, props, fps):
    """Repeat Expression over the track's range; the blinks laid, as timeline entries."""
    t = BLINK_TRACK
    props.expression, props.seed, props.intensity = "blink", t["seed"], 1.0
    before = {a["id"] for a in s.model.actions()["actions"]}
    _call(bpy.ops.mien.repeat_expression, "repeating blinks",
          frame_start=int(round(t["from_s"] * fps)) + 1, frame_end=int(round(t["to_s"] * fps)) + 1,
          min_interval=t["min_s"], max_interval=t["max_s"], random=True)
    return [{"expression": "blink", "frame": int(a["start"]), "variant": "REPEATED",
             "seed": a["seed"] % 1000, "intensity": 1.0}
            for a in s.model.actions()["actions"] if a["id"] not in before]


def paste_smile(scene, head, props, fps):
    """The smile inserted on a stand-in of another rig, copied, the rig removed, then pasted."""
    from mien import compat, sessions
    p = PASTED_SMILE
    mesh = bpy.data.meshes.new("OtherRig")
    mesh.from_pydata([(0, 0, 0), (1, 0, 0), (0, 1, 0)], [], [(0, 1, 2)])
    other = bpy.data.objects.new("OtherRig", mesh)
    scene.collection.objects.link(other)
    other.shape_key_add(name="Basis")
    for name in p["channels"]:
        other.shape_key_add(name=name, from_mix=False).slider_max = p["slider_max"]
    bpy.context.view_layer.objects.active = other
    _call(bpy.ops.mien.load_expressions, "loading the expression library on the other rig")
    props.expression, props.expression_choice, props.intensity = p["expression"], "DEFAULT", 1.0
    scene.frame_set(1)
    _call(bpy.ops.mien.insert_expression, "inserting %s on the other rig" % p["expression"])
    for fc in compat.key_fcurves(mesh.shape_keys):
        fc.keyframe_points.foreach_set("select_control_point", [True] * len(fc.keyframe_points))
    _call(bpy.ops.mien.copy_keys, "copying the other rig's smile")
    bpy.data.objects.remove(other)
    bpy.data.meshes.remove(mesh)
    sessions.drop_sessions()
    bpy.context.view_layer.objects.active = head
    frame = int(round(p["at_s"] * fps)) + 1
    scene.frame_set(frame)
    _call(bpy.ops.mien.paste_keys, "pasting the smile at frame %d" % frame)
    return {"expression": p["expression"], "frame": frame, "variant": "PASTED", "seed": 0,
            "intensity": round(1.0 / p["slider_max"], 3)}


def _requirement_list(requirements):
    """Flatten mien_requirements_json into (set, source, name, posed) rows, whatever nesting."""
    rows = []
    for r in requirements.get("requirements", []):
        rows.append((r.get("set", ""), r.get("source", ""), r.get("name", ""), r.get("posed", True)))
    return rows


def write_reports(out, report, requirements, actions, inserted, info):
    doc = {
        "what": "Mien Check Requirements on the demo head (the add-on's check, as in its panel)",
        "object": "MienHead",
        "blender": info["blender"],
        "library_version": info["library_version"],
        "requirements": requirements.get("requirements", []),
        "actions": actions,
        "timeline": inserted,
        "check": report,
    }
    with open(os.path.join(out, "check_report.json"), "w") as f:
        json.dump(doc, f, indent=2, sort_keys=True)
    lines = ["Mien check report (demo)", "=" * 24, ""]
    lines.append("engine: libmien %s (%s)" % (info["library_version"], info["library"]))
    lines.append("Blender %s" % info["blender"])
    lines.append("")
    rows = _requirement_list(requirements)
    lines.append("requirements posed: %d" % sum(1 for r in rows if r[3]))
    for set_name, source, name, posed in rows:
        lines.append("  [%s] %-12s %-22s %s" % ("x" if posed else " ", source, set_name, name))
    lines.append("")
    lines.append("expression actions on the timeline: %d" % len(actions))
    for ins in inserted:
        lines.append("  frame %3d  %-12s %-7s seed %-3d intensity %.2f" % (
            ins["frame"], ins["expression"], ins["variant"].lower(), ins["seed"], ins["intensity"]))
    lines.append("")
    v = report.get("violations", [])
    lines.append("checked: %s constraints over %s keys, %s samples between keys" % (
        report.get("checked"), report.get("keys"), report.get("samples")))
    lines.append("violations: %d" % len(v))
    for x in v:
        lines.append("  %s (%s): %s frames %s measured %s allowed %s" % (
            x.get("requirement"), x.get("source"), ",".join(x.get("channels", [])),
            x.get("frames"), x.get("measured"), x.get("allowed")))
    with open(os.path.join(out, "check_report.txt"), "w") as f:
        f.write("\n".join(lines) + "\n")


def grab_band(s, cp):
    """Where one key may be dragged while every other key is held: (tmin, tmax, vmin, vmax).

    The same interval the add-on draws in the Graph Editor when the key is grabbed (paper 3.6),
    here with every other time and value blocked."""
    from mien import engine

    edit = s.model.drag_begin([cp], engine.BLOCK_KEEP_TIMING | engine.BLOCK_KEEP_VALUES, 0.0)
    try:
        return edit.feasible()[0]
    finally:
        edit.cancel()


def collect_plot(scene, s, actions):
    """Curves, keys and the feasible band of every key, per plotted channel."""
    s.resolve()
    frames = list(range(scene.frame_start, scene.frame_end + 1))
    sub = [scene.frame_start + k / 4.0 for k in range(4 * (scene.frame_end - scene.frame_start) + 1)]
    channels = []
    smile_frame = None
    for name in PLOT_CHANNELS:
        i = s.by_name.get(name)
        if i is None:
            continue
        ch = s.channels[i]
        fc = ch.fcurve
        if fc is None:
            continue
        keys = [(kp.co[0], kp.co[1]) for kp in fc.keyframe_points]
        feas = [grab_band(s, cp) for cp in ch.good.ids]
        values = [fc.evaluate(f) for f in sub]
        channels.append({"name": name, "frames": sub, "values": values, "keys": keys,
                         "feasible": feas, "domain": (ch.vmin, ch.vmax)})
        if name == "mouthSmileLeft":
            smile_frame = max(frames, key=lambda f: fc.evaluate(f))
            if fc.evaluate(smile_frame) < 0.3:
                raise DemoError("the smile peaks at only %.2f (frame %d)" % (
                    fc.evaluate(smile_frame), smile_frame))
    if smile_frame is None:
        raise DemoError("no smile on the timeline (mouthSmileLeft has no keys)")
    spans = []
    cp_time = {}
    for ch in s.channels:
        if ch.good is None:
            continue
        for j, cp in enumerate(ch.good.ids):
            cp_time[cp] = ch.good.co[2 * j]
    for a in actions:
        ts = [cp_time[c] for c in a.get("cps", []) if c in cp_time]
        if ts:
            spans.append((min(ts), max(ts), a.get("expression", "")))
    return channels, smile_frame, spans


def verify_reopen(blend, result):
    """Reopen the saved .blend and check that Mien's state came back with it."""
    bpy.ops.wm.open_mainfile(filepath=blend)
    from mien import sessions

    head = bpy.data.objects.get("MienHead")
    if head is None:
        raise DemoError("the reopened %s has no MienHead" % blend)
    bpy.context.view_layer.objects.active = head
    s = sessions.get_session(bpy.context, obj=head)
    if s is None:
        raise DemoError("no Mien session after reopening: %s" % sessions.session_error(head))
    actions = s.model.actions().get("actions", [])
    report = s.model.check()
    problems = []
    if len(actions) != result["actions"]:
        problems.append("%d expression actions instead of %d" % (len(actions), result["actions"]))
    if report.get("checked") != result["checked_constraints"]:
        problems.append("%s constraints checked instead of %s" % (
            report.get("checked"), result["checked_constraints"]))
    for v in report.get("violations", []):
        problems.append("violation of %s (%s) on %s at frames %s: measured %r, allowed %r" % (
            v.get("requirement"), v.get("constraint"), ",".join(v.get("channels", [])),
            v.get("frames"), v.get("measured"), v.get("allowed")))
    return {"actions": len(actions), "checked_constraints": report.get("checked"),
            "violations": len(report.get("violations", [])),
            "problems": ["after reopening %s: %s" % (os.path.basename(blend), p) for p in problems]}
