#!/usr/bin/env python3
"""Writes ur5e_barrett.urdf: a UR5e arm carrying a Barrett BH8-282 hand.

Standard URDF 1.0 elements only (box, cylinder, sphere; no capsule). Every number and
its source is in the header below. Run: python3 assets/robots/generate_ur5e_barrett.py
"""

import math
import os

# UR5e standard DH (Universal Robots, "Parameters for calculations of kinematics and
# dynamics"; same geometry as ur_description config/ur5e/default_kinematics.yaml):
# (a, d, alpha) per joint, no theta offsets.
UR5E_DH = [
    (0.0, 0.1625, math.pi / 2),
    (-0.425, 0.0, 0.0),
    (-0.3922, 0.0, 0.0),
    (0.0, 0.1333, math.pi / 2),
    (0.0, 0.0997, -math.pi / 2),
    (0.0, 0.0996, 0.0),
]
UR5E_MASS = [3.761, 8.058, 2.846, 1.37, 1.3, 0.365]
UR5E_EFFORT = [150, 150, 150, 28, 28, 28]
# Limits (deg): +-360 on every joint, the elbow +-180 (ROS joint_limits.yaml).
UR5E_LIMITS = [(-360, 360), (-360, 360), (-180, 180), (-360, 360), (-360, 360), (-360, 360)]
UR5E_VELOCITY = math.radians(180)
# Collision radius of each DH row's segments (grasp-rs choice, fitted by eye to the UR5e's
# published outline: shoulder/elbow housings ~ 0.12 m, wrists ~ 0.075 m).
UR5E_RADIUS = [0.060, 0.054, 0.040, 0.038, 0.038, 0.038]

# Barrett BH8-282 (BarrettHand manual kinematics table, modified DH; GraspIt!
# models/robots/Barrett/Barrett.xml).
AW = 0.025  # spread axis offset from the palm centre (x)
A1 = 0.050  # spread axis -> inner flexion axis
A2 = 0.070  # inner link
A3 = 0.050  # outer link
D3 = 0.0095  # fingertip pad offset
DW = 0.084  # palm height: mounting face -> finger plane
PHI3 = math.radians(42.0)  # fixed bend of the outer link at zero outer angle
SPREAD = (0.0, 180.0)
INNER = (0.0, 140.0)
OUTER = (0.0, 140.0 / 3.0)
TIP_RADIUS = D3
PALM = (0.090, 0.100, 0.070)  # palm box (x, y, z), from the mounting face up
FINGER_RADIUS = 0.009
HAND_MASS = 1.2  # kg (BH8-282 datasheet: 1.2 kg)

COLOURS = {
    "ur_blue": "0.45 0.60 0.75 1",
    "ur_grey": "0.80 0.80 0.82 1",
    "barrett": "0.25 0.25 0.28 1",
    "tip": "0.15 0.15 0.15 1",
}


def f(x):
    s = repr(float(x))
    return "0" if s in ("0", "-0") else s


def vec(v):
    return " ".join(f(x) for x in v)


def shape(kind, size, xyz, rpy, colour):
    if kind == "box":
        g = f'<box size="{vec(size)}"/>'
    elif kind == "cylinder":
        g = f'<cylinder radius="{f(size[0])}" length="{f(size[1])}"/>'
    else:
        g = f'<sphere radius="{f(size[0])}"/>'
    o = f'<origin xyz="{vec(xyz)}" rpy="{vec(rpy)}"/>'
    return (
        f"    <visual>\n      {o}\n      <geometry>{g}</geometry>\n"
        f'      <material name="{colour}"/>\n    </visual>\n'
        f"    <collision>\n      {o}\n      <geometry>{g}</geometry>\n    </collision>\n"
    )


def inertial(mass, xyz=(0, 0, 0)):
    i = 1e-3 * mass
    return (
        f'    <inertial>\n      <origin xyz="{vec(xyz)}" rpy="0 0 0"/>\n'
        f'      <mass value="{f(mass)}"/>\n'
        f'      <inertia ixx="{f(i)}" ixy="0" ixz="0" iyy="{f(i)}" iyz="0" izz="{f(i)}"/>\n'
        "    </inertial>\n"
    )


def link(name, body=""):
    if not body:
        return f'  <link name="{name}"/>\n'
    return f'  <link name="{name}">\n{body}  </link>\n'


def joint(name, kind, parent, child, xyz=(0, 0, 0), rpy=(0, 0, 0), axis=(0, 0, 1),
          limits=None, effort=10, velocity=2.0):
    s = f'  <joint name="{name}" type="{kind}">\n'
    s += f'    <origin xyz="{vec(xyz)}" rpy="{vec(rpy)}"/>\n'
    s += f'    <parent link="{parent}"/>\n    <child link="{child}"/>\n'
    if kind != "fixed":
        lo, hi = limits
        s += f'    <axis xyz="{vec(axis)}"/>\n'
        s += (
            f'    <limit lower="{repr(math.radians(lo))}" upper="{repr(math.radians(hi))}" '
            f'effort="{f(effort)}" velocity="{f(velocity)}"/>\n'
        )
    s += "  </joint>\n"
    return s


