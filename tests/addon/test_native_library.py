"""addon/mien/native_library.py on real files: the release libraries of all four platforms (on
this Linux x86-64 machine the others are the wrong-system and wrong-architecture cases), the
development build, and small libraries compiled here that are not, or not quite, libmien."""
import importlib.util
import os
import shutil
import subprocess
import sys

import pytest

SOURCE = os.environ.get("MIEN_SOURCE_DIR") or os.path.dirname(os.path.dirname(
    os.path.dirname(os.path.abspath(__file__))))
ADDON = os.path.join(SOURCE, "addon", "mien")
sys.path.insert(0, ADDON)
import native_library as nl  # noqa: E402

ABI_VERSION = 1


def release_file(platform, name):
    folder = os.environ.get("MIEN_RELEASE_DIR")
    assert folder, "MIEN_RELEASE_DIR is not set: run this through ctest (tests/addon/)"
    path = os.path.join(folder, platform, "dist", name)
    assert os.path.isfile(path), "%s is missing: tools/build-release.sh %s builds it" % (path, platform)
    return path


@pytest.fixture(scope="module")
def libs():
    return {
        "linux-x64": release_file("linux-x64", "libmien.so"),
        "windows-x64": release_file("windows-x64", "mien.dll"),
        "macos-arm64": release_file("macos-arm64", "libmien.dylib"),
        "macos-x64": release_file("macos-x64", "libmien.dylib"),
    }


def compile_library(tmp_path, name, source):
    src = tmp_path / (name + ".c")
    src.write_text(source)
    out = tmp_path / name
    subprocess.run(["cc", "-shared", "-fPIC", "-o", str(out), str(src)], check=True)
    return str(out)


def load_engine():
    """engine.py loaded on its own, as native/bench/kiwi_compare.py does (no bpy here)."""
    spec = importlib.util.spec_from_file_location("mien_engine_under_test",
                                                  os.path.join(ADDON, "engine.py"))
    engine = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(engine)
    return engine


def test_headers_of_every_platform(libs):
    expected = {"linux-x64": ("ELF", ["x86_64"]), "windows-x64": ("PE", ["x86_64"]),
                "macos-arm64": ("Mach-O", ["arm64"]), "macos-x64": ("Mach-O", ["x86_64"])}
    for platform, path in libs.items():
        info = nl.binary_info(path)
        assert (info.format, info.architectures) == expected[platform], (platform, info)


def test_universal_macos_library(libs, tmp_path):
    lipo = shutil.which("llvm-lipo") or shutil.which("llvm-lipo-14")
    assert lipo, "llvm-lipo not found: install Debian's llvm package"
    fat = str(tmp_path / "libmien.dylib")
    subprocess.run([lipo, "-create", libs["macos-arm64"], libs["macos-x64"], "-output", fat],
                   check=True)
    assert sorted(nl.binary_info(fat).architectures) == ["arm64", "x86_64"]
    assert nl.unfit_reason(fat, "macos", "arm64") is None
    assert nl.unfit_reason(fat, "macos", "x86_64") is None


def test_wrong_architecture_is_named(libs):
    assert nl.unfit_reason(libs["macos-arm64"], "macos", "x86_64") == \
        "wrong architecture: built for arm64, this Blender runs x86_64"
    assert nl.unfit_reason(libs["macos-x64"], "macos", "arm64") == \
        "wrong architecture: built for x86_64, this Blender runs arm64"
    assert nl.unfit_reason(libs["windows-x64"], "windows", "arm64") == \
        "wrong architecture: built for x86_64, this Blender runs arm64"


def test_wrong_system_is_named(libs):
    assert nl.unfit_reason(libs["windows-x64"], "linux", "x86_64") == \
        "wrong system: a Windows library (PE), this Blender runs on Linux"
    assert nl.unfit_reason(libs["macos-arm64"], "windows", "x86_64") == \
        "wrong system: a macOS library (Mach-O), this Blender runs on Windows"
    assert nl.unfit_reason(libs["linux-x64"], "macos", "arm64") == \
        "wrong system: a Linux library (ELF), this Blender runs on macOS"


def test_each_platform_fits_its_own_host(libs):
    hosts = {"linux-x64": ("linux", "x86_64"), "windows-x64": ("windows", "x86_64"),
             "macos-arm64": ("macos", "arm64"), "macos-x64": ("macos", "x86_64")}
    for platform, (system, arch) in hosts.items():
        assert nl.unfit_reason(libs[platform], system, arch) is None, platform
        assert nl.platform_tag(system, arch) == platform


