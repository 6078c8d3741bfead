#!/usr/bin/env python3
"""Writes the three robot URDFs of grasp-rs from the numbers of docs/design.md, Appendix A.

    python3 assets/robots/generate_urdf.py      # rewrites assets/robots/*.urdf

Plain Python (no numpy). Every number used is listed in the URDF header comments. The
URDFs are the project's own files; this script is how they were made and how to change
them consistently (edit a number here, regenerate, run `cargo test -p grasp-robot`).
"""
import math
import os

HALF_PI = "1.5707963267948966"
M_HALF_PI = "-1.5707963267948966"

# Puma 560, standard DH (roboticstoolbox-python 1.5.0, rtb.models.DH.Puma560):
# (d, a, alpha, lower_deg, upper_deg)
PUMA_DH = [
    (0.67183, 0.0, HALF_PI, -160, 160),
    (0.0, 0.4318, "0", -45, 225),
    (0.15005, 0.0203, M_HALF_PI, -225, 45),
    (0.4318, 0.0, HALF_PI, -110, 170),
    (0.0, 0.0, M_HALF_PI, -100, 100),
    (0.0, 0.0, "0", -266, 266),
]
ALPHA = {"0": 0.0, HALF_PI: math.pi / 2, M_HALF_PI: -math.pi / 2}
# Wrist centre -> tool flange along z6 (published 0.0533-0.0563 m; we take 0.056).
FLANGE = 0.056

# Collision primitives fitted to the toolbox's Puma meshes, in the DH frame {i} of the link
# (cylinder axis = local z): (kind, size, centre)
PUMA_SHAPES = {
    0: [("cylinder", (0.20, 0.075), (0, 0, 0.0375)), ("cylinder", (0.085, 0.596), (0, 0, 0.298))],
    1: [("cylinder", (0.076, 0.285), (0, 0, 0.0425))],
    2: [("box", (0.50, 0.15, 0.135), (-0.25, 0, 0.2185)), ("cylinder", (0.15, 0.135), (-0.51, 0, 0.2185))],
    3: [("box", (0.15, 0.092, 0.51), (0, 0, 0.1065))],
    4: [("sphere", (0.05,), (0, 0, 0))],
    5: [("sphere", (0.045,), (0, 0, 0))],
}

# Salisbury hand: PROPOSED dimensions (docs/design.md Appendix A.2; no published values found).
A1, A2, A3 = 0.010, 0.050, 0.035
TIP_R = 0.010
LINK_R = 0.010
FINGER_LIMITS_DEG = [(-90, 90), (-45, 100), (0, 135)]
PALM = (0.090, 0.090, 0.030)
# name, position in the palm frame, rpy of the finger base frame.
# Base frame: x_b = palm +z (finger straight out of the palm at theta = 0), z_b = abduction
# axis = the direction the finger curls toward (flexion > 0 moves the tip toward +z_b):
# fingers 1, 2: z_b = -y_palm (toward the thumb); thumb: z_b = +y_palm (toward the fingers).
FINGERS = [
    ("finger1", (0.025, 0.025, 0.035), (HALF_PI, M_HALF_PI, "0")),
    ("finger2", (-0.025, 0.025, 0.035), (HALF_PI, M_HALF_PI, "0")),
    ("thumb", (0.0, -0.025, 0.035), (M_HALF_PI, M_HALF_PI, "0")),
]

COLOURS = {
    "base": "0.35 0.35 0.38 1",
    "arm": "0.80 0.80 0.82 1",
    "wrist": "0.30 0.30 0.33 1",
    "palm": "0.20 0.25 0.45 1",
    "finger": "0.85 0.55 0.25 1",
    "tip": "0.15 0.15 0.15 1",
}


def f(x):
    if isinstance(x, str):
        return x
    s = "%.12g" % float(x)
    return "0" if s in ("0", "-0") else s


