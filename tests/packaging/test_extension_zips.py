"""The extension zips (addon/CMakeLists.txt, mien-extension-zips): one per platform, each with
the add-on, a manifest naming only its platform, and only its own library, of the right format
and processor (read from the library's header bytes)."""
import os
import sys
import tomllib
import zipfile

import pytest

SOURCE = os.environ.get("MIEN_SOURCE_DIR", "")
sys.path.insert(0, os.path.join(SOURCE, "addon", "mien"))
import native_library  # noqa: E402  (pure Python: no bpy needed)

EXPECTED = {
    "linux-x64": ("libmien.so", "ELF", "x86_64"),
    "windows-x64": ("mien.dll", "PE", "x86_64"),
    "macos-arm64": ("libmien.dylib", "Mach-O", "arm64"),
    "macos-x64": ("libmien.dylib", "Mach-O", "x86_64"),
}


def zip_path(platform):
    folder = os.environ.get("MIEN_ZIP_DIR")
    version = os.environ.get("MIEN_PROJECT_VERSION")
    assert folder and version and SOURCE, "run through ctest (tests/packaging/CMakeLists.txt)"
    return os.path.join(folder, "mien-%s-%s.zip" % (version, platform))


@pytest.mark.parametrize("platform", sorted(EXPECTED))
def test_zip_carries_its_platform_only(platform, tmp_path):
    path = zip_path(platform)
    assert os.path.isfile(path), "%s was not built" % path
    with zipfile.ZipFile(path) as z:
        names = z.namelist()
        manifest = tomllib.loads(z.read("blender_manifest.toml").decode("utf-8"))
        assert manifest["platforms"] == [platform]
        assert manifest["version"] == os.environ["MIEN_PROJECT_VERSION"]
        assert manifest["id"] == "mien" and manifest["type"] == "add-on"

        libraries = [n for n in names if n.startswith("lib/") and not n.endswith("/")]
        name, fmt, arch = EXPECTED[platform]
        assert libraries == ["lib/" + name], names
        z.extract(libraries[0], tmp_path)
        info = native_library.binary_info(os.path.join(tmp_path, libraries[0]))
        assert info is not None and info.format == fmt and info.architectures == [arch], info

        # The add-on itself and the expression library travel with it; no build leftovers.
        for required in ("__init__.py", "engine.py", "native_library.py", "expressions/blink.toml"):
            assert required in names, (required, names)
        assert not [n for n in names if "__pycache__" in n or n.endswith(".pyc")]


def test_all_platforms_zip_carries_every_library(tmp_path):
    """One folder mien/ (Blender 3.4-4.1's Install Add-on needs it), the manifest naming all
    four platforms, and each system's library under the name the add-on looks for: the two
    macOS builds joined into one universal libmien.dylib, byte for byte the release builds."""
    path = zip_path("all-platforms")
    assert os.path.isfile(path), "%s was not built" % path
    with zipfile.ZipFile(path) as z:
        names = z.namelist()
        assert {n.split("/")[0] for n in names} == {"mien"}, names
        manifest = tomllib.loads(z.read("mien/blender_manifest.toml").decode("utf-8"))
        assert sorted(manifest["platforms"]) == sorted(EXPECTED)
        libraries = sorted(n for n in names if n.startswith("mien/lib/") and not n.endswith("/"))
        assert libraries == ["mien/lib/libmien.dylib", "mien/lib/libmien.so", "mien/lib/mien.dll"]
        z.extractall(tmp_path)
    lib = os.path.join(tmp_path, "mien", "lib")
    linux = native_library.binary_info(os.path.join(lib, "libmien.so"))
    windows = native_library.binary_info(os.path.join(lib, "mien.dll"))
    mac = native_library.binary_info(os.path.join(lib, "libmien.dylib"))
    assert (linux.format, linux.architectures) == ("ELF", ["x86_64"])
    assert (windows.format, windows.architectures) == ("PE", ["x86_64"])
    assert mac.format == "Mach-O" and sorted(mac.architectures) == ["arm64", "x86_64"], mac
    release = os.environ["MIEN_RELEASE_DIR"]
    for name, platform in (("libmien.so", "linux-x64"), ("mien.dll", "windows-x64")):
        with open(os.path.join(lib, name), "rb") as shipped, \
                open(os.path.join(release, platform, "dist", name), "rb") as built:
            assert shipped.read() == built.read(), "%s is not the %s release build" % (name, platform)
    for system, architecture in (("linux", "x86_64"), ("windows", "x86_64"),
                                 ("macos", "arm64"), ("macos", "x86_64")):
        chosen = os.path.join(lib, native_library.library_file_name(system))
        assert native_library.unfit_reason(chosen, system, architecture) is None, (system, architecture)
    for required in ("__init__.py", "engine.py", "native_library.py", "expressions/blink.toml"):
        assert "mien/" + required in names, (required, names)
    assert not [n for n in names if "__pycache__" in n or n.endswith(".pyc")]
