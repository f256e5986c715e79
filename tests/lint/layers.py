#!/usr/bin/env python3
"""The layer check of docs/architecture.md: every #include of the product code must point to the
same layer or a lower one. Usage: layers.py SOURCE_DIR. Prints every wrong include as
FILE:LINE: <module> must not include <what> (<module> may use: ...) and exits 1 if there is any.

A file's module is given by its folder; an include's module by its path (quadsmc/<module>/...,
or one of the third-party headers named below). tests/, bench/ and fuzz/ are not checked.
"""
import os
import re
import sys

COMPONENTS = ["plant", "guidance", "disturbance", "controller", "monitor"]

# Module of a source file, by the first matching folder prefix.
FOLDERS = [
    ("common/dds/", "dds"),
    ("idl/", "msg"),
    ("common/", "common"),
    ("record/", "record"),
    ("tools/record/", "recorder"),
    ("config/", "config"),
    ("plugin/", "plugin"),
    ("sim/", "sim"),
    ("runtime/", "runtime"),
    ("tools/security/", "security"),
    ("tools/health/", "health"),
    ("tools/launch/", "launch"),
    ("tools/batch/", "batch"),
    ("cli/", "cli"),
] + [(c + "/node/", "node") for c in COMPONENTS] + [(c + "/", c) for c in COMPONENTS]

# Module of an included header, by the first matching pattern.
HEADERS = [
    (r"quadsmc/(types|config|liveness)\.hpp$", "common"),
    (r"quadsmc/msg\.h$", "idl"),
    (r"quadsmc/plugin/plugin\.hpp$", "common"),  # the plugin C ABI: C types only, anyone may use it
    (r"quadsmc/plugin/", "plugin"),
    (r"quadsmc/(%s)/" % "|".join(COMPONENTS + ["dds", "msg", "config", "sim", "runtime", "health",
                                               "launch", "security", "record", "recorder", "batch"]), None),
    (r"^dds/", "cyclone"),
    (r"^yaml-cpp/", "yaml-cpp"),
    (r"^CLI/", "CLI11"),
    (r"^nlohmann/", "nlohmann-json"),
    (r"^zstd\.h$", "zstd"),
]

# What each module may include besides itself (docs/architecture.md, "Layers").
BASE = {"common"}
ALLOWED = {
    "common": set(),
    "record": {"zstd"},
    "plant": BASE,
    "guidance": BASE,
    "disturbance": BASE,
    "controller": BASE,
    "monitor": BASE,
    "dds": BASE | {"cyclone"},
    "msg": BASE | {"dds", "idl"},
    "plugin": BASE | {"controller"},
    "config": BASE | set(COMPONENTS) | {"yaml-cpp", "plugin"},
    "sim": BASE | set(COMPONENTS) | {"config", "nlohmann-json"},
    "runtime": BASE | set(COMPONENTS) | {"config", "dds", "msg", "record", "CLI11"},
    "node": BASE | set(COMPONENTS) | {"config", "sim", "dds", "msg", "runtime"},
    "security": BASE | {"dds", "msg"},
    "health": BASE | {"config", "dds", "msg", "nlohmann-json"},
    "recorder": BASE | set(COMPONENTS) | {"config", "sim", "dds", "msg", "record", "health"},
    "launch": BASE | set(COMPONENTS) | {"config", "sim", "dds", "msg", "runtime", "record", "recorder"},
    "batch": BASE | set(COMPONENTS) | {"config", "sim", "nlohmann-json"},
    "cli": BASE | set(COMPONENTS) | {"config", "sim", "dds", "msg", "runtime", "security", "health",
                                     "launch", "record", "recorder", "batch", "CLI11"},
}
# Third-party headers that no public header (include/) may include: they would reach every user.
SOURCE_ONLY = {"CLI11", "nlohmann-json", "yaml-cpp", "cyclone", "zstd"}

INCLUDE = re.compile(r'^\s*#\s*include\s*[<"]([^>"]+)[>"]')


def module_of_file(rel):
    for prefix, module in FOLDERS:
        if rel.startswith(prefix):
            return module
    return None


def module_of_header(path):
    for pattern, module in HEADERS:
        m = re.search(pattern, path)
        if m:
            return module if module is not None else m.group(1)
    return None  # the standard library, Eigen, POSIX, a local private header


def main():
    root = sys.argv[1] if len(sys.argv) > 1 else "."
    problems = []
    checked = 0
    for top, _, files in os.walk(root):
        rel_top = os.path.relpath(top, root)
        if rel_top.split(os.sep)[0] in ("build", "tests", "bench", "fuzz", ".git") or \
                rel_top.startswith("build"):
            continue
        for name in sorted(files):
            if not name.endswith((".hpp", ".cpp", ".h")):
                continue
            rel = os.path.normpath(os.path.join(rel_top, name)).replace(os.sep, "/")
            module = module_of_file(rel)
            if module is None:
                continue
            checked += 1
            is_public_header = "/include/" in rel
            with open(os.path.join(root, rel), encoding="utf-8") as f:
                for number, line in enumerate(f, 1):
                    m = INCLUDE.match(line)
                    if not m:
                        continue
                    target = module_of_header(m.group(1))
                    if target is None or target == module:
                        continue
                    if target not in ALLOWED[module]:
                        problems.append("%s:%d: %s must not include %s (%s may use: %s)" % (
                            rel, number, module, m.group(1), module,
                            ", ".join(sorted(ALLOWED[module])) or "std and Eigen only"))
                    elif is_public_header and target in SOURCE_ONLY:
                        problems.append("%s:%d: a public header must not include %s (%s): "
                                        "include it in the .cpp" % (rel, number, m.group(1),
                                                                    target))
    for p in problems:
        print(p)
    print("layers: %d files checked, %d wrong include(s)" % (checked, len(problems)))
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
