#!/usr/bin/env python3
"""Balance of the bundled Poppy Humanoid's motions from pinocchio, independently of adverb's
(engine/balance, engine/motion/src/robot/balance.rs): the robot's masses, inertias and forward
kinematics are pinocchio's, read from the same URDF; the centre of mass is pinocchio's
centerOfMass; the support polygon is a convex hull written here; the timing, the ground and the
zero-moment point follow docs/balance.md, written again here in NumPy.

For every frame of every bundled Poppy verb and posture (motions/robots/poppy-humanoid/), played
as adverb plays it (each frame lasts 1 / rate_hz, or its duration_s, stretched where its largest
joint change from the frame before, from home for the first, is faster than the slowest joint's
URDF velocity), writes tests/fixtures/robots/poppy-balance.csv:
motion, frame, time_s, com_x/y/z (pelvis frame), com_ground_x/y, zmp_x/y, com_margin_m,
zmp_margin_m.

The robot facts it needs beside the URDF and the meshes' soles are written here, from the
Poppy project's own configuration: the home pose (arms hanging: shoulder_y 85 / -85, shoulder_x
85), the shoulders' ends narrowed to 89.9 degrees, the robot facing -y.

    python3 tests/reference/balance_pin.py           # (re)write the table
    python3 tests/reference/balance_pin.py --check   # fail if the committed table differs (1e-9)
"""

import sys
from pathlib import Path

import numpy as np
from tables import close
import poppy_soles as soles_module
import pinocchio as pin

ROOT = Path(__file__).resolve().parents[2]
URDF = ROOT / "motions" / "robots" / "poppy-humanoid.urdf"
MOTIONS = ROOT / "motions" / "robots" / "poppy-humanoid"
TABLE = ROOT / "tests" / "fixtures" / "robots" / "poppy-balance.csv"
GRAVITY = 9.81
ON_GROUND_M = 1e-3
HOME = {"l_shoulder_y": 85.0, "l_shoulder_x": 85.0, "r_shoulder_y": -85.0, "r_shoulder_x": 85.0}
# The robot file narrows one end of each shoulder to what its servo reaches.
NARROWED = {"l_shoulder_y": (None, 89.9), "l_shoulder_x": (-89.9, None),
            "r_shoulder_y": (None, 89.9), "r_shoulder_x": (None, 89.9)}
FORWARD = np.array([0.0, -1.0, 0.0])
FEET = ["l_foot", "r_foot"]

SOLES = {link: np.array(soles_module.sole(soles_module.MESHES / mesh)) for link, mesh in soles_module.FEET}


def read_motion(path):
    rate, names, rows = None, None, []
    for line in path.read_text().splitlines():
        if line.startswith("#"):
            if line.startswith("# rate_hz:"):
                rate = float(line.split(":")[1])
            continue
        if not line.strip():
            continue
        cells = line.split(",")
        if names is None:
            names = cells
        else:
            rows.append([float(c) for c in cells])
    return names, np.array(rows), rate or 20.0


def played(model, names, rows, rate):
    """Each frame's joint values (radians, pinocchio's q) and the time it is reached."""
    joints = [model.names[i] for i in range(1, model.njoints)]
    lo = np.degrees(model.lowerPositionLimit)
    hi = np.degrees(model.upperPositionLimit)
    for n, (a, b) in NARROWED.items():
        i = model.joints[model.getJointId(n)].idx_q
        lo[i] = a if a is not None else lo[i]
        hi[i] = b if b is not None else hi[i]
    home = np.zeros(model.nq)
    for n, v in HOME.items():
        home[model.joints[model.getJointId(n)].idx_q] = v
    velocity = np.degrees(min(model.velocityLimit))
    durations = [1.0 / rate] * len(rows)
    if "duration_s" in names:
        durations = list(rows[:, names.index("duration_s")])
    frames = []
    for r in rows:
        q = home.copy()
        for n, v in zip(names, r):
            if n in joints:
                q[model.joints[model.getJointId(n)].idx_q] = v
        frames.append(np.clip(q, lo, hi))
    times, t, before = [], 0.0, np.clip(home, lo, hi)
    for q, d in zip(frames, durations):
        t += max(d, np.abs(q - before).max() / velocity)
        times.append(t)
        before = q
    return np.radians(np.clip(home, lo, hi)), [np.radians(f) for f in frames], times


def hull(points):
    """The convex hull, counter-clockwise: poppy_soles.py's."""
    return np.array(soles_module.hull(np.round(points, 12)))


def margin(poly, p):
    """Signed distance from p to the convex polygon's boundary, positive inside."""
    n = len(poly)
    inside, line, seg = True, np.inf, np.inf
    for i in range(n):
        a, b = poly[i], poly[(i + 1) % n]
        e = b - a
        normal = np.array([e[1], -e[0]]) / np.linalg.norm(e)
        out = (p - a) @ normal
        inside &= out <= 0
        line = min(line, -out)
        t = np.clip((p - a) @ e / (e @ e), 0, 1)
        seg = min(seg, np.linalg.norm(p - a - t * e))
    return line if inside else -seg


