"""check_binaries.py fails where it must, on real files: this machine's development build of
libmien (Debian's shared fmt and toml++, glibc 2.36), a release library checked as another
platform, and a program that only loads mien.dll checked as a library."""
import os
import subprocess
import sys

import pytest

HERE = os.path.dirname(os.path.abspath(__file__))
CHECK = os.path.join(HERE, "check_binaries.py")
sys.path.insert(0, HERE)
import check_binaries  # noqa: E402


def env_path(name):
    value = os.environ.get(name)
    assert value, "%s is not set: run this through ctest (tests/packaging/CMakeLists.txt)" % name
    assert os.path.exists(value), "%s=%s does not exist" % (name, value)
    return value


@pytest.fixture(scope="module")
def release():
    return env_path("MIEN_RELEASE_DIR")


def run_check(*args):
    p = subprocess.run([sys.executable, CHECK, "--header", env_path("MIEN_HEADER"), *args],
                       capture_output=True, text=True)
    return p.returncode, p.stdout + p.stderr


def test_development_build_is_not_portable():
    rc, out = run_check("--platform", "linux-x64", "--library", env_path("MIEN_DEV_LIBRARY"))
    assert rc == 1, out
    assert "needs libfmt.so.9, which is not among the libraries" in out, out
    assert "needs libtomlplusplus.so.3" in out, out
    # Debian 12's glibc is 2.36: the build picks up symbols newer than Blender's baseline.
    assert "above the 2.28 baseline" in out, out
    # Everything it exports is still there: only the portability problems are reported.
    assert "does not export" not in out, out


def test_release_library_of_another_architecture(release):
    rc, out = run_check("--platform", "macos-x64",
                        "--library", os.path.join(release, "macos-arm64", "dist", "libmien.dylib"))
    assert rc == 1, out
    assert "is built for arm64, macos-x64 needs x86_64" in out, out


def test_release_library_of_another_system(release):
    rc, out = run_check("--platform", "linux-x64",
                        "--library", os.path.join(release, "windows-x64", "dist", "mien.dll"))
    assert rc == 1, out
    assert "is not an ELF file (it starts like PE)" in out, out


def test_program_that_only_loads_the_dll_exports_nothing(release):
    rc, out = run_check("--platform", "windows-x64",
                        "--library", os.path.join(release, "windows-x64", "native", "mien_dll_load_test.exe"))
    assert rc == 1, out
    n = len(check_binaries.declared_functions(env_path("MIEN_HEADER")))
    assert n > 40  # the whole ABI, not a few names
    assert "does not export %d of the %d functions of mien.h: mien_abi_version" % (n, n) in out, out


def test_missing_file_is_bad_input():
    rc, out = run_check("--platform", "linux-x64", "--library", "/nonexistent/libmien.so")
    assert rc == 2, out
    assert "/nonexistent/libmien.so: no such file" in out, out
