#!/usr/bin/env python3
"""The domain folders' include layering (docs/ARCHITECTURE.md, "Layers").

Reads every `#include "poresift/<folder>/..."` in include/poresift/<folder>/ and src/<folder>/
and fails, naming the files, when
  - two folders include each other, directly or through others (a cycle), or
  - a folder includes one that is not below it in LAYERS, or
  - a folder under include/poresift/ or src/ is missing from LAYERS (place a new one first).
Usage: check_include_layers.py [SOURCE_DIR]  (default: the repository holding this script).
Standard library only.
"""
import pathlib
import re
import sys

# Lowest first: a folder may include its own headers and those of folders listed before it.
LAYERS = [
    "run",          # the shape every run shares: progress, stop token, outcome (includes nothing)
    "simd",         # the vector-instruction dispatch of the engines' kernels (includes nothing)
    "geometry",     # Vec3, triads, throats' closed forms
    "contact",      # contact laws as pure functions; thresholds under a pair force
    "bed",          # the data model: Bed, Box, size distributions, cell list, contacts, statistics
    "dem",          # the DEM engine
    "percolation",  # the fines engine
    "packing",      # bed generators and protocols (lattice, LS growth, settling, compression, FIRE)
    "throats",      # tessellation and constrictions
    "study",        # the paper's studies, plan and report
    "io",           # readers and writers
    "reproduce",    # the paper's plan run case by case: drives the runs and io together
    "mpi",          # run::Collective on MPI for the front ends (the only folder that includes <mpi.h>)
]

INCLUDE = re.compile(r'^\s*#\s*include\s*"poresift/([A-Za-z0-9_]+)/[^"]+"', re.MULTILINE)
SUFFIXES = {".hpp", ".h", ".cpp", ".cc", ".ipp", ".inl"}


def folder_files(root):
    """(folder, path) of every source file in include/poresift/<folder>/ and src/<folder>/."""
    for base in (root / "include" / "poresift", root / "src"):
        if not base.is_dir():
            continue
        for d in sorted(p for p in base.iterdir() if p.is_dir()):
            for f in sorted(d.rglob("*")):
                if f.is_file() and f.suffix in SUFFIXES:
                    yield d.name, f


def edges_of(root):
    """{(from, to): [files of `from` that include a header of `to`]} for from != to, and the folders."""
    edges, folders = {}, set()
    for folder, path in folder_files(root):
        folders.add(folder)
        for target in INCLUDE.findall(path.read_text(encoding="utf-8", errors="replace")):
            if target != folder:
                files = edges.setdefault((folder, target), [])
                if str(path.relative_to(root)) not in files:
                    files.append(str(path.relative_to(root)))
    return edges, folders


def cycles(edges):
    """The strongly connected components with more than one folder (Tarjan)."""
    graph = {}
    for a, b in edges:
        graph.setdefault(a, set()).add(b)
        graph.setdefault(b, set())
    index, low, stack, on_stack, out = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                out.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def check(root):
    edges, folders = edges_of(root)
    errors = []
    for folder in sorted(folders - set(LAYERS)):
        errors.append(f"folder '{folder}' is not in LAYERS: add it at its place in "
                      f"tests/layout/check_include_layers.py and docs/ARCHITECTURE.md")
    for component in cycles(edges):
        lines = [f"include cycle between folders {' <-> '.join(component)}:"]
        for (a, b), files in sorted(edges.items()):
            if a in component and b in component:
                lines.append(f"  {a} -> {b}: {', '.join(files)}")
        errors.append("\n".join(lines))
    rank = {name: i for i, name in enumerate(LAYERS)}
    for (a, b), files in sorted(edges.items()):
        if a in rank and b in rank and rank[b] > rank[a]:
            errors.append(f"{a} includes {b}, which is above it in LAYERS ({' < '.join(LAYERS)}): "
                          f"{', '.join(files)}")
    return errors, edges


def main(argv):
    root = pathlib.Path(argv[1]).resolve() if len(argv) > 1 else pathlib.Path(__file__).resolve().parents[2]
    if not (root / "include" / "poresift").is_dir():
        print(f"check_include_layers: {root} has no include/poresift/", file=sys.stderr)
        return 2
    errors, edges = check(root)
    if errors:
        print("\n".join(errors), file=sys.stderr)
        return 1
    print(f"include layering ok: {len(edges)} folder dependencies, all downward in {' < '.join(LAYERS)}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