def test_host_names():
    assert nl.host_system("linux") == "linux"
    assert nl.host_system("win32") == "windows"
    assert nl.host_system("darwin") == "macos"
    assert nl.host_architecture("AMD64") == "x86_64"
    assert nl.host_architecture("aarch64") == "arm64"
    assert nl.library_file_name("windows") == "mien.dll"
    assert nl.library_file_name("macos") == "libmien.dylib"
    assert nl.library_file_name("linux") == "libmien.so"


def test_release_library_loads_here(libs):
    # The glibc 2.28 build loads into this machine's Python and has every function the add-on
    # declares.
    engine = load_engine()
    lib, path = nl.load_first([libs["linux-x64"]], engine.ABI_VERSION, engine._SIGNATURES)
    assert path == libs["linux-x64"]
    assert lib.mien_version_string().decode()


def test_development_library_loads_too():
    path = os.environ.get("MIEN_DEV_LIBRARY")
    assert path and os.path.isfile(path), "MIEN_DEV_LIBRARY is not set to the built library"
    engine = load_engine()
    lib, _ = nl.load_first([path], engine.ABI_VERSION, engine._SIGNATURES)
    assert lib.mien_abi_version() == engine.ABI_VERSION


def test_every_reason_in_one_message(libs, tmp_path):
    text_file = tmp_path / "libmien.so"
    text_file.write_text("not a library\n")
    wrong_abi = compile_library(tmp_path, "wrong-abi.so",
                                "unsigned mien_abi_version(void) { return 999; }\n")
    only_version = compile_library(tmp_path, "only-version.so",
                                   "unsigned mien_abi_version(void) { return %d; }\n" % ABI_VERSION)
    no_abi = compile_library(tmp_path, "other.so", "int other_function(void) { return 1; }\n")
    missing = str(tmp_path / "missing" / "libmien.so")
    paths = [missing, str(text_file), libs["windows-x64"], wrong_abi, no_abi, only_version]
    with pytest.raises(nl.LoadFailure) as caught:
        nl.load_first(paths, ABI_VERSION, {"mien_abi_version": (None, []),
                                            "mien_model_create": (None, [])},
                      system="linux", architecture="x86_64")
    tried = dict(caught.value.tried)
    assert list(tried) == paths  # each file, in the order tried
    assert tried[missing] == "no such file"
    assert tried[str(text_file)].startswith("cannot be loaded: not a library")
    assert tried[libs["windows-x64"]].startswith("wrong system: a Windows library")
    assert tried[wrong_abi].startswith("wrong ABI version: ABI version 999, this add-on needs 1")
    assert tried[no_abi] == "not libmien: no mien_abi_version"
    assert tried[only_version] == "not the libmien of this add-on: missing functions: mien_model_create"
    message = str(caught.value)
    for path in paths:
        assert "%s (%s)" % (path, tried[path]) in message


def test_candidates_in_order(tmp_path):
    env = {"MIEN_LIBRARY": "/somewhere/libmien.so"}
    paths = nl.candidate_paths(str(tmp_path), "mien", environ=env, system="linux")
    assert paths == [("/somewhere/libmien.so", "$MIEN_LIBRARY"),
                     (os.path.join(str(tmp_path), "lib", "libmien.so"), "the add-on's lib/ folder")]
    paths = nl.candidate_paths(str(tmp_path), "mien", environ={}, system="windows")
    assert paths == [(os.path.join(str(tmp_path), "lib", "mien.dll"), "the add-on's lib/ folder")]
    # Outside Blender there is no extension user folder to look in.
    assert "bpy" not in sys.modules
    assert nl.extension_user_lib_dir("bl_ext.user_default.mien") is None


def test_engine_names_every_file_and_the_fix(libs, monkeypatch):
    monkeypatch.setenv("MIEN_LIBRARY", libs["windows-x64"])
    engine = load_engine()
    assert engine.load() is False
    assert not engine.available()
    message = engine.load_error()
    assert "%s (wrong system: a Windows library (PE), this Blender runs on Linux)" % libs["windows-x64"] in message
    assert "%s (no such file)" % engine.addon_library_path() in message
    assert "mien-VERSION-linux-x64.zip" in message and "MIEN_LIBRARY" in message
    assert engine.load_error_short() in message and "Fix:" not in engine.load_error_short()

    monkeypatch.setenv("MIEN_LIBRARY", libs["linux-x64"])
    assert engine.load() is True
    assert engine.library_path() == libs["linux-x64"]
    assert engine.abi_version() == engine.ABI_VERSION and engine.load_error() == ""
