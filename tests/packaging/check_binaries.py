#!/usr/bin/env python3
"""Checks that built libmien libraries and mien-check executables are fit to ship.

    check_binaries.py --platform PLATFORM --header mien.h [--library FILE] [--executable FILE]...

For each file, with llvm's tools (llvm-readobj, llvm-nm, llvm-objdump):
  - it is a binary of the platform's format and architecture;
  - every library it needs is on the platform's allowed list (the system's own libraries);
  - linux-x64: no glibc symbol version above 2.28, Blender's glibc baseline;
  - a library exports every mien_* function that mien.h declares.
Exit status: 0 when every file passes, 1 when one fails (each reason on its own line),
2 on bad input (unknown platform, missing file or tool).
"""

import argparse
import fnmatch
import os
import re
import shutil
import subprocess
import sys

GLIBC_BASELINE = (2, 28)

# What every machine of the platform has. Anything else (libstdc++, libgcc_s, libfmt, a MinGW
# runtime DLL, a Homebrew dylib) would have to be shipped beside libmien, and is not.
ALLOWED_LIBRARIES = {
    "linux-x64": ["libc.so.6", "libm.so.6", "libpthread.so.0", "libdl.so.2",
                  "ld-linux-x86-64.so.2"],
    # Windows 10 and newer: the kernel and the Universal C runtime (api-ms-win-crt-* forward
    # into ucrtbase.dll).
    "windows-x64": ["kernel32.dll", "ntdll.dll", "advapi32.dll", "bcrypt.dll", "user32.dll",
                    "ws2_32.dll", "ucrtbase.dll", "api-ms-win-crt-*.dll",
                    "api-ms-win-core-*.dll"],
    "macos-arm64": ["/usr/lib/libSystem.B.dylib", "/usr/lib/libc++.1.dylib"],
    "macos-x64": ["/usr/lib/libSystem.B.dylib", "/usr/lib/libc++.1.dylib"],
}
# Windows file names are case-insensitive; the others are compared exactly.
CASE_INSENSITIVE = {"windows-x64"}

# The header bytes each platform's files start with and the architecture they must carry, as
# the number llvm-readobj --file-headers prints in parentheses after its name (e_machine, PE
# Machine, Mach-O CpuType), with the name for messages.
EXPECTED_FORMAT = {
    "linux-x64": ("ELF", 0x3E, "x86_64"),
    "windows-x64": ("PE", 0x8664, "x86_64"),
    "macos-arm64": ("Mach-O", 0x100000C, "arm64"),
    "macos-x64": ("Mach-O", 0x1000007, "x86_64"),
}
ARCHITECTURE_NAMES = {0x3E: "x86_64", 0xB7: "arm64", 0x8664: "x86_64", 0xAA64: "arm64",
                      0x100000C: "arm64", 0x1000007: "x86_64"}


class BadInput(Exception):
    pass


def find_tool(name):
    for candidate in (name, name + "-14", name + "-15", name + "-16"):
        path = shutil.which(candidate)
        if path:
            return path
    raise BadInput("%s not found: install Debian's llvm package (tools/install-deps.sh)" % name)


def run(tool, *args):
    result = subprocess.run([find_tool(tool), *args], capture_output=True, text=True)
    if result.returncode != 0:
        raise BadInput("%s %s failed: %s" % (tool, " ".join(args), result.stderr.strip()))
    return result.stdout


def declared_functions(header):
    """The mien_* functions mien.h declares (every MIEN_API declaration)."""
    with open(header, encoding="utf-8") as f:
        text = f.read()
    text = re.sub(r"/\*.*?\*/", " ", text, flags=re.S)
    names = re.findall(r"\bMIEN_API\b[^;{}()]*?\b(mien_\w+)\s*\(", text)
    if not names:
        raise BadInput("%s declares no MIEN_API function: is it mien.h?" % header)
    return sorted(set(names))


def file_format(path):
    with open(path, "rb") as f:
        head = f.read(4)
    if head == b"\x7fELF":
        return "ELF"
    if head[:2] == b"MZ":
        return "PE"
    if head in (b"\xcf\xfa\xed\xfe", b"\xce\xfa\xed\xfe", b"\xca\xfe\xba\xbe"):
        return "Mach-O"
    return "unknown"


def architecture(path, fmt):
    """The machine number of the file's header, or None."""
    headers = run("llvm-readobj", "--file-headers", path)
    key = {"ELF": "Machine", "PE": "Machine", "Mach-O": "CpuType"}[fmt]
    m = re.search(r"^\s*%s:.*\((0x[0-9A-Fa-f]+)\)" % key, headers, flags=re.M)
    return int(m.group(1), 16) if m else None