def along_x(length, radius, start, colour, y=0.0, z=0.0):
    """A cylinder from x = start to x = start + length (negative lengths go toward -x)."""
    return shape(
        "cylinder", (radius, abs(length)), (start + length / 2, y, z), (0, math.pi / 2, 0), colour
    )


def ur5e_body():
    out = link(
        "ur5e_base_link",
        shape("cylinder", (0.075, 0.09), (0, 0, 0.045), (0, 0, 0), "ur_blue") + inertial(4.0),
    )
    parent = "ur5e_base_link"
    origin = ((0, 0, 0), (0, 0, 0))
    for i, ((a, d, alpha), r) in enumerate(zip(UR5E_DH, UR5E_RADIUS), start=1):
        shapes = ""
        if d != 0.0:
            shapes += shape("cylinder", (r, abs(d)), (0, 0, d / 2), (0, 0, 0), "ur_blue")
        if a != 0.0:
            shapes += along_x(a, r, 0.0, "ur_grey", z=d)
        name = f"ur5e_link{i}"
        out += link(name, shapes + inertial(UR5E_MASS[i - 1], (a / 2, 0, d / 2)))
        out += joint(
            f"ur5e_joint{i}", "revolute", parent, name, origin[0], origin[1],
            limits=UR5E_LIMITS[i - 1], effort=UR5E_EFFORT[i - 1], velocity=UR5E_VELOCITY,
        )
        parent = name
        origin = ((a, 0, d), (alpha, 0, 0))
    # Row 6's Tz(d6) Tx(a6) Rx(alpha6): the DH frame {6}, the tool flange.
    out += link("ur5e_tool0")
    out += joint("ur5e_tool0_fixed", "fixed", parent, "ur5e_tool0", origin[0], origin[1])
    return out


# Per finger: (name, r, j) of the manual's table (F3: no spread joint).
FINGERS = [("f1", -1, 1), ("f2", 1, 1), ("f3", 0, -1)]


def finger(name, r, j):
    knuckle = f"bh_{name}_knuckle"
    if r != 0:
        # Row 1: Tx(r Aw) Rz(r theta_spread - j pi/2) Tz(Dw). A URDF revolute joint turns
        # about +axis by q, so the spread joints take the same value on F1 and F2 when
        # F1's axis is -z (theta = -q) and F2's +z.
        out = link(knuckle)
        out += joint(
            f"bh_{name}_spread", "revolute", "bh_palm", knuckle,
            (r * AW, 0, DW), (0, 0, -j * math.pi / 2), (0, 0, r), SPREAD, 2.0, 2.0,
        )
    else:
        out = link(knuckle)
        out += joint(f"bh_{name}_base", "fixed", "bh_palm", knuckle, (0, 0, DW),
                     (0, 0, -j * math.pi / 2))
    inner = f"bh_{name}_inner"
    outer = f"bh_{name}_outer"
    tip = f"bh_{name}_tip"
    # Row 2: Tx(A1) Rx(pi/2) Rz(theta_inner).
    out += link(inner, along_x(A2, FINGER_RADIUS, 0.0, "barrett") + inertial(0.1, (A2 / 2, 0, 0)))
    out += joint(f"bh_{name}_inner_joint", "revolute", knuckle, inner, (A1, 0, 0),
                 (math.pi / 2, 0, 0), limits=INNER, effort=2.0, velocity=2.0)
    # Row 3: Tx(A2) Rz(Phi3 + theta_outer); the cylinder stops one tip radius short of
    # the fingertip sphere centre.
    reach = A3 - TIP_RADIUS
    out += link(outer, along_x(reach - TIP_RADIUS, FINGER_RADIUS, 0.0, "barrett")
                + inertial(0.06, (reach / 2, 0, 0)))
    out += joint(f"bh_{name}_outer_joint", "revolute", inner, outer, (A2, 0, 0),
                 (0, 0, PHI3), limits=OUTER, effort=2.0, velocity=2.0)
    out += link(tip, shape("sphere", (TIP_RADIUS,), (0, 0, 0), (0, 0, 0), "tip"))
    out += joint(f"bh_{name}_tip_fixed", "fixed", outer, tip, (reach, 0, 0))
    return out


def hand_body():
    out = link(
        "bh_palm",
        shape("box", PALM, (0, 0, PALM[2] / 2), (0, 0, 0), "barrett")
        + inertial(HAND_MASS, (0, 0, PALM[2] / 2)),
    )
    for name, r, j in FINGERS:
        out += finger(name, r, j)
    return out


