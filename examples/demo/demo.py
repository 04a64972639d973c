"""The Mien demo, run by tools/demo.sh inside Blender in the background:

    blender -b --factory-startup --python-exit-code 1 --python examples/demo/demo.py -- \
        --out build/demo [--repo .]

1. builds a procedural head with the 52 ARKit shape keys (mien_head.py) and a camera;
2. enables the Mien add-on (installed by tools/demo.sh into Blender's user add-on folder) and
   checks that its engine loaded;
3. poses the demo's requirement set (examples/demo/requirements/demo_face.toml: physical
   limits of this face, left/right symmetry of the smile, the storyboard's timing);
4. lays expressions from the expression library on the timeline with the add-on's operators:
   default actions and seeded random ones, a repeated blink track (Repeat Expression), and a
   smile performed on another rig and pasted onto the head with its values rescaled (Copy Keys,
   Paste Keys);
5. checks the animation with the add-on's Check operator, and writes the report;
6. saves the .blend, reopens it and verifies that Mien's state came back;
7. renders a frame mid-smile and plots the shape-key curves with their feasible bands.

Any failure raises, so Blender exits 1 (--python-exit-code 1) with the reason printed.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time

import bpy

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)

import mien_head  # noqa: E402
import plot  # noqa: E402
import render  # noqa: E402

FPS = 30
LAST_FRAME = 180


class DemoError(RuntimeError):
    pass


def parse_args():
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    ap = argparse.ArgumentParser(prog="demo.py")
    ap.add_argument("--out", required=True, help="output folder")
    ap.add_argument("--repo", default=os.path.dirname(os.path.dirname(HERE)),
                    help="the Mien repository (for expressions/ and examples/)")
    ap.add_argument("--no-render", action="store_true", help="skip the rendered frame")
    ap.add_argument("--samples", type=int, default=24, help="Cycles samples of the render")
    return ap.parse_args(argv)


class Timer:
    def __init__(self):
        self.t0 = time.perf_counter()
        self.steps = {}

    def step(self, name):
        now = time.perf_counter()
        self.steps[name] = round(now - self.t0, 3)
        self.t0 = now
        print("demo: %-28s %6.2f s" % (name, self.steps[name]), flush=True)


def empty_scene():
    for obj in list(bpy.data.objects):
        bpy.data.objects.remove(obj)
    for coll in (bpy.data.meshes, bpy.data.cameras, bpy.data.lights, bpy.data.materials):
        for block in list(coll):
            if block.users == 0:
                coll.remove(block)
    scene = bpy.context.scene
    scene.name = "Mien demo"
    scene.render.fps = FPS
    scene.render.fps_base = 1.0
    scene.frame_start = 1
    scene.frame_end = LAST_FRAME
    scene.frame_current = 1
    return scene


def main():
    args = parse_args()
    out = os.path.abspath(args.out)
    os.makedirs(out, exist_ok=True)
    timer = Timer()

    scene = empty_scene()
    head = mien_head.build_head()
    bpy.context.view_layer.objects.active = head
    head.select_set(True)
    render.setup_stage(scene, head, samples=args.samples)
    timer.step("head and stage")

    import demo_mien  # noqa: E402  (the add-on part: after the scene exists)
    result = demo_mien.run(scene, head, args.repo, out, timer)

    blend = os.path.join(out, "mien_demo.blend")
    bpy.context.preferences.filepaths.save_version = 0  # no .blend1 beside it
    bpy.ops.wm.save_as_mainfile(filepath=blend, check_existing=False, compress=True)
    timer.step("save .blend")
    result["reopen"] = demo_mien.verify_reopen(blend, result)
    scene = bpy.context.scene
    timer.step("reopen and verify")

    frame = result["smile_frame"]
    if not args.no_render:
        png = os.path.join(out, "face_smile.png")
        render.render_still(scene, frame, png)
        result["render"] = {"file": png, "frame": frame, "engine": scene.render.engine,
                            "samples": scene.cycles.samples,
                            "resolution": [scene.render.resolution_x, scene.render.resolution_y]}
        timer.step("render frame %d" % frame)

    curves = os.path.join(out, "curves.png")
    plot.plot_channels(result.pop("plot_channels"), curves, FPS,
                       (scene.frame_start, scene.frame_end), marker_frame=frame,
                       title="Mien demo: shape-key curves, keys and their feasible values",
                       actions=result.get("plot_actions", ()), cues=result.pop("plot_cues", ()))
    result["plot"] = curves
    timer.step("plot")

    result["timings_s"] = timer.steps
    result["total_s"] = round(sum(timer.steps.values()), 3)
    with open(os.path.join(out, "demo_summary.json"), "w") as f:
        json.dump(result, f, indent=2, sort_keys=True)
    print("demo: finished in %.1f s; outputs in %s" % (result["total_s"], out), flush=True)
    problems = result["reopen"]["problems"]
    if problems:
        raise DemoError("the demo's outputs are written, but:\n  " + "\n  ".join(problems))


if __name__ == "__main__":
    try:
        main()
    except Exception:
        import traceback
        traceback.print_exc()
        sys.stdout.flush()
        sys.stderr.flush()
        sys.exit(1)
