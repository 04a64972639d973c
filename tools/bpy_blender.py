"""Blender's command line, run on bpy (Blender as a Python module from PyPI).

bpy has no executable; this launcher takes the part of Blender's command line that Mien's
scripts and mien-check use and runs it with the Python bpy is installed in:

    PYTHON tools/bpy_blender.py [-b|--background] [--factory-startup] [-noaudio]
        [-Y|--enable-autoexec|--disable-autoexec] [--python-exit-code N] [FILE.blend]
        [--python SCRIPT | --python-expr CODE]... [--version] [-- ARGS...]

tools/install-bpy.sh writes BUILD/bpy/LABEL/blender, a shell wrapper that runs this with that
environment's Python, so it stands in for `blender` wherever a path to Blender is taken
($MIEN_BLENDER, mien-check --blender, tools/demo.sh).

What differs from Blender: bpy always runs in the background with factory settings (the
user's startup file, preferences and extensions are not loaded; add-ons are enabled by
scripts), so -b and --factory-startup are accepted and change nothing; auto-exec of scripts in
files is off as in Blender's default. The scripts run in order as Blender runs them: sys.argv
is Blender's ([launcher, options..., "--", ARGS]), an uncaught error exits with the
--python-exit-code status (0 without it, as Blender does), sys.exit(n) exits n.
"""
import os
import runpy
import sys
import traceback

USAGE = __doc__.split("\n\n")[1]


def fail(msg):
    print("bpy_blender: %s\n%s" % (msg, USAGE), file=sys.stderr)
    sys.exit(2)


def parse(argv):
    steps = []          # ("file", path) | ("python", path) | ("expr", code) | ("version",)
    exit_code = 0
    i = 0
    while i < len(argv):
        a = argv[i]
        if a == "--":
            break
        if a in ("-b", "--background", "--factory-startup", "-noaudio", "-Y", "--enable-autoexec",
                 "--disable-autoexec"):
            i += 1
        elif a in ("--python-exit-code", "--python", "-P", "--python-expr"):
            if i + 1 >= len(argv):
                fail("%s needs a value" % a)
            v = argv[i + 1]
            if a == "--python-exit-code":
                if not v.isdigit() or not 0 <= int(v) <= 255:
                    fail("--python-exit-code takes 0-255, not %r" % v)
                exit_code = int(v)
            elif a == "--python-expr":
                steps.append(("expr", v))
            else:
                if not os.path.isfile(v):
                    fail("no such script: %s" % v)
                steps.append(("python", os.path.abspath(v)))
            i += 2
        elif a in ("-v", "--version"):
            steps.append(("version",))
            i += 1
        elif a.startswith("-"):
            fail("unsupported option %r (this launcher takes a subset of Blender's command line)" % a)
        else:
            steps.append(("file", os.path.abspath(a)))
            i += 1
    return steps, exit_code


def main():
    argv = sys.argv[1:]
    steps, exit_code = parse(argv)
    import bpy  # after parsing: a usage error costs no Blender start

    # Blender's own argv, so scripts find their arguments after "--" as they do in Blender.
    sys.argv = [sys.argv[0]] + argv
    for step in steps:
        kind = step[0]
        try:
            if kind == "version":
                print("Blender %s (bpy module, Python %d.%d)" % (bpy.app.version_string, *sys.version_info[:2]))
            elif kind == "file":
                bpy.ops.wm.open_mainfile(filepath=step[1], load_ui=False, use_scripts=False)
            elif kind == "expr":
                exec(compile(step[1], "<string>", "exec"), {"__name__": "__main__"})
            else:
                runpy.run_path(step[1], run_name="__main__")
        except SystemExit as e:
            code = e.code
            if code is None:
                code = 0
            elif not isinstance(code, int):
                print(code, file=sys.stderr)
                code = 1
            sys.stdout.flush()
            os._exit(code)  # bpy's exit handlers would report Blender's leak check on stderr
        except BaseException:
            traceback.print_exc()
            sys.stdout.flush()
            sys.stderr.flush()
            if exit_code:
                os._exit(exit_code)
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(0)


if __name__ == "__main__":
    main()