def geometry(kind, size):
    if kind == "box":
        return f'<box size="{f(size[0])} {f(size[1])} {f(size[2])}"/>'
    if kind == "cylinder":
        return f'<cylinder radius="{f(size[0])}" length="{f(size[1])}"/>'
    if kind == "capsule":
        return f'<capsule radius="{f(size[0])}" length="{f(size[1])}"/>'
    if kind == "sphere":
        return f'<sphere radius="{f(size[0])}"/>'
    raise ValueError(kind)


def shape_xml(kind, size, xyz, rpy, colour):
    o = f'<origin xyz="{f(xyz[0])} {f(xyz[1])} {f(xyz[2])}" rpy="{f(rpy[0])} {f(rpy[1])} {f(rpy[2])}"/>'
    g = geometry(kind, size)
    return (
        f"    <visual>\n      {o}\n      <geometry>{g}</geometry>\n"
        f'      <material name="{colour}"/>\n    </visual>\n'
        f"    <collision>\n      {o}\n      <geometry>{g}</geometry>\n    </collision>\n"
    )


def link(name, shapes=()):
    if not shapes:
        return f'  <link name="{name}"/>\n'
    return f'  <link name="{name}">\n' + "".join(shapes) + "  </link>\n"


def joint(name, kind, parent, child, xyz=(0, 0, 0), rpy=(0, 0, 0), limits=None):
    s = f'  <joint name="{name}" type="{kind}">\n'
    s += f'    <origin xyz="{f(xyz[0])} {f(xyz[1])} {f(xyz[2])}" rpy="{f(rpy[0])} {f(rpy[1])} {f(rpy[2])}"/>\n'
    s += f'    <parent link="{parent}"/>\n    <child link="{child}"/>\n'
    if kind != "fixed":
        s += '    <axis xyz="0 0 1"/>\n'
        lo, hi = limits
        s += f'    <limit lower="{repr(math.radians(lo))}" upper="{repr(math.radians(hi))}" effort="100" velocity="2"/>\n'
    s += "  </joint>\n"
    return s


def materials():
    return "".join(
        f'  <material name="{n}"><color rgba="{c}"/></material>\n' for n, c in COLOURS.items()
    )


def puma_shape(i, kind, size, c):
    # Shape given in DH frame {i}; the URDF link i frame is {i-1}·Rz(q_i), so the shape's
    # origin is Tz(d_i)·Tx(a_i)·Rx(alpha_i)·Trans(c). (Link 0 = base: frame {0} itself.)
    if i == 0:
        return shape_xml(kind, size, c, (0, 0, 0), "base")
    d, a, al, _, _ = PUMA_DH[i - 1]
    alpha = ALPHA[al]
    y = c[1] * math.cos(alpha) - c[2] * math.sin(alpha)
    z = c[1] * math.sin(alpha) + c[2] * math.cos(alpha)
    colour = "wrist" if i >= 4 else "arm"
    return shape_xml(kind, size, (a + c[0], y, d + z), (al, 0, 0), colour)


def puma_body():
    s = link("base_link", [puma_shape(0, *sh) for sh in PUMA_SHAPES[0]])
    for i in range(1, 7):
        s += link(f"puma_link{i}", [puma_shape(i, *sh) for sh in PUMA_SHAPES.get(i, [])])
    for i in range(1, 7):
        parent = "base_link" if i == 1 else f"puma_link{i - 1}"
        if i == 1:
            xyz, rpy = (0, 0, 0), (0, 0, 0)
        else:
            d, a, al, _, _ = PUMA_DH[i - 2]
            xyz, rpy = (a, 0, d), (al, 0, 0)
        lo, hi = PUMA_DH[i - 1][3:]
        s += joint(f"puma_joint{i}", "revolute", parent, f"puma_link{i}", xyz, rpy, (lo, hi))
    s += link("puma_flange")
    s += joint("puma_flange_joint", "fixed", "puma_link6", "puma_flange", (0, 0, FLANGE))
    return s


