# SPDX-License-Identifier: GPL-3.0-or-later
"""Finding and loading libmien for the platform Blender runs on.

Pure Python (bpy is imported only inside extension_user_lib_dir(), and only when present), so
it can be tested with any Python 3.10+. A library is looked for, in this order:
  1. $MIEN_LIBRARY (a path to the library file);
  2. the add-on's own lib/ folder;
  3. on Blender 4.2+, the extension's user folder (bpy.utils.extension_path_user(__package__,
     path="lib")): extension folders may be read-only and are replaced on every upgrade, so a
     library put there by hand survives where the add-on's own folder does not.
Before a file is handed to the dynamic loader, its header is read to tell a missing file, a
file that is no library, a library of another system and one built for another processor
apart; a library that loads is then checked for libmien's ABI version and every function the
binding declares. When nothing loads, the message names each file looked at and why it failed.
"""

import ctypes
import os
import platform
import struct
import sys

# The file name of the library on each system, as the release builds name it.
LIBRARY_FILE_NAMES = {"linux": "libmien.so", "windows": "mien.dll", "macos": "libmien.dylib"}
# What people call each binary format's system.
FORMAT_SYSTEMS = {"ELF": "linux", "PE": "windows", "Mach-O": "macos"}
SYSTEM_LABELS = {"linux": "Linux", "windows": "Windows", "macos": "macOS"}
# Blender's platform names (blender_manifest.toml) by system and processor.
PLATFORM_TAGS = {("linux", "x86_64"): "linux-x64", ("windows", "x86_64"): "windows-x64",
                 ("windows", "arm64"): "windows-arm64", ("macos", "x86_64"): "macos-x64",
                 ("macos", "arm64"): "macos-arm64"}

_ELF_MACHINES = {3: "x86", 40: "arm", 62: "x86_64", 183: "arm64"}
_PE_MACHINES = {0x14C: "x86", 0x8664: "x86_64", 0xAA64: "arm64", 0x1C4: "arm"}
_MACHO_CPUS = {7: "x86", 0x01000007: "x86_64", 12: "arm", 0x0100000C: "arm64"}
_MACHINE_ALIASES = {"amd64": "x86_64", "x64": "x86_64", "x86_64": "x86_64", "aarch64": "arm64",
                    "arm64": "arm64", "i386": "x86", "i686": "x86", "x86": "x86"}


def host_system(sys_platform=None):
    """'linux', 'windows' or 'macos' (or sys.platform itself for any other system)."""
    p = sys_platform or sys.platform
    if p.startswith("linux"):
        return "linux"
    if p in ("win32", "cygwin"):
        return "windows"
    if p == "darwin":
        return "macos"
    return p


def host_architecture(machine=None):
    """The processor this Python runs on, in the names binary_info() uses."""
    m = (machine if machine is not None else platform.machine()).lower()
    return _MACHINE_ALIASES.get(m, m or "unknown")


def platform_tag(system=None, architecture=None):
    """Blender's name for the platform (linux-x64, macos-arm64, ...), or None if it has none."""
    return PLATFORM_TAGS.get((system or host_system(), architecture or host_architecture()))


def library_file_name(system=None):
    return LIBRARY_FILE_NAMES.get(system or host_system(), "libmien.so")


class BinaryInfo:
    """What a file's header says: its format ('ELF', 'PE', 'Mach-O') and the processors it
    holds code for (several for a universal Mach-O)."""

    def __init__(self, fmt, architectures):
        self.format = fmt
        self.architectures = architectures

    @property
    def system(self):
        return FORMAT_SYSTEMS[self.format]

    def __repr__(self):
        return "BinaryInfo(%r, %r)" % (self.format, self.architectures)


