#!/usr/bin/python3
"""Write configs/examples/bed.xyz: free grains above a rough floor of fixed grains.

    /usr/bin/python3 scripts/make_bed.py [OUT.xyz]

The box is 8 d x 16 d x 8 d (d = 3 mm, the paper's grain), periodic in x and z,
not in y. The floor: an 8 x 8 square layer of spacing d at y = 0.5 d,
jittered by up to 0.15 d in y and 0.05 d in x and z so that it is rough (the
gaps stay far narrower than a grain). Above it 200 free grains at rest on a
loose lattice (5 x 5 per layer, spacing 1.6 d; 8 layers from y = 2.5 d,
spacing 1.5 d), jittered by 0.1 d in x and z.

The file follows shearcell's own XYZ export (include/shearcell/io/xyz.hpp), so
ASE and OVITO read it: chemical symbols per role (floor Si, free grains C),
the role in its own column (shearcell's import takes the roles from it), and
the grains' radius. Standard library only; the seed makes the file reproducible.
"""
import random
import sys

D = 0.003          # m, grain diameter (configs/examples/bed.toml uses the same)
NX = NZ = 8        # floor grains per side; the box is NX d by NZ d in x and z
HEIGHT = 16 * D    # m, box height (y is not periodic; nothing reaches the top)
SEED = 2020


def main(argv):
    out = argv[1] if len(argv) > 1 else "configs/examples/bed.xyz"
    rng = random.Random(SEED)
    lx, lz = NX * D, NZ * D
    rows = []
    for i in range(NX):
        for k in range(NZ):
            x = (i + 0.5 + rng.uniform(-0.05, 0.05)) * D
            y = (0.5 + rng.uniform(-0.15, 0.15)) * D
            z = (k + 0.5 + rng.uniform(-0.05, 0.05)) * D
            rows.append(("Si", "fixed", x, y, z))
    per_side, spacing = 5, lx / 5  # 1.6 d
    for layer in range(8):
        y = (2.5 + 1.5 * layer) * D
        for i in range(per_side):
            for k in range(per_side):
                x = (i + 0.5) * spacing + rng.uniform(-0.1, 0.1) * D
                z = (k + 0.5) * spacing + rng.uniform(-0.1, 0.1) * D
                rows.append(("C", "free", x % lx, y, z % lz))
    with open(out, "w", encoding="ascii") as f:
        f.write(f"{len(rows)}\n")
        f.write(f'Lattice="{lx:.6g} 0 0 0 {HEIGHT:.6g} 0 0 0 {lz:.6g}" pbc="T F T" '
                'shearcell_species="C:free Si:fixed O:driven" Properties=species:S:1:pos:R:3:role:S:1:radius:R:1\n')
        for s, role, x, y, z in rows:
            f.write(f"{s} {x:.9f} {y:.9f} {z:.9f} {role} {D / 2:g}\n")
    print(f"{out}: {NX * NZ} floor grains (Si, fixed), {len(rows) - NX * NZ} free grains (C)")


if __name__ == "__main__":
    main(sys.argv)
