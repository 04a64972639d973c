"""Pyblish validator: facial animation must meet its Mien requirements before it is published.

Put this folder on PYBLISHPLUGINPATH (or pass it to pyblish.api.register_plugin_path). The
plugin runs `mien-check` on each instance of the families "animation" and "facial" and fails
the publish with mien-check's report when a requirement is violated or the take cannot be
read; at validator order, so pyblish stops before anything is extracted.

What an instance is checked on (instance.data, else context.data, else the default):
  mienSource        the take: a .blend or a Live Link Face .csv. Default, inside Blender:
                    the current scene, saved to a temporary copy, so what is checked is
                    what is in the scene, unsaved changes included.
  mienRequirements  requirement files (a list, or one path); else $MIEN_REQUIREMENTS
                    (separated like PATH). Required.
  mienObject        the object whose shape keys are checked (mien-check --object), optional.
  mienCheck         the mien-check executable; else $MIEN_CHECK, else mien-check on PATH.
  mienBlender       the Blender that reads .blend files; else, inside Blender, this Blender.
After the check, instance.data["mienReport"] holds the JSON report (a dict).

Standard library only besides pyblish; bpy only when running inside Blender.
"""
import json
import os
import shutil
import subprocess
import tempfile

import pyblish.api


class MienCheckFailed(Exception):
    """The instance's animation violates requirements, or could not be checked."""


def _setting(instance, key, default=None):
    value = instance.data.get(key)
    if value is None:
        value = instance.context.data.get(key)
    return default if value is None else value


def _blender_session():
    """bpy when this runs inside Blender, else None."""
    try:
        import bpy  # noqa: F401 (only inside Blender)
    except ImportError:
        return None
    return bpy


def requirement_files(instance):
    files = _setting(instance, "mienRequirements")
    if files is None:
        files = [p for p in os.environ.get("MIEN_REQUIREMENTS", "").split(os.pathsep) if p]
    if isinstance(files, str):
        files = [files]
    if not files:
        raise MienCheckFailed("no requirement files: set instance.data['mienRequirements'] or $MIEN_REQUIREMENTS")
    return list(files)


def check_command(executable, source, requirements, report, obj=None, blender=None):
    """The mien-check command line for one source."""
    command = [executable, source]
    for path in requirements:
        command += ["--requirements", path]
    if obj:
        command += ["--object", obj]
    if blender:
        command += ["--blender", blender]
    return command + ["--json", report]


def failure_message(source, exit_status, stdout, stderr):
    """What the publisher shows: the verdict and mien-check's own summary."""
    verdict = {1: "violates its requirements", 2: "could not be checked"}.get(exit_status, "failed to check (exit %d)" % exit_status)
    details = "\n".join(part.strip() for part in (stdout, stderr) if part.strip())
    return "%s %s:\n%s" % (source, verdict, details)


class ValidateMienCheck(pyblish.api.InstancePlugin):
    """Facial animation meets its Mien requirements (mien-check)."""

    label = "Mien requirements"
    order = pyblish.api.ValidatorOrder
    families = ["animation", "facial"]
    hosts = ["blender", "shell", "python"]

    def process(self, instance):
        executable = _setting(instance, "mienCheck") or os.environ.get("MIEN_CHECK") or shutil.which("mien-check")
        if not executable:
            raise MienCheckFailed("mien-check not found: put it on PATH or set $MIEN_CHECK")
        requirements = requirement_files(instance)
        bpy = _blender_session()
        blender = _setting(instance, "mienBlender") or (bpy.app.binary_path if bpy else None)
        with tempfile.TemporaryDirectory(prefix="mien-pyblish-") as tmp:
            source = _setting(instance, "mienSource")
            shown = source
            if not source:
                source, shown = self._current_file(bpy, tmp)
            report = os.path.join(tmp, "report.json")
            command = check_command(executable, source, requirements, report, _setting(instance, "mienObject"), blender)
            self.log.info("running %s", subprocess.list2cmdline(command))
            p = subprocess.run(command, capture_output=True, text=True, errors="replace")
            if os.path.exists(report):
                with open(report, encoding="utf-8") as f:
                    instance.data["mienReport"] = json.load(f)
        for line in p.stdout.splitlines():
            self.log.info(line)
        if p.returncode != 0:
            raise MienCheckFailed(failure_message(shown, p.returncode, p.stdout, p.stderr))

    def _current_file(self, bpy, tmp):
        """The current Blender scene to check, and how to name it in messages.

        Always a copy saved now: what is checked is the scene as it is, unsaved edits
        included (edits made by scripts do not always mark the file as changed), and the
        current file, its path and its unsaved state are left alone.
        """
        if bpy is None:
            raise MienCheckFailed("no take to check: set instance.data['mienSource'] (a .blend or .csv)")
        name = os.path.basename(bpy.data.filepath) or "untitled.blend"
        copy = os.path.join(tmp, name)
        bpy.ops.wm.save_as_mainfile(filepath=copy, copy=True, check_existing=False)
        shown = bpy.data.filepath or "the unsaved Blender scene"
        if bpy.data.filepath and bpy.data.is_dirty:
            shown += " (with its unsaved changes)"
        return copy, shown
