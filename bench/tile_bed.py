#!/usr/bin/env python3
"""A settled bed tiled periodically in x and y: the LIGGGHTS bed tests/data/liggghts/bed.dump
(1800 spheres, 10D x 10D, periodic in x and y; it was settled periodic, so tiles join without
seams) repeated NX x NY times, written in poresift's bed format. For the scale benchmark
(run_scale_percolate.sh): 10 x 11 tiles = 198,000 spheres. Standard library only.
Usage: tile_bed.py DUMP NX NY OUT.csv"""
import sys


def read_dump(path):
    with open(path) as f:
        lines = f.read().splitlines()
    bounds = lines.index(next(l for l in lines if l.startswith("ITEM: BOX BOUNDS")))
    box = [tuple(float(v) for v in lines[bounds + 1 + a].split()[:2]) for a in range(3)]
    atoms = lines.index(next(l for l in lines if l.startswith("ITEM: ATOMS")))
    cols = lines[atoms].split()[2:]
    x, y, z, r = (cols.index(c) for c in ("x", "y", "z", "radius"))
    spheres = []
    for line in lines[atoms + 1:]:
        v = line.split()
        if v:
            spheres.append((float(v[x]), float(v[y]), float(v[z]), float(v[r])))
    return box, spheres


def main():
    dump, nx, ny, out = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), sys.argv[4]
    (x0, x1), (y0, y1), (z0, z1) = (box := read_dump(dump))[0]
    spheres = box[1]
    lx, ly = x1 - x0, y1 - y0
    with open(out, "w") as f:
        f.write(f"# poresift bed v1\n# box_lo: {x0!r} {y0!r} {z0!r}\n# box_hi: {x0 + nx * lx!r} {y0 + ny * ly!r} {z1!r}\n")
        f.write("# periodic: xy\n# reference_diameter: 0.005\n")
        f.write(f"# {dump} tiled {nx} x {ny} (bench/tile_bed.py)\nid,type,x,y,z,r\n")
        k = 0
        for i in range(nx):
            for j in range(ny):
                for (x, y, z, r) in spheres:
                    k += 1
                    f.write(f"{k},1,{x + i * lx!r},{y + j * ly!r},{z!r},{r!r}\n")
    print(f"{out}: {k} spheres", file=sys.stderr)


if __name__ == "__main__":
    main()
