#!/usr/bin/env python3
"""Model equivalence: MuJoCo puma560.xml vs `mechlab eval puma560_adjusted.urdf`
(the same adjusted parameters as the sim crate), at the benches' fixed state
(xorshift64 of mechanics/benches/dynamics.rs) and at qn:
  inertia  M(q)         (mj_fullM)
  bias     C(q,q̇)q̇ + g   (qfrc_bias; mechlab: rne with q̈ = 0)
  gravity  g(q)         (qfrc_bias at q̇ = 0)
  fd       q̈ for τ = (1, -1, ...)  (mj_forward qacc, no contacts / limits)
Prints max |Δ| and max |Δ|/max|x|; exit 1 beyond 1e-9 relative.
Run with /work/pyvenv/bin/python; $MECHLAB as in ../pinocchio/check_equivalence.py.
"""
import json
import math
import os
import shlex
import subprocess
import sys

import mujoco
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.abspath(os.path.join(HERE, "..", "..", ".."))
sys.path.insert(0, HERE)
from gen_models import LIMITS, QN  # noqa: E402


def state(n, lim):
    s = 0x2545F4914F6CDD1D
    mask = (1 << 64) - 1

    def u():
        nonlocal s
        s ^= (s << 13) & mask
        s ^= s >> 7
        s ^= (s << 17) & mask
        return (s >> 11) / float(1 << 53)

    q = [lo + (hi - lo) * u() for lo, hi in lim]
    qd = [2 * u() - 1 for _ in range(n)]
    qdd = [2 * u() - 1 for _ in range(n)]
    return q, qd, qdd


def ev(model, q, what, qd=None, qdd=None, tau=None):
    base = shlex.split(os.environ["MECHLAB"]) if os.environ.get("MECHLAB") else [os.path.join(REPO, "target", "release", "mechlab")]
    csv = lambda v: ",".join(repr(float(x)) for x in v)
    cmd = base + ["eval", model, "--q", csv(q), "--what", what]
    for flag, v in (("--qd", qd), ("--qdd", qdd), ("--tau", tau)):
        if v is not None:
            cmd += [flag, csv(v)]
    return json.loads(subprocess.run(cmd, cwd=REPO, check=True, capture_output=True, text=True).stdout)


def main():
    m = mujoco.MjModel.from_xml_path(os.path.join(HERE, "puma560.xml"))
    d = mujoco.MjData(m)
    urdf = os.path.join(HERE, "puma560_adjusted.urdf")
    q, qd, _ = state(6, LIMITS)
    tau = [1.0 if i % 2 == 0 else -1.0 for i in range(6)]
    worst = 0.0
    print(f"{'state':6} {'quantity':8} {'max|Δ|':>10} {'max|Δ|/max|x|':>14}")
    for label, qq, vv in (("random", q, qd), ("qn", list(QN), [0.3, -0.2, 0.1, 0.5, -0.4, 0.6])):
        ours = ev(urdf, qq, "inertia,rne,gravity", qd=vv, qdd=[0.0] * 6)
        ours.update(ev(urdf, qq, "fd", qd=vv, tau=tau))
        d.qpos[:] = qq
        d.qvel[:] = vv
        d.qfrc_applied[:] = tau
        mujoco.mj_forward(m, d)
        M = np.zeros((6, 6))
        mujoco.mj_fullM(m, d, M)
        mj = {"inertia": M, "rne": d.qfrc_bias.copy(), "fd": d.qacc.copy()}
        d.qvel[:] = 0
        mujoco.mj_forward(m, d)
        mj["gravity"] = d.qfrc_bias.copy()
        for key, name in (("inertia", "inertia"), ("rne", "bias"), ("gravity", "gravity"), ("fd", "fd")):
            a = np.array(ours[key], dtype=float).ravel()
            b = np.asarray(mj[key], dtype=float).ravel()
            diff = float(np.max(np.abs(a - b)))
            rel = diff / max(float(np.max(np.abs(a))), 1e-300)
            worst = max(worst, rel)
            print(f"{label:6} {name:8} {diff:10.3e} {rel:14.3e}")
    print(f"worst relative difference {worst:.3e} -> {'EQUIVALENT' if worst <= 1e-9 else 'MISMATCH'} (tol 1e-9)")
    sys.exit(0 if worst <= 1e-9 else 1)


if __name__ == "__main__":
    main()