def capsule_along_x(length, radius, start, colour):
    # A capsule as URDF 1.0 elements that urdfdom-based tools (RViz, MoveIt, Pinocchio)
    # read: a cylinder (axis = local z; Ry(pi/2) maps z onto x) and a sphere of the same
    # radius on each end of its axis. grasp-robot checks this triple as one capsule.
    return (
        shape_xml("cylinder", (radius, length), (start + length / 2, 0, 0), (0, HALF_PI, 0), colour)
        + shape_xml("sphere", (radius,), (start, 0, 0), (0, 0, 0), colour)
        + shape_xml("sphere", (radius,), (start + length, 0, 0), (0, 0, 0), colour)
    )


def hand_body():
    s = link("palm", [shape_xml("box", PALM, (0, 0, PALM[2] / 2), (0, 0, 0), "palm")])
    for name, xyz, rpy in FINGERS:
        s += link(f"{name}_base")
        s += link(f"{name}_link1", [capsule_along_x(A1, LINK_R, 0.0, "finger")])
        s += link(f"{name}_link2", [capsule_along_x(A2, LINK_R, 0.0, "finger")])
        # Distal capsule stops one tip radius short of the tip centre, so that only the
        # tip sphere reaches the contact (its end cap lies inside the tip's front half).
        s += link(f"{name}_link3", [capsule_along_x(A3 - TIP_R, LINK_R, 0.0, "finger")])
        s += link(f"{name}_tip", [shape_xml("sphere", (TIP_R,), (0, 0, 0), (0, 0, 0), "tip")])
        s += joint(f"{name}_base_joint", "fixed", "palm", f"{name}_base", xyz, rpy)
        lim = FINGER_LIMITS_DEG
        s += joint(f"{name}_joint1", "revolute", f"{name}_base", f"{name}_link1", limits=lim[0])
        s += joint(f"{name}_joint2", "revolute", f"{name}_link1", f"{name}_link2", (A1, 0, 0), (HALF_PI, 0, 0), lim[1])
        s += joint(f"{name}_joint3", "revolute", f"{name}_link2", f"{name}_link3", (A2, 0, 0), (0, 0, 0), lim[2])
        s += joint(f"{name}_tip_joint", "fixed", f"{name}_link3", f"{name}_tip", (A3, 0, 0))
    return s


PUMA_HEADER = """\
  Puma 560 arm, standard Denavit-Hartenberg model.
  Source of every number: docs/design.md (Appendix A.1) of grasp-rs, which takes the DH table and the
  joint limits from roboticstoolbox-python 1.5.0, rtb.models.DH.Puma560 (no joint offsets,
  base = identity):
      joint  d        a       alpha   limits (deg)
      1      0.67183  0       +pi/2   -160 .. +160
      2      0        0.4318  0       -45  .. +225
      3      0.15005  0.0203  -pi/2   -225 .. +45
      4      0.4318   0       +pi/2   -110 .. +170
      5      0        0       -pi/2   -100 .. +100
      6      0        0       0       -266 .. +266
  DH -> URDF: A_i = Rz(q_i) Tz(d_i) Tx(a_i) Rx(alpha_i). The URDF link puma_link<i> is moved
  by puma_joint<i> and carries the frame {i-1}·Rz(q_i); the rest of row i, Tz(d_i) Tx(a_i)
  Rx(alpha_i), is folded into the origin of joint i+1. Row 6 has d = a = alpha = 0, so the
  frame of puma_link6 IS the DH frame {6} (the wrist centre), the frame of roboticstoolbox's
  fkine. puma_flange: the tool flange, 0.056 m along z6 from the wrist centre (published
  values 0.0533-0.0563 m; 0.056 chosen).
  Collision/visual primitives: docs/design.md Appendix A.1 (fitted to the toolbox's Puma meshes),
  given there in the DH frame {i} of each link (cylinder axis = local z) and placed here
  with Tz(d_i) Tx(a_i) Rx(alpha_i) of that link's row. Link 6 has no shape of its own.
  Effort/velocity values are placeholders (not used by grasp-rs).
"""

