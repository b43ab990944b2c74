#!/usr/bin/env python3
"""Reference values for the shipped robot descriptions (scenes/robots/),
computed by Pinocchio (PyPI wheel `pin`) on the same unedited URDF files.

For each arm: the chain root -> tip as mechlab builds it (off-chain moving
joints, e.g. the Panda's fingers, locked at 0 with pinocchio's
buildReducedModel, which folds their mass like mechlab does), and at a few
seeded configurations: the tip frame pose (FK), its geometric Jacobian
[v; w] in world axes (LOCAL_WORLD_ALIGNED), M(q) (CRBA), g(q) and
RNEA(q, qd, qdd), gravity 9.81 m/s^2 along -z.

Usage: python3 -m venv /tmp/pin && /tmp/pin/bin/pip install pin==4.1.0
       /tmp/pin/bin/python tools/urdf_reference.py > tools/urdf_reference.json
The test that reads the output is tests/urdf_arms.rs.
"""

import json
import os
import sys

import numpy as np
import pinocchio as pin

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
ROBOTS = os.path.join(ROOT, "scenes", "robots")

# name, URDF path (relative to scenes/robots), tip link, joints to lock at 0.
ARMS = [
    ("ur5", "example-robot-data/robots/ur_description/urdf/ur5_robot.urdf", "tool0", []),
    ("panda", "example-robot-data/robots/panda_description/urdf/panda.urdf", "panda_hand_tcp",
     ["panda_finger_joint1", "panda_finger_joint2"]),
    ("iiwa14", "iiwa14/iiwa14_spheres_collision.urdf", "iiwa_link_ee", []),
]


def chain_q(model, q):
    """Pinocchio configuration of chain coordinates q (continuous joints: cos, sin)."""
    out = []
    for j, qi in zip(model.joints[1:], q):
        if j.nq == 2:
            out += [np.cos(qi), np.sin(qi)]
        else:
            out.append(qi)
    return np.array(out)


def main():
    rng = np.random.default_rng(20261216)
    arms = []
    for name, rel, tip, locked in ARMS:
        full = pin.buildModelFromUrdf(os.path.join(ROBOTS, rel))
        ids = [full.getJointId(j) for j in locked]
        model = pin.buildReducedModel(full, ids, pin.neutral(full)) if ids else full
        model.gravity.linear = np.array([0.0, 0.0, -9.81])
        data = model.createData()
        fid = model.getFrameId(tip)
        n = model.nv
        lo, hi = model.lowerPositionLimit, model.upperPositionLimit
        samples = []
        for _ in range(4):
            q = []
            for k, j in enumerate(model.joints[1:]):
                a, b = lo[j.idx_q], hi[j.idx_q]
                if j.nq == 2 or not (np.isfinite(a) and np.isfinite(b)):
                    a, b = -np.pi, np.pi
                q.append(rng.uniform(a, b))
            q = np.array(q)
            qd = rng.uniform(-1.0, 1.0, n)
            qdd = rng.uniform(-1.0, 1.0, n)
            pq = chain_q(model, q)
            pin.forwardKinematics(model, data, pq)
            pin.updateFramePlacements(model, data)
            fk = data.oMf[fid].homogeneous
            pin.computeJointJacobians(model, data, pq)
            jac = pin.getFrameJacobian(model, data, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
            m = pin.crba(model, data, pq)
            m = np.triu(m) + np.triu(m, 1).T
            g = pin.computeGeneralizedGravity(model, data, pq)
            tau = pin.rnea(model, data, pq, qd, qdd)
            samples.append({
                "q": q.tolist(), "qd": qd.tolist(), "qdd": qdd.tolist(),
                "fk": fk.tolist(), "jacobian": jac.tolist(), "inertia": m.tolist(),
                "gravity": g.tolist(), "rnea": tau.tolist(),
            })
        arms.append({
            "name": name, "urdf": rel, "tip": tip, "locked": locked, "dof": n,
            "joints": [model.names[i] for i in range(1, model.njoints)],
            "samples": samples,
        })
    json.dump({"pinocchio": pin.__version__, "arms": arms}, sys.stdout, indent=1)
    sys.stdout.write("\n")


if __name__ == "__main__":
    main()