class Robot:
    def __init__(self):
        self.model = pin.buildModelFromUrdf(str(URDF))
        self.data = self.model.createData()
        self.mass = sum(i.mass for i in self.model.inertias)
        # centerOfMass of a fixed-base model leaves out the root link (the pelvis, on the
        # universe joint); with a free-flyer root it is a body like the others.
        self.free = pin.buildModelFromUrdf(str(URDF), pin.JointModelFreeFlyer())
        self.free_data = self.free.createData()
        assert [self.free.names[i] for i in range(2, self.free.njoints)] == \
            [self.model.names[i] for i in range(1, self.model.njoints)]

    def frames(self, q):
        pin.forwardKinematics(self.model, self.data, q)
        pin.updateFramePlacements(self.model, self.data)
        at_rest = np.concatenate([[0, 0, 0, 0, 0, 0, 1], q])
        com = pin.centerOfMass(self.free, self.free_data, at_rest).copy()
        bodies = []
        for j in range(1, self.model.njoints):
            M = self.data.oMi[j]
            Y = self.model.inertias[j]
            bodies.append((Y.mass, M.act(Y.lever), M.rotation, M.rotation @ Y.inertia @ M.rotation.T))
        # The root link (the pelvis) sits on the fixed-base model's universe joint.
        Y = self.model.inertias[0]
        if Y.mass > 0:
            bodies.append((Y.mass, Y.lever, np.eye(3), Y.inertia))
        feet = {f: self.data.oMf[self.model.getFrameId(f)] for f in FEET}
        return com, bodies, feet


def ground(robot, home_q):
    """The ground frame (rotation columns x forward, y left, z up; origin) at home, and the
    home feet."""
    _, _, feet = robot.frames(home_q)
    stance = min(FEET, key=lambda f: feet[f].translation[2])
    corners = np.array([feet[stance].act(c) for c in SOLES[stance]])
    c0 = corners.mean(axis=0)
    normal = np.zeros(3)
    for i in range(len(corners)):
        for j in range(i + 1, len(corners)):
            t = np.cross(corners[i] - c0, corners[j] - c0)
            normal += -t if t @ normal < 0 else t
    up = normal / np.linalg.norm(normal)
    com, _, _ = robot.frames(home_q)
    if (com - corners[0]) @ up < 0:
        up = -up
    x = FORWARD - (FORWARD @ up) * up
    x /= np.linalg.norm(x)
    R = np.column_stack([x, np.cross(up, x), up])
    return R, up * (corners[0] @ up), feet


def on_ground(robot, q, R, origin, home_feet):
    com, bodies, feet = robot.frames(q)
    stance = min(FEET, key=lambda f: feet[f].translation[2])
    planted = home_feet[stance] * feet[stance].inverse()
    to_ground = lambda p: R.T @ (planted.act(p) - origin)
    turn = R.T @ planted.rotation
    bodies = [(m, to_ground(x), turn @ r, turn @ I @ turn.T) for m, x, r, I in bodies]
    support = []
    for f in FEET:
        corners = np.array([to_ground(feet[f].act(c)) for c in SOLES[f]])
        if f == stance or np.abs(corners[:, 2]).max() <= ON_GROUND_M:
            support.extend(corners[:, :2])
    return com, to_ground(com), bodies, hull(np.array(support))


def rotation_log(R):
    return pin.log3(R)


def zmp(a, b, c, ta, tb, tc, mass):
    h1, h2 = max(tb - ta, 1e-6), max(tc - tb, 1e-6)
    mid = (h1 + h2) / 2
    com = b[1]
    force, moment = np.zeros(3), np.zeros(3)
    for (m, xa, ra, _), (_, xb, rb, I), (_, xc, rc, _) in zip(a[2], b[2], c[2]):
        acc = ((xc - xb) / h2 - (xb - xa) / h1) / mid
        force += m * (acc - np.array([0, 0, -GRAVITY]))
        moment += m * np.cross(xb - com, acc)
        w1 = rotation_log(rb @ ra.T) / h1
        w2 = rotation_log(rc @ rb.T) / h2
        w = (w1 + w2) / 2
        moment += I @ ((w2 - w1) / mid) + np.cross(w, I @ w)
    return np.array([com[0] - (moment[1] + com[2] * force[0]) / force[2],
                     com[1] + (moment[0] - com[2] * force[1]) / force[2]])


def table(robot):
    rows = ["motion,frame,time_s,com_x,com_y,com_z,com_ground_x,com_ground_y,zmp_x,zmp_y,com_margin_m,zmp_margin_m"]
    files = sorted(MOTIONS.glob("*.csv")) + sorted((MOTIONS / "postures").glob("*.csv"))
    for path in files:
        name = path.relative_to(MOTIONS).with_suffix("").as_posix()
        names, data, rate = read_motion(path)
        home_q, frames, times = played(robot.model, names, data, rate)
        R, origin, home_feet = ground(robot, home_q)
        states = [on_ground(robot, q, R, origin, home_feet) for q in frames]
        start = on_ground(robot, home_q, R, origin, home_feet)
        for k, (com, g, _, poly) in enumerate(states):
            before, tb = (start, 0.0) if k == 0 else (states[k - 1], times[k - 1])
            if k + 1 < len(states):
                after, ta = states[k + 1], times[k + 1]
            else:
                after, ta = states[k], times[k] + max(times[k] - tb, 1e-3)
            z = zmp(before, states[k], after, tb, times[k], ta, robot.mass)
            rows.append(",".join([name, str(k)] + [f"{v:.12f}" for v in
                        [times[k], *com, g[0], g[1], z[0], z[1], margin(poly, g[:2]), margin(poly, z)]]))
    return "\n".join(rows) + "\n"


def main():
    robot = Robot()
    text = table(robot)
    if "--check" in sys.argv:
        ok = close(TABLE.read_text(), text)
        print(f"{'ok' if ok else 'DIFFERS'}: {TABLE.relative_to(ROOT)}")
        sys.exit(0 if ok else 1)
    TABLE.write_text(text)
    print(f"wrote {TABLE.relative_to(ROOT)}: {len(text.splitlines()) - 1} frames, {robot.mass:.4f} kg")


if __name__ == "__main__":
    main()
