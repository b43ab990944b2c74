#!/usr/bin/env python3
"""MuJoCo reference values for `tests/mjcf_arms.rs` (the MJCF loader,
`mechanics::mjcf`): loads each MJCF file in MuJoCo, sets a few joint
configurations and prints, as one JSON object on stdout,

  pos, rot   hand pose in the world frame (tip body: xpos/xmat; tip site:
             site_xpos/site_xmat) after mj_forward
  J          hand Jacobian rows [v; w] in world axes (mj_jacBody / mj_jacSite)
  M          joint-space mass matrix (mj_fullM), chain rows and columns only;
             MuJoCo adds each dof's armature to M's diagonal, so M here is
             mechlab's M(q) + diag(armature) (`armature` is printed too)
  g          gravity torques: qfrc_bias at zero velocity, chain rows only
  qd, qdd    a joint velocity and acceleration drawn for the sample
             (uniform in [-1.5, 1.5] rad/s and [-3, 3] rad/s^2, own RNG, so
             the configurations q are those of the earlier versions)
  tau        inverse dynamics at (q, qd, qdd): mj_inverse's qfrc_inverse,
             chain rows only, with the passive and constraint forces switched
             off (see below); qfrc_inverse = M q̈ + c(q, q̇) + g(q) with
             MuJoCo's M, which holds the armature, so tau here is mechlab's
             RNEA(q, q̇, q̈) + diag(armature) q̈

Inverse dynamics without passive or constraint forces: mj_inverse returns
qfrc_inverse = M qacc + qfrc_bias - qfrc_passive - qfrc_constraint. Before
compiling into the reference the copy in memory gets dof_damping = 0,
jnt_stiffness = 0 (no joint springs), dof_frictionloss = 0 and body_gravcomp =
0, and the constraint stage is disabled (mjDSBL_CONSTRAINT: no joint limits,
contacts, equalities or friction loss), so qfrc_passive = qfrc_constraint = 0
(asserted). The damping removed here is the model's viscous friction, which
mechlab keeps beside RNEA (chain::Joint::friction), not in it. The armature
stays: its term armature·q̈ is printed as part of tau (and `armature` is in the
header), which the test adds to mechlab's RNEA. Off-chain dofs get q̇ = q̈ = 0,
so the chain rows are those of the chain with the off-chain bodies welded on,
as for M and g.

Off-chain joints (the Panda's fingers) are set to the positions mechlab locks
them at (`locked`, default 0); then the chain block of MuJoCo's M and g is the
M and g of the chain with those bodies welded on.

Mesh files are not shipped with scenes/robots/mujoco_menagerie/, so the mesh
geoms and mesh assets are deleted in memory (MjSpec) before compiling: every
body of these files has an explicit <inertial>, so no mass comes from geoms
and the dynamics are unchanged. The files on disk are not modified.

Run from the repository root:
  /work/pyvenv/bin/python tools/reference_benches/mujoco/mjcf_reference.py
"""
import json
import os
import sys

import mujoco
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.abspath(os.path.join(HERE, "..", "..", ".."))
MENAGERIE = "scenes/robots/mujoco_menagerie"

# name, file (relative to the repository), tip (body or site), off-chain positions.
ARMS = [
    ("panda", f"{MENAGERIE}/franka_emika_panda/panda.xml", "hand", {}),
    ("ur5e", f"{MENAGERIE}/universal_robots_ur5e/ur5e.xml", "wrist_3_link", {}),
    ("iiwa14", f"{MENAGERIE}/kuka_iiwa_14/iiwa14.xml", "attachment_site", {}),
    ("features", "tests/data/mjcf_features.xml", "tcp", {"fj": 0.02}),
]
SAMPLES = 4  # the keyframe `home` (or q = 0) and three random configurations


def load(path):
    spec = mujoco.MjSpec.from_file(os.path.join(REPO, path))
    for g in list(spec.geoms):
        if g.type == mujoco.mjtGeom.mjGEOM_MESH:
            spec.delete(g)
    for m in list(spec.meshes):
        spec.delete(m)
    return spec.compile()


def chain_joints(m, tip):
    """Hinge/slide joints on the path world -> tip body, base to tip; the
    site id of `tip` (-1 for a body) and the tip body id."""
    sid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, tip)
    bid = m.site_bodyid[sid] if sid >= 0 else mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, tip)
    assert bid > 0, tip
    tip_body = bid
    path = []
    while bid > 0:
        path.append(bid)
        bid = m.body_parentid[bid]
    joints = []
    for b in reversed(path):
        for j in range(m.body_jntadr[b], m.body_jntadr[b] + m.body_jntnum[b]):
            assert int(m.jnt_type[j]) in (int(mujoco.mjtJoint.mjJNT_HINGE), int(mujoco.mjtJoint.mjJNT_SLIDE))
            joints.append(j)
    return joints, sid, tip_body