HAND_HEADER = """\
  Salisbury (Stanford/JPL) hand. Topology certain (three identical 3-joint fingers; the two
  distal axes parallel, the base joint at 90 deg to them; two side fingers and an opposing
  thumb). ALL DIMENSIONS BELOW ARE PROPOSED (docs/design.md Appendix A.2 of grasp-rs; no published
  link lengths, ranges or palm layout were found):
      a1 (abduction axis -> first flexion axis)   0.010 m   PROPOSED
      a2 (proximal link)                          0.050 m   PROPOSED
      a3 (distal link, to fingertip centre)       0.035 m   PROPOSED (a3/a2 ~ 1/sqrt 2)
      fingertip sphere radius                     0.010 m   PROPOSED
      link collision radius (capsules)            0.010 m   PROPOSED
      theta1 range -90 .. +90 deg, theta2 -45 .. +100 deg, theta3 0 .. +135 deg  PROPOSED
      palm box 0.090 x 0.090 x 0.030, palm frame at the tool flange, palm face z = 0.030
      finger bases (palm frame): finger1 (+0.025, +0.025, 0.035), finger2 (-0.025, +0.025,
      0.035), thumb (0, -0.025, 0.035)                                            PROPOSED
  Finger DH in its base frame <finger>_base (joint 1 about the base z axis):
      (theta1, d 0, a a1, alpha +pi/2), (theta2, 0, a2, 0), (theta3, 0, a3, 0)
  i.e. <finger>_joint2 origin = Tx(a1) Rx(pi/2), <finger>_joint3 origin = Tx(a2), and the
  fingertip link <finger>_tip (sphere centre) = Tx(a3) from <finger>_link3. Fingertip centre
  in the base frame: rho = a1 + a2 cos t2 + a3 cos(t2 + t3),
  p = (rho cos t1, rho sin t1, a2 sin t2 + a3 sin(t2 + t3)).
  Base frame orientation (grasp-rs choice): x_b = palm +z (a finger points straight out of
  the palm at theta = 0); z_b = abduction axis = the side the finger curls toward (flexion
  > 0 moves the tip toward +z_b): fingers 1 and 2 have z_b = -y_palm (they curl toward the
  thumb), the thumb has z_b = +y_palm (it curls toward them); abduction splays a finger in
  the palm's x-z plane. Collision: capsules of radius 0.010 along each link (the distal one
  stops 0.010 short of the tip centre), each written as a cylinder plus a sphere on each
  end (URDF 1.0 has no capsule element), a sphere of radius 0.010 on each <finger>_tip
  link, a box palm. Effort/velocity values are placeholders.
"""

GEN = "  Generated by assets/robots/generate_urdf.py; edit that script, not this file.\n"


def write(path, name, header, body):
    with open(path, "w") as fh:
        fh.write('<?xml version="1.0"?>\n<!--\n' + header + GEN + "-->\n")
        fh.write(f'<robot name="{name}">\n' + materials() + body + "</robot>\n")


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    write(os.path.join(here, "puma560.urdf"), "puma560", PUMA_HEADER, puma_body())
    write(os.path.join(here, "salisbury_hand.urdf"), "salisbury_hand", HAND_HEADER, hand_body())
    combined = (
        PUMA_HEADER
        + "\n  Combined 15-joint robot: the hand's palm frame is the Puma's tool flange\n"
        + "  (fixed joint palm_mount, identity). Joint order: arm 1-6, finger1 (3), finger2 (3),\n"
        + "  thumb (3).\n\n"
        + HAND_HEADER
    )
    body = puma_body() + joint("palm_mount", "fixed", "puma_flange", "palm") + hand_body()
    write(os.path.join(here, "puma560_salisbury.urdf"), "puma560_salisbury", combined, body)


if __name__ == "__main__":
    main()