def needed_libraries(path, fmt):
    """(libraries needed, the file's own install name on Mach-O or None)."""
    if fmt == "ELF":
        out = run("llvm-readobj", "--needed-libs", path)
        block = re.search(r"NeededLibraries \[(.*?)\]", out, flags=re.S)
        return (block.group(1).split() if block else []), None
    if fmt == "PE":
        out = run("llvm-readobj", "--coff-imports", path)
        return sorted(set(re.findall(r"^\s*Name:\s*(\S+\.dll)\s*$", out, flags=re.M | re.I))), None
    out = run("llvm-objdump", "--macho", "--dylibs-used", path)
    # The first line names the file itself; each dylib line is "\tPATH (compatibility ...)".
    used = [line.split(" (")[0].strip() for line in out.splitlines()[1:] if line.strip()]
    # A library's own install name is listed too: it is not a dependency.
    own = run("llvm-objdump", "--macho", "--dylib-id", path).splitlines()[1:]
    own = own[0].strip() if own else None
    return [u for u in used if u != own], own


def glibc_versions(path):
    out = run("llvm-readobj", "--version-info", path)
    block = out.split("VersionRequirements", 1)
    names = re.findall(r"Name:\s*GLIBC_([0-9.]+)", block[1]) if len(block) == 2 else []
    return sorted({tuple(int(x) for x in v.split(".")) for v in names})


def exported_symbols(path, fmt):
    if fmt == "PE":
        out = run("llvm-readobj", "--coff-exports", path)
        return set(re.findall(r"^\s*Name:\s*(\S+)\s*$", out, flags=re.M))
    args = ["--defined-only", "--extern-only", "--format=just-symbols"]
    if fmt == "ELF":
        args.append("--dynamic")
    names = run("llvm-nm", *args, path).split()
    # Mach-O prefixes C symbols with an underscore.
    return {n[1:] if fmt == "Mach-O" and n.startswith("_") else n for n in names}


def allowed(name, platform):
    patterns = ALLOWED_LIBRARIES[platform]
    if platform in CASE_INSENSITIVE:
        return any(fnmatch.fnmatch(name.lower(), p.lower()) for p in patterns)
    return any(fnmatch.fnmatchcase(name, p) for p in patterns)


def check(path, platform, is_library, functions):
    """Returns (problems, summary) for one file."""
    if not os.path.isfile(path):
        raise BadInput("%s: no such file" % path)
    problems = []
    want_format, want_machine, want_arch = EXPECTED_FORMAT[platform]
    fmt = file_format(path)
    if fmt != want_format:
        article = "an" if want_format[0] in "AEIOU" else "a"
        return (["is not %s %s file (it starts like %s), so it is not a %s binary"
                 % (article, want_format, fmt, platform)], "")
    machine = architecture(path, fmt)
    if machine != want_machine:
        arch = ARCHITECTURE_NAMES.get(machine, "machine %s" % (hex(machine) if machine is not None else "unknown"))
        problems.append("is built for %s, %s needs %s" % (arch, platform, want_arch))

    needed, install_name = needed_libraries(path, fmt)
    if install_name and install_name.startswith("/") and not allowed(install_name, platform):
        problems.append("has the install name %s, a path of the machine it was built on "
                        "(@rpath/... is expected)" % install_name)
    for lib in needed:
        if not allowed(lib, platform):
            problems.append("needs %s, which is not among the libraries every %s system has "
                            "(%s)" % (lib, platform, ", ".join(ALLOWED_LIBRARIES[platform])))
    summary = ["needs " + (", ".join(needed) or "nothing")]

    if platform == "linux-x64":
        versions = glibc_versions(path)
        too_new = [v for v in versions if v > GLIBC_BASELINE]
        for v in too_new:
            problems.append("needs glibc symbol version GLIBC_%s, above the 2.%d baseline of "
                            "Blender's Linux builds" % (".".join(map(str, v)), GLIBC_BASELINE[1]))
        if versions:
            summary.append("highest glibc symbol version GLIBC_%s" % ".".join(map(str, versions[-1])))

    if is_library:
        exported = exported_symbols(path, fmt)
        missing = [f for f in functions if f not in exported]
        if missing:
            problems.append("does not export %d of the %d functions of mien.h: %s"
                            % (len(missing), len(functions), ", ".join(missing)))
        else:
            summary.append("exports all %d functions of mien.h" % len(functions))
    return problems, "; ".join(summary)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--platform", required=True, choices=sorted(ALLOWED_LIBRARIES))
    parser.add_argument("--header", required=True, help="mien.h, for the list of functions")
    parser.add_argument("--library", action="append", default=[], help="a libmien to check")
    parser.add_argument("--executable", action="append", default=[], help="an executable to check")
    args = parser.parse_args(argv)
    if not args.library and not args.executable:
        parser.error("nothing to check: give --library or --executable")
    try:
        functions = declared_functions(args.header)
        failed = False
        for path, is_library in [(p, True) for p in args.library] + [(p, False) for p in args.executable]:
            problems, summary = check(path, args.platform, is_library, functions)
            if problems:
                failed = True
                for p in problems:
                    print("FAIL %s (%s): %s" % (path, args.platform, p))
            else:
                print("ok   %s (%s): %s" % (path, args.platform, summary))
    except BadInput as e:
        print("error: %s" % e, file=sys.stderr)
        return 2
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