HEADER = """\
  UR5e arm + Barrett BH8-282 three-fingered hand (grasp-rs's second robot).

  UR5e, standard Denavit-Hartenberg model. Source: Universal Robots, "Parameters for
  calculations of kinematics and dynamics" (UR5e table; the same geometry is in
  ur_description config/ur5e/default_kinematics.yaml of Universal Robots' ROS 2
  description):
      joint  a (m)    d (m)   alpha  theta offset  mass (kg)
      1      0        0.1625  +pi/2  0             3.761
      2      -0.425   0       0      0             8.058
      3      -0.3922  0       0      0             2.846
      4      0        0.1333  +pi/2  0             1.37
      5      0        0.0997  -pi/2  0             1.3
      6      0        0.0996  0      0             0.365
  Limits (ur_description config/ur5e/joint_limits.yaml, after the UR5e manual): +-360 deg
  on every joint, the elbow (joint 3) +-180 deg, 180 deg/s, effort 150 N m (joints 1-3) and
  28 N m (4-6). DH -> URDF as in puma560.urdf: A_i = Rz(q_i) Tz(d_i) Tx(a_i) Rx(alpha_i);
  link ur5e_link<i> is moved by ur5e_joint<i> and carries {i-1}.Rz(q_i); the rest of row i
  is folded into the origin of joint i+1; the fixed ur5e_tool0 is the DH frame {6} (the
  tool flange, wrist_link of the description). Collision: per DH row a cylinder along z
  (length d_i) and one along x (length a_i), radii 0.060/0.054/0.040/0.038/0.038/0.038 m
  (grasp-rs choice; the real shoulder and elbow offsets, which cancel in the DH table, are
  not modelled), a base cylinder r 0.075 h 0.09. Inertias are placeholders (not used).

  Barrett BH8-282. Sources: BarrettHand BH8-series manual, kinematics table (modified DH,
  T = Tx(a_{i-1}) Rx(alpha_{i-1}) Rz(theta_i) Tz(d_i)); GraspIt! models/robots/Barrett/
  Barrett.xml (joint ranges, coupling); ROS bhand_description urdf/bh282.urdf.xacro (ranges
  0-2.44 rad inner, 0-0.84 rad outer). Per finger k with r = [-1, 1, 0], j = [1, 1, -1]:
      row 1  a = r Aw,  alpha = 0,     d = Dw,  theta = r q_spread - j pi/2   (F3: fixed)
      row 2  a = A1,    alpha = pi/2,  d = 0,   theta = q_inner (+ Phi2 = 0)
      row 3  a = A2,    alpha = 0,     d = 0,   theta = q_outer + Phi3
      tip    a = A3,    alpha = -pi/2, d = D3
      Aw 0.025, A1 0.050, A2 0.070, A3 0.050, D3 0.0095 m; Dw 0.084 m; Phi3 42 deg.
  Joints: spread bh_f1_spread / bh_f2_spread 0-180 deg (one motor: F2's spread mimics F1's
  in the robot description; F1's joint axis is -z so both take the same value), inner
  flexion 0-140 deg (ROS range; GraspIt! 0-144), outer flexion 0-46.7 deg coupled as
  q_outer = q_inner / 3 (GraspIt!'s reading of the one-motor finger before breakaway,
  theta3 = theta2/3 + 40 deg; here the fixed bend is the manual's Phi3 = 42 deg in the
  joint origin, so the coupling's offset is 0 and the outer joint's zero is the open
  finger; the ROS outer range 0-0.84 rad matches 2.44/3). The coupling is in
  ur5e_barrett.robot.toml, not in the URDF (no <mimic> element).
  "2 phalanges per finger": inner + outer link, one actuated DOF each after the coupling.
  The fingertip: a sphere of radius D3 = 0.0095 m centred A3 - D3 along the outer link (its
  front reaches the DH tip point's A3, its side the pad offset D3); tip link bh_f<k>_tip.
  Palm: a box 0.090 x 0.100 x 0.070 m from the mounting face (the BH8-282's round palm,
  ~0.09 m across, as a box that stays 0.014 m below the finger plane); finger links:
  cylinders of radius 0.009 m. The hand is mounted on ur5e_tool0 (fixed joint
  bh_mount, identity): palm z = tool z = the approach axis. Hand mass 1.2 kg
  (datasheet), split as placeholders.
"""


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    body = (
        "".join(f'  <material name="{n}"><color rgba="{c}"/></material>\n'
                for n, c in COLOURS.items())
        + ur5e_body()
        + joint("bh_mount", "fixed", "ur5e_tool0", "bh_palm")
        + hand_body()
    )
    with open(os.path.join(here, "ur5e_barrett.urdf"), "w") as fh:
        fh.write('<?xml version="1.0"?>\n<!--\n' + HEADER)
        fh.write("  Generated by assets/robots/generate_ur5e_barrett.py; edit that script, "
                 "not this file.\n-->\n")
        fh.write('<robot name="ur5e_barrett">\n' + body + "</robot>\n")


if __name__ == "__main__":
    main()