def binary_info(path):
    """Reads the header of `path`: a BinaryInfo, or None when it is no ELF, PE or Mach-O file.
    Raises OSError when the file cannot be read."""
    with open(path, "rb") as f:
        head = f.read(64)
        if head[:4] == b"\x7fELF" and len(head) >= 20:
            # e_machine sits at offset 18 in both ELF classes; e_ident[5] gives the byte order.
            order = "<" if head[5] == 1 else ">"
            machine = struct.unpack(order + "H", head[18:20])[0]
            return BinaryInfo("ELF", [_ELF_MACHINES.get(machine, "machine %d" % machine)])
        if head[:2] == b"MZ" and len(head) >= 64:
            pe_offset = struct.unpack("<I", head[60:64])[0]
            f.seek(pe_offset)
            pe = f.read(6)
            if pe[:4] != b"PE\0\0" or len(pe) < 6:
                return None
            machine = struct.unpack("<H", pe[4:6])[0]
            return BinaryInfo("PE", [_PE_MACHINES.get(machine, "machine 0x%x" % machine)])
        if head[:4] in (b"\xcf\xfa\xed\xfe", b"\xce\xfa\xed\xfe") and len(head) >= 8:
            cpu = struct.unpack("<i", head[4:8])[0] & 0xFFFFFFFF
            return BinaryInfo("Mach-O", [_MACHO_CPUS.get(cpu, "cpu type 0x%x" % cpu)])
        if head[:4] == b"\xca\xfe\xba\xbe" and len(head) >= 8:
            # A universal binary: a big-endian list of (cputype, subtype, offset, size, align).
            count = struct.unpack(">I", head[4:8])[0]
            if not 0 < count < 32:  # Java class files share this magic
                return None
            f.seek(8)
            table = f.read(20 * count)
            cpus = [struct.unpack(">I", table[i * 20:i * 20 + 4])[0] for i in range(len(table) // 20)]
            return BinaryInfo("Mach-O", [_MACHO_CPUS.get(c, "cpu type 0x%x" % c) for c in cpus])
    return None


def unfit_reason(path, system=None, architecture=None):
    """Why `path` cannot be libmien for this system and processor, read from the file without
    loading it; None when it may be."""
    system = system or host_system()
    architecture = architecture or host_architecture()
    if not os.path.exists(path):
        return "no such file"
    if not os.path.isfile(path):
        return "not a file"
    try:
        info = binary_info(path)
    except OSError as e:
        return "cannot be read: %s" % (e.strerror or e)
    if info is None:
        return "cannot be loaded: not a library (neither ELF, PE nor Mach-O)"
    if info.system != system:
        return ("wrong system: a %s library (%s), this Blender runs on %s"
                % (SYSTEM_LABELS[info.system], info.format, SYSTEM_LABELS.get(system, system)))
    if architecture not in info.architectures:
        return ("wrong architecture: built for %s, this Blender runs %s"
                % (" and ".join(info.architectures), architecture))
    return None


def extension_user_lib_dir(package):
    """The lib/ folder in the extension's user folder on Blender 4.2+, or None (older Blender,
    outside Blender, or installed as a legacy add-on rather than an extension)."""
    if "bpy" not in sys.modules:
        return None
    utils = getattr(sys.modules["bpy"], "utils", None)
    extension_path_user = getattr(utils, "extension_path_user", None)
    if extension_path_user is None or not package:
        return None
    try:
        return extension_path_user(package, path="lib", create=False)
    except (ValueError, TypeError, KeyError, RuntimeError):
        # Blender refuses packages that are no extension (a legacy add-on install).
        return None


def candidate_paths(addon_dir, package=None, environ=None, system=None):
    """[(path, where it comes from)] in the order they are tried."""
    environ = os.environ if environ is None else environ
    name = library_file_name(system)
    paths = []
    env = environ.get("MIEN_LIBRARY", "").strip()
    if env:
        paths.append((env, "$MIEN_LIBRARY"))
    paths.append((os.path.join(addon_dir, "lib", name), "the add-on's lib/ folder"))
    user_dir = extension_user_lib_dir(package)
    if user_dir:
        paths.append((os.path.join(user_dir, name), "the extension's user folder"))
    return paths


class LoadFailure(Exception):
    """No candidate could be loaded. `tried` is [(path, reason)], one per file looked at."""

    def __init__(self, tried):
        self.tried = tried
        super().__init__(describe_tried(tried))


def describe_tried(tried):
    return "libmien could not be loaded; tried " + "; ".join(
        "%s (%s)" % (path, reason) for path, reason in tried)


def load_library(path, abi_version, signatures, system=None, architecture=None):
    """Loads one file as libmien and declares `signatures` ({name: (restype, argtypes)}) on it.
    Returns the ctypes library; raises LoadFailure with the reason otherwise."""
    reason = unfit_reason(path, system, architecture)
    if reason:
        raise LoadFailure([(path, reason)])
    try:
        lib = ctypes.CDLL(path)
    except OSError as e:
        raise LoadFailure([(path, "cannot be loaded: %s" % e)])
    try:
        version = lib.mien_abi_version
    except AttributeError:
        raise LoadFailure([(path, "not libmien: no mien_abi_version")])
    version.restype = ctypes.c_uint32
    version.argtypes = []
    v = int(version())
    if v != abi_version:
        raise LoadFailure([(path, "wrong ABI version: ABI version %d, this add-on needs %d: "
                                  "install the add-on and library from the same build"
                            % (v, abi_version))])
    missing = []
    for name, (restype, argtypes) in signatures.items():
        try:
            fn = getattr(lib, name)
        except AttributeError:
            missing.append(name)
            continue
        fn.restype = restype
        fn.argtypes = argtypes
    if missing:
        raise LoadFailure([(path, "not the libmien of this add-on: missing functions: %s"
                            % ", ".join(missing))])
    return lib


def load_first(paths, abi_version, signatures, system=None, architecture=None):
    """Tries each path in turn: (library, path) of the first that loads, else LoadFailure
    naming every file tried."""
    tried = []
    for path in paths:
        try:
            return load_library(path, abi_version, signatures, system, architecture), path
        except LoadFailure as e:
            tried.extend(e.tried)
    raise LoadFailure(tried)
