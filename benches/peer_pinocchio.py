"""Peer benchmark, timed in one Python process (run by `make bench-peer`, not by `make test`).

1. Kinematics: `grasp_rs` FK + the 9×15 fingertip Jacobian (`Robot.fingertip_jacobian`, which
   runs the forward kinematics itself) against Pinocchio (`pip install pin`):
   `computeJointJacobians` (FK included) + three `getFrameJacobian` calls for the fingertip
   frames, on the same URDF (assets/robots/puma560_salisbury.urdf) and the same q.
2. Stability: `grasp_rs.stable_grasp(box, faces=(0, 1, 4), mu=0.5)` (plane, offset, focus,
   contacts, quality; and with `quality=False`; and with every entry of the result
   converted to Python objects, `.to_dict()`) against scipy's HiGHS solving only a focus LP of §3.2 (the 3-variable
   LP max t s.t. t ≤ each concave piece of the three contact-segment sizes, yᵢ ≥ 0, a box on
   the focus) built once in NumPy: `linprog(method="highs")` per call.

Prints medians of repeated timing runs (µs per call) and the ratios, and writes them as JSON
to the path given with `--json` (default: none).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import statistics
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
URDF = ROOT / "assets" / "robots" / "puma560_salisbury.urdf"
TIPS = ("finger1_tip", "finger2_tip", "thumb_tip")


def median_us(fn, number: int, repeat: int) -> float:
    """Median over `repeat` runs of the mean time of `number` calls, in µs."""
    fn()  # warm-up
    runs = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(number):
            fn()
        runs.append((time.perf_counter() - t0) / number * 1e6)
    return statistics.median(runs)


def kinematics(number: int, repeat: int) -> dict[str, float]:
    import grasp_rs
    import pinocchio as pin

    robot = grasp_rs.Robot.from_urdf(str(URDF))
    model = pin.buildModelFromUrdf(str(URDF))
    data = model.createData()
    assert model.nq == robot.dof == 15, (model.nq, robot.dof)
    # Pinocchio orders joints depth-first like the URDF tree; map by name.
    pin_names = [model.names[j] for j in range(1, model.njoints)]
    rng = np.random.default_rng(15)
    # A fresh q every call (cycling through 64), so neither side can reuse a cached FK.
    qs_ours = [rng.uniform(-1.0, 1.0, robot.dof) for _ in range(64)]
    qs_pin = [np.array([q[robot.joint_names.index(n)] for n in pin_names]) for q in qs_ours]
    frames = [model.getFrameId(t) for t in TIPS]
    k_ours, k_pin = iter(range(1 << 62)), iter(range(1 << 62))

    def ours():
        return robot.fingertip_jacobian(qs_ours[next(k_ours) % 64])

    def theirs():
        pin.computeJointJacobians(model, data, qs_pin[next(k_pin) % 64])
        pin.updateFramePlacements(model, data)
        return [
            pin.getFrameJacobian(model, data, f, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)[:3]
            for f in frames
        ]

    # Same numbers (columns permuted to our joint order).
    j_ours = robot.fingertip_jacobian(qs_ours[0])
    pin.computeJointJacobians(model, data, qs_pin[0])
    pin.updateFramePlacements(model, data)
    j_pin = np.vstack(
        [
            pin.getFrameJacobian(model, data, f, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)[:3]
            for f in frames
        ]
    )
    perm = [pin_names.index(n) for n in robot.joint_names]
    np.testing.assert_allclose(j_ours, j_pin[:, perm], atol=1e-9)
    t_ours = median_us(ours, number, repeat)
    t_pin = median_us(theirs, number, repeat)
    return {
        "grasp_rs_fk_tip_jacobian_us": t_ours,
        "pinocchio_joint_jacobians_3_frames_us": t_pin,
        "ratio": t_ours / t_pin,
    }


def focus_lp_rows(edges) -> tuple[np.ndarray, np.ndarray]:
    """Rows a·(f1, f2, t) ≤ b of the focus LP for edges (a, b, inward, mu) (2-D points)."""
    a_rows, b_rows = [], []
    for a, b, inward, mu in edges:
        a, b, inward = np.asarray(a), np.asarray(b), np.asarray(inward)
        length = float(np.linalg.norm(b - a))
        t = (b - a) / length
        u = np.array([-t[1], t[0]])
        if u @ inward < 0:
            u = -u
        # x(f) = t·(f − a), y(f) = u·(f − a); pieces l, x + μy, l − x + μy, 2μy, and y ≥ 0.
        gx, g0x = t, -t @ a
        gy, g0y = u, -u @ a
        pieces = [
            (np.zeros(2), length),
            (gx + mu * gy, g0x + mu * g0y),
            (-gx + mu * gy, length - g0x + mu * g0y),
            (2 * mu * gy, 2 * mu * g0y),
        ]
        for g, g0 in pieces:
            a_rows.append([-g[0], -g[1], 1.0])
            b_rows.append(g0)
        a_rows.append([-gy[0], -gy[1], 0.0])
        b_rows.append(g0y)
    return np.array(a_rows), np.array(b_rows)


def stability(number: int, repeat: int) -> dict[str, float]:
    import grasp_rs
    from scipy.optimize import linprog

    box = grasp_rs.Polyhedron.box(0.08, 0.05, 0.04)
    g = grasp_rs.stable_grasp(box, (0, 1, 4), 0.5)
    assert g["status"] == "stable", g
    # The focus LP of the same benchmark edges as benches/core.rs (`focus_point_lp`).
    edges = [
        ((-0.04, -0.02), (-0.04, 0.03), (1.0, 0.0), 0.5),
        ((0.04, 0.03), (0.035, -0.02), (-1.0, 0.0), 0.45),
        ((-0.03, 0.025), (0.03, 0.028), (0.0, -1.0), 0.4),
    ]
    a_ub, b_ub = focus_lp_rows(edges)
    bounds = [(-1.0, 1.0), (-1.0, 1.0), (None, None)]
    c = np.array([0.0, 0.0, -1.0])
    res = linprog(c, A_ub=a_ub, b_ub=b_ub, bounds=bounds, method="highs")
    assert res.status == 0, res.message
    assert math.isfinite(res.fun)

    def ours():
        return grasp_rs.stable_grasp(box, (0, 1, 4), 0.5)

    def highs():
        return linprog(c, A_ub=a_ub, b_ub=b_ub, bounds=bounds, method="highs")

    def ours_without_quality():
        return grasp_rs.stable_grasp(box, (0, 1, 4), 0.5, quality=False)

    def ours_whole_dict():
        return grasp_rs.stable_grasp(box, (0, 1, 4), 0.5).to_dict()

    t_ours = median_us(ours, number, repeat)
    t_dict = median_us(ours_whole_dict, number, repeat)
    t_plain = median_us(ours_without_quality, number, repeat)
    t_highs = median_us(highs, max(1, number // 4), repeat)
    return {
        "grasp_rs_stable_grasp_no_quality_us": t_plain,
        "grasp_rs_stable_grasp_quality_us": t_ours,
        "grasp_rs_stable_grasp_quality_to_dict_us": t_dict,
        "scipy_highs_focus_lp_us": t_highs,
        "ratio": t_ours / t_highs,
        "ratio_to_dict": t_dict / t_highs,
        "ratio_no_quality": t_plain / t_highs,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--number", type=int, default=2000, help="calls per timing run")
    ap.add_argument("--repeat", type=int, default=7, help="timing runs (median taken)")
    ap.add_argument("--json", type=Path, help="write the numbers here")
    args = ap.parse_args()
    out = {
        "machine": {
            "cpus": os.cpu_count(),
            "load_average_1m": os.getloadavg()[0],
            "python": platform.python_version(),
        },
        "kinematics": kinematics(args.number, args.repeat),
        "stability": stability(max(1, args.number // 10), args.repeat),
    }
    out["machine"]["load_average_1m_after"] = os.getloadavg()[0]
    print(json.dumps(out, indent=2))
    if args.json:
        tmp = args.json.with_suffix(args.json.suffix + ".tmp")
        tmp.write_text(json.dumps(out, indent=2) + "\n")
        tmp.replace(args.json)


if __name__ == "__main__":
    main()