def no_passive_no_constraint(m):
    """Zero every passive force and switch off the constraint stage (see the
    module comment), in place."""
    m.dof_damping[:] = 0.0
    m.jnt_stiffness[:] = 0.0
    m.dof_frictionloss[:] = 0.0
    m.body_gravcomp[:] = 0.0
    m.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONSTRAINT)


def main():
    rng = np.random.default_rng(17)
    motion = np.random.default_rng(18)
    out = {"mujoco": mujoco.__version__, "arms": []}
    for name, path, tip, locked in ARMS:
        m = load(path)
        d = mujoco.MjData(m)
        joints, sid, bid = chain_joints(m, tip)
        dofs = [m.jnt_dofadr[j] for j in joints]
        qadr = [m.jnt_qposadr[j] for j in joints]
        n = len(joints)
        lo = np.array([m.jnt_range[j][0] if m.jnt_limited[j] else -np.pi for j in joints])
        hi = np.array([m.jnt_range[j][1] if m.jnt_limited[j] else np.pi for j in joints])
        first = m.key_qpos[0][qadr] if m.nkey > 0 else np.zeros(n)
        configs = [first] + [lo + (hi - lo) * rng.random(n) for _ in range(SAMPLES - 1)]
        arm = {
            "name": name,
            "file": path,
            "tip": tip,
            "joints": [m.joint(j).name for j in joints],
            "locked": locked,
            "armature": [float(m.dof_armature[k]) for k in dofs],
            "samples": [],
        }
        rates = [(motion.uniform(-1.5, 1.5, n), motion.uniform(-3.0, 3.0, n)) for _ in configs]
        inv = load(path)
        no_passive_no_constraint(inv)
        di = mujoco.MjData(inv)
        for q, (qd, qdd) in zip(configs, rates):
            d.qpos[:] = 0.0
            d.qvel[:] = 0.0
            for jname, v in locked.items():
                d.qpos[m.jnt_qposadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, jname)]] = v
            d.qpos[qadr] = q
            mujoco.mj_forward(m, d)
            full = np.zeros((m.nv, m.nv))
            mujoco.mj_fullM(m, d, full)
            jacp = np.zeros((3, m.nv))
            jacr = np.zeros((3, m.nv))
            if sid >= 0:
                pos, rot = d.site_xpos[sid], d.site_xmat[sid].reshape(3, 3)
                mujoco.mj_jacSite(m, d, jacp, jacr, sid)
            else:
                pos, rot = d.xpos[bid], d.xmat[bid].reshape(3, 3)
                mujoco.mj_jacBody(m, d, jacp, jacr, bid)
            jac = np.vstack([jacp, jacr])[:, dofs]
            # Inverse dynamics on the copy without passive/constraint forces.
            di.qpos[:] = d.qpos
            di.qvel[:] = 0.0
            di.qacc[:] = 0.0
            di.qvel[dofs] = qd
            di.qacc[dofs] = qdd
            mujoco.mj_inverse(inv, di)
            assert np.all(di.qfrc_passive == 0.0) and np.all(di.qfrc_constraint == 0.0), name
            arm["samples"].append(
                {
                    "q": [float(x) for x in q],
                    "pos": [float(x) for x in pos],
                    "rot": [[float(x) for x in row] for row in rot],
                    "J": [[float(x) for x in row] for row in jac],
                    "M": [[float(full[a, b]) for b in dofs] for a in dofs],
                    "g": [float(d.qfrc_bias[k]) for k in dofs],
                    "qd": [float(x) for x in qd],
                    "qdd": [float(x) for x in qdd],
                    "tau": [float(di.qfrc_inverse[k]) for k in dofs],
                }
            )
        out["arms"].append(arm)
    # One line per arm header and per sample (the test pastes this text).
    lines = ['{"mujoco": %s, "arms": [' % json.dumps(out["mujoco"])]
    for i, arm in enumerate(out["arms"]):
        head = {k: v for k, v in arm.items() if k != "samples"}
        lines.append(json.dumps(head)[:-1] + ', "samples": [')
        lines += [json.dumps(s) + ("," if k + 1 < len(arm["samples"]) else "") for k, s in enumerate(arm["samples"])]
        lines.append("]}" + ("," if i + 1 < len(out["arms"]) else ""))
    lines.append("]}")
    sys.stdout.write("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
