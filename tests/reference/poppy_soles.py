"""The Poppy Humanoid's soles, from its feet's collision meshes.

Each foot's collision mesh (tests/fixtures/poppy-meshes/, CC BY-SA 4.0, the Poppy project's
hardware/URDF/meshes/) is in the foot link's frame, metres. Its lowest face is the sole: the
vertices within 0.5 mm of the mesh's lowest plane along the foot's y (y = -0.035 m; the shin
hangs along -y, so -y is down at home). The sole is the convex hull of those vertices, its
corners counter-clockwise seen from below the foot. Prints the robot file's [[foot]] tables;
--check compares them, to 1e-6 m, with motions/robots/poppy-humanoid.toml.

Usage: python3 tests/reference/poppy_soles.py [--check]
"""

import pathlib
import struct
import sys
import tomllib

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[2]
MESHES = ROOT / "tests/fixtures/poppy-meshes"
FEET = [("l_foot", "l_foot_respondable.stl"), ("r_foot", "r_foot_respondable.stl")]


def vertices(path):
    data = path.read_bytes()
    (count,) = struct.unpack_from("<I", data, 80)
    assert len(data) == 84 + 50 * count, f"{path}: not a binary STL"
    out = []
    for i in range(count):
        values = struct.unpack_from("<12f", data, 84 + 50 * i)
        out.extend([values[3:6], values[6:9], values[9:12]])
    return np.array(out, dtype=np.float64)


def hull(points):
    """Andrew's monotone chain on (x, z), counter-clockwise."""
    pts = sorted(set(map(tuple, points)))

    def cross(o, a, b):
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower, upper = [], []
    for p in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 0:
            lower.pop()
        lower.append(p)
    for p in reversed(pts):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 0:
            upper.pop()
        upper.append(p)
    return lower[:-1] + upper[:-1]


def sole(path):
    v = vertices(path)
    low = v[:, 1].min()
    bottom = v[v[:, 1] < low + 0.0005]
    corners = hull(np.round(bottom[:, [0, 2]], 6))
    return [[x, round(float(low), 6), z] for x, z in corners]


def main():
    soles = {link: sole(MESHES / mesh) for link, mesh in FEET}
    if "--check" in sys.argv:
        robot = tomllib.loads((ROOT / "motions/robots/poppy-humanoid.toml").read_text())
        feet = {f["link"]: f["sole"] for f in robot.get("foot", [])}
        for link, corners in soles.items():
            got = np.array(feet.get(link, []), dtype=np.float64)
            want = np.array(corners)
            if got.shape != want.shape or np.abs(got - want).max() > 1e-6:
                sys.exit(f"{link}: the robot file's sole is not the mesh's\n  file: {got.tolist()}\n  mesh: {want.tolist()}")
        print(f"the soles of {', '.join(soles)} are the meshes' lowest faces")
        return
    for link, corners in soles.items():
        print("[[foot]]")
        print(f'link = "{link}"')
        print("sole = [")
        for c in corners:
            print(f"    [{c[0]:.6f}, {c[1]:.6f}, {c[2]:.6f}],")
        print("]\n")


if __name__ == "__main__":
    main()
