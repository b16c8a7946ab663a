#!/usr/bin/env python3
"""Forward kinematics of the bundled Poppy Humanoid from yourdfpy, a URDF implementation
independent of adverb's (engine/motion/src/robot/urdf.rs): every link's position in the pelvis
frame at a few poses, for adverb's to be checked against (to 1e-6 m).

Writes two files under tests/fixtures/robots/:
- poppy-poses.csv: the poses, an adverb motion (one frame a pose, each joint in degrees): zero,
  then poses that put every joint at a different place within its limits;
- poppy-fk.csv: pose (the frame), link, x, y, z in metres.

    python3 tests/reference/urdf_fk.py           # (re)write both
    python3 tests/reference/urdf_fk.py --check   # fail if the committed files differ (1e-9 m)
"""

import sys
from pathlib import Path

import numpy as np
from tables import close
import yourdfpy

ROOT = Path(__file__).resolve().parents[2]
URDF = ROOT / "motions" / "robots" / "poppy-humanoid.urdf"
OUT = ROOT / "tests" / "fixtures" / "robots"
POSES = OUT / "poppy-poses.csv"
TABLE = OUT / "poppy-fk.csv"
POSE_COUNT = 5


def poses(robot):
    """Pose 0 is zero; pose k puts joint j at a fraction of its range that differs from joint to
    joint and pose to pose, rounded to a thousandth of a degree (what the motion file holds)."""
    joints = [j for j in robot.robot.joints if j.type == "revolute"]
    out = []
    for k in range(POSE_COUNT):
        pose = {}
        for i, j in enumerate(joints):
            if k == 0:
                deg = 0.0
            else:
                frac = ((7 * i + 3 * k) % 11) / 10.0
                lo, hi = np.degrees(j.limit.lower), np.degrees(j.limit.upper)
                deg = round(lo + (hi - lo) * frac, 3)
            pose[j.name] = deg
        out.append(pose)
    return out


def motion_csv(poses):
    names = list(poses[0])
    lines = [
        "# The poses of tests/reference/urdf_fk.py: the Poppy Humanoid's revolute joints in degrees,",
        "# one pose a frame (pose 0 is zero). Written by that script; do not edit.",
        "# rate_hz: 1",
        ",".join(names),
    ]
    lines += [",".join(f"{p[n]:.3f}" for n in names) for p in poses]
    return "\n".join(lines) + "\n"


def table(robot, poses):
    rows = ["pose,link,x,y,z"]
    root = robot.base_link
    for k, pose in enumerate(poses):
        robot.update_cfg({n: np.radians(v) for n, v in pose.items()})
        for link in robot.robot.links:
            t = robot.get_transform(frame_to=link.name, frame_from=root)
            x, y, z = t[:3, 3]
            rows.append(f"{k},{link.name},{x:.12f},{y:.12f},{z:.12f}")
    return "\n".join(rows) + "\n"


def main():
    robot = yourdfpy.URDF.load(
        str(URDF),
        build_scene_graph=True,
        load_meshes=False,
        build_collision_scene_graph=False,
        load_collision_meshes=False,
    )
    p = poses(robot)
    motion, fk = motion_csv(p), table(robot, p)
    if "--check" in sys.argv:
        ok = POSES.read_text() == motion and close(TABLE.read_text(), fk)
        print(f"{'ok' if ok else 'DIFFERS'}: {POSES.relative_to(ROOT)}, {TABLE.relative_to(ROOT)}")
        sys.exit(0 if ok else 1)
    OUT.mkdir(parents=True, exist_ok=True)
    POSES.write_text(motion)
    TABLE.write_text(fk)
    print(f"wrote {POSES.relative_to(ROOT)} and {TABLE.relative_to(ROOT)}: {len(p)} poses")


if __name__ == "__main__":
    main()
