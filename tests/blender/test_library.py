"""A missing or wrong library: the add-on still registers and says what is wrong and how to fix it."""
import os
import subprocess
import sys
import tempfile
import textwrap

import bpy

from mien import engine

HERE = os.path.dirname(os.path.abspath(__file__))
ADDON = os.path.join(os.path.dirname(os.path.dirname(HERE)), "addon")

PROBE = textwrap.dedent('''
    import sys
    sys.path.insert(0, %r)
    import bpy, mien
    mien.register()
    from mien import engine, ui
    print("AVAILABLE", engine.available())
    print("MESSAGE", engine.load_error())
    # operators refuse politely instead of failing
    print("POLL", bpy.ops.mien.check.poll())
    r = bpy.ops.mien.reload_library()
''')


def run_blender(env_lib):
    env = dict(os.environ)
    env["MIEN_LIBRARY"] = env_lib
    with tempfile.NamedTemporaryFile("w", suffix=".py", delete=False) as f:
        f.write(PROBE % ADDON)
    # bpy as a Python module has no Blender executable (binary_path is empty): its launcher
    # runs the probe in this Python, with Blender's command line
    blender = ([bpy.app.binary_path] if bpy.app.binary_path
               else [sys.executable, os.path.join(os.path.dirname(ADDON), "tools", "bpy_blender.py")])
    p = subprocess.run(blender + ["-b", "--factory-startup", "--python", f.name],
                       env=env, capture_output=True, text=True, timeout=120)
    return p.returncode, p.stdout + p.stderr


def test_missing_library_message():
    rc, out = run_blender("/nonexistent/libmien.so")
    assert rc == 0, out
    assert "AVAILABLE False" in out
    assert "/nonexistent/libmien.so (no such file)" in out
    assert "MIEN_LIBRARY" in out and "lib/" in out  # how to fix it
    assert "POLL False" in out
    assert "Traceback" not in out.split("POLL")[0]


def test_wrong_abi_version_message():
    d = tempfile.mkdtemp(prefix="mien-abi-")
    src = os.path.join(d, "fake.c")
    with open(src, "w") as f:
        f.write("unsigned mien_abi_version(void) { return 999; }\n")
    so = os.path.join(d, "libmien.so")
    subprocess.run(["cc", "-shared", "-fPIC", "-o", so, src], check=True)
    rc, out = run_blender(so)
    assert rc == 0, out
    assert "AVAILABLE False" in out
    assert "ABI version 999, this add-on needs %d" % engine.ABI_VERSION in out


def test_not_a_library():
    d = tempfile.mkdtemp(prefix="mien-bad-")
    so = os.path.join(d, "libmien.so")
    with open(so, "w") as f:
        f.write("not an ELF file\n")
    ok = engine.load(so)
    try:
        assert not ok
        assert "cannot be loaded" in engine.load_error()
    finally:
        assert engine.load()  # back to the real library for the other tests


def test_errors_carry_last_error():
    m = engine.Model()
    try:
        m.channel_add("A", 0, 1, 0)
        try:
            m.channel_set_cps(0, [5.0, 1.0], [0.0, 0.0])
        except engine.MienError as e:
            assert e.status == engine.ERROR_INVALID_ARGUMENT
            assert e.message and e.message in str(e)
        else:
            raise AssertionError("decreasing times were accepted")
        try:
            m.requirements_load_string("[[requirement]]\nname = 1\n", "bad.toml")
        except engine.MienError as e:
            assert e.status == engine.ERROR_PARSE
            assert "bad.toml:" in e.message
        else:
            raise AssertionError("a bad requirement file was accepted")
    finally:
        m.close()
