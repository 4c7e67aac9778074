#!/usr/bin/env python3
"""Checks that the libraries depend on each other one way, as they declare.

Usage: check_dependencies.py SOURCE_DIR LIBRARY_LIST

LIBRARY_LIST is written by CMake (kinema_write_library_list): one line per library,
"<name> <folder> <dep>,<dep>,...". A file belongs to the library whose folder is the longest
prefix of its path. Each #include "folder/file.h" of a library's files must name a header of the
library itself or of a library it depends on (directly or through its dependencies); no library
may include anything of nodes/, tests/, bench/ or examples/; and the declared graph has no cycle.
Prints every violation and exits 1 when there is one.
"""
import os
import re
import sys

INCLUDE = re.compile(r'^\s*#\s*include\s+"([^"]+)"', re.M)
NOT_LIBRARIES = ("nodes/", "tests/", "bench/", "examples/")


def main():
    source_dir, library_list = sys.argv[1], sys.argv[2]
    libraries = {}
    for line in open(library_list):
        fields = line.split()
        if not fields:
            continue
        name, folder = fields[0], fields[1]
        deps = fields[2].split(",") if len(fields) > 2 else []
        libraries[name] = (folder.rstrip("/") + "/", deps)
    folders = sorted(((folder, name) for name, (folder, _) in libraries.items()),
                     key=lambda item: -len(item[0]))

    def owner(path):
        for folder, name in folders:
            if path.startswith(folder):
                return name
        return None

    problems = []
    closure = {}

    def reachable(name, stack=()):
        if name in closure:
            return closure[name]
        if name in stack:
            problems.append("dependency cycle: " + " -> ".join(stack + (name,)))
            return set()
        result = {name}
        for dep in libraries[name][1]:
            if dep not in libraries:
                problems.append(f"library {name} depends on kinema::{dep}, which is no library")
                continue
            result |= reachable(dep, stack + (name,))
        closure[name] = result
        return result

    for name in libraries:
        reachable(name)

    checked = 0
    for folder, name in folders:
        for directory, _, files in os.walk(os.path.join(source_dir, folder)):
            for file in sorted(files):
                if not file.endswith((".h", ".cc")):
                    continue
                path = os.path.relpath(os.path.join(directory, file), source_dir)
                if owner(path) != name:
                    continue  # a sub-folder that is a library of its own
                checked += 1
                text = open(os.path.join(source_dir, path), encoding="utf-8").read()
                for header in INCLUDE.findall(text):
                    if header.startswith(NOT_LIBRARIES):
                        problems.append(f"{path} includes {header}: libraries never include "
                                        "programs, tests, benchmarks or examples")
                        continue
                    target = owner(header)
                    if target is None:
                        continue  # a third-party header in quotes
                    if target not in closure[name]:
                        deps = ", ".join(libraries[name][1]) or "nothing"
                        problems.append(f"{path} includes {header} (kinema::{target}), but "
                                        f"kinema::{name} depends on {deps}")
    for problem in problems:
        print(problem)
    print(f"{checked} files of {len(libraries)} libraries checked, {len(problems)} problems")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
