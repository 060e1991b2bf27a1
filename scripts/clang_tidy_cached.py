#!/usr/bin/env python3
"""clang-tidy over sources, skipping those whose exact input passed before.

usage: clang_tidy_cached.py BUILD_DIR SOURCE...

A source passes when clang-tidy (-p BUILD_DIR --quiet) exits 0 on it. A pass is remembered
under a key: the hash of the source's preprocessed translation unit (its compile command from
BUILD_DIR/compile_commands.json with -E, so every header it includes counts), its path in the
project, the compile flags, .clang-tidy and clang-tidy's version. The checkout's folder and the
shared test data's (DEVO_SHARED_DATA, compiled into tests/support/build_paths.cpp) are replaced by placeholders
first, so a clean clone elsewhere (CI) finds the passes of this machine. Only passes are kept: a source with findings is checked again every time. The cache
lives in $DEVO_TIDY_CACHE (default ~/.cache/devo/clang-tidy), like ccache's.
Runs nproc clang-tidy processes at once; prints their output; exits 1 when any source failed.
"""
import concurrent.futures
import hashlib
import json
import os
import shlex
import subprocess
import sys


def main():
    if len(sys.argv) < 3:
        print(__doc__, file=sys.stderr)
        return 2
    build = os.path.abspath(sys.argv[1])
    root = os.getcwd()
    sources = sys.argv[2:]
    with open(os.path.join(build, "compile_commands.json")) as f:
        commands = {os.path.realpath(e["file"]): e for e in json.load(f)}
    cache = os.environ.get("DEVO_TIDY_CACHE",
                           os.path.expanduser("~/.cache/devo/clang-tidy"))
    os.makedirs(cache, exist_ok=True)
    version = subprocess.run(["clang-tidy", "--version"], capture_output=True,
                             text=True, check=True).stdout
    with open(os.path.join(root, ".clang-tidy"), "rb") as f:
        config = f.read()

    def key_of(source):
        entry = commands.get(os.path.realpath(source))
        if entry is None:
            return None  # not in the database: clang-tidy will say so
        args = shlex.split(entry["command"]) if "command" in entry else list(entry["arguments"])
        pre, skip = [], False
        for a in args:
            if skip:
                skip = False
                continue
            if a == "-o":
                skip = True
                continue
            if a == "-c":
                continue
            pre.append(a)
        out = subprocess.run(pre + ["-E", "-o", "-"], cwd=entry["directory"],
                             capture_output=True, check=False)
        if out.returncode != 0:
            return None
        # Folders that differ from checkout to checkout: the checkout's own and the shared
        # test data's (build_paths.cpp gets its path compiled in; it lies outside the checkout).
        places = [(root, "@ROOT@")]
        for a in pre:
            if a.startswith("-DDEVO_SHARED_DATA="):
                places.insert(0, (a.split("=", 1)[1].strip('"'), "@SHARED@"))
        flags, text = " ".join(pre[1:]), out.stdout
        for place, name in places:
            if place:
                flags = flags.replace(place, name)
                text = text.replace(place.encode(), name.encode())
        h = hashlib.sha256()
        for part in (version.encode(), config, os.path.relpath(source, root).encode(),
                     flags.encode(), text):
            h.update(hashlib.sha256(part).digest())
        return h.hexdigest()

    def check(source):
        key = key_of(source)
        if key is not None and os.path.exists(os.path.join(cache, key)):
            return source, 0, "", True
        r = subprocess.run(["clang-tidy", "-p", build, "--quiet", source],
                           capture_output=True, text=True, check=False)
        if r.returncode == 0 and key is not None:
            with open(os.path.join(cache, key), "w") as f:
                f.write(source + "\n")
        return source, r.returncode, r.stdout + r.stderr, False

    failed, cached = 0, 0
    with concurrent.futures.ThreadPoolExecutor(max_workers=os.cpu_count() or 1) as pool:
        for source, rc, output, hit in pool.map(check, sources):
            cached += hit
            if output:
                print(output, end="")
            if rc != 0:
                failed += 1
                print(f"clang-tidy: {source}: exit {rc}")
    print(f"clang-tidy: {len(sources)} sources, {cached} unchanged since they passed, "
          f"{failed} with findings")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
