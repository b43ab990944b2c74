#!/usr/bin/env python3
"""Model equivalence: Pinocchio (pin_bench --dump JSON) vs `mechlab eval`.

For puma560 and panda, at the benches' fixed state (q within limits, q̇, q̈ in
[-1, 1], xorshift64 of mechanics/benches/dynamics.rs) compares
  inertia  M(q)                       (Pinocchio crba, upper triangle mirrored)
  rne      τ = RNEA(q, q̇, q̈) with gravity
  gravity  g(q)
  fd       q̈ = ABA(q, q̇, τ')          (τ' = τ + (1, -1, 1, ...))
and, at the kinematics benches' named q (PUMA560_QN / PANDA_QR),
  fk       hand pose (4×4)
  jacobian 6×n geometric hand Jacobian, rows [v; ω], world axes
           (Pinocchio: frame Jacobian of the hand frame, LOCAL_WORLD_ALIGNED).
Prints max |Δ| and max |Δ| / max|x| per quantity; exit 1 if any relative
difference exceeds 1e-9.

mechlab: $MECHLAB if set (a command, e.g. "cargo run --release -q --"), else
/work/main/target/release/mechlab (or the repo's target/release/mechlab).
"""
import json
import os
import shlex
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.abspath(os.path.join(HERE, "..", "..", ".."))


def mechlab_cmd():
    if os.environ.get("MECHLAB"):
        return shlex.split(os.environ["MECHLAB"])
    return [os.path.join(REPO, "target", "release", "mechlab")]


def csv(v):
    return ",".join(repr(float(x)) for x in v)


def ev(model, q, what, qd=None, qdd=None, tau=None):
    cmd = mechlab_cmd() + ["eval", model, "--q", csv(q), "--what", what]
    if qd is not None:
        cmd += ["--qd", csv(qd)]
    if qdd is not None:
        cmd += ["--qdd", csv(qdd)]
    if tau is not None:
        cmd += ["--tau", csv(tau)]
    out = subprocess.run(cmd, cwd=REPO, check=True, capture_output=True, text=True).stdout
    return json.loads(out)


def flat(x):
    if isinstance(x, list):
        return [y for e in x for y in flat(e)]
    return [float(x)]


def main():
    pin = json.load(open(sys.argv[1]))
    worst = 0.0
    print(f"{'arm':8} {'quantity':9} {'max|Δ|':>10} {'max|Δ|/max|x|':>14}")
    for arm in ("puma560", "panda"):
        p = pin[arm]
        ours = ev(arm, p["q"], "rne,inertia,gravity", qd=p["qd"], qdd=p["qdd"])
        ours.update(ev(arm, p["q"], "fd", qd=p["qd"], tau=p["fd_tau"]))
        ours.update(ev(arm, p["qnamed"], "fk,jacobian"))
        for key in ("inertia", "rne", "gravity", "fd", "fk", "jacobian"):
            a, b = flat(ours[key]), flat(p[key])
            assert len(a) == len(b), (arm, key, len(a), len(b))
            d = max(abs(x - y) for x, y in zip(a, b))
            scale = max(max(abs(x) for x in a), 1e-300)
            rel = d / scale
            worst = max(worst, rel)
            print(f"{arm:8} {key:9} {d:10.3e} {rel:14.3e}")
    # Pinocchio's own URDF parser (Python bindings of the same pin 4.1) on
    # mechanics/models/puma560.urdf vs the puma560 builtin, same state.
    try:
        import numpy as np
        import pinocchio as pinpy

        um = pinpy.buildModelFromUrdf(os.path.join(REPO, "mechanics", "models", "puma560.urdf"))
        ud = um.createData()
        p = pin["puma560"]
        q, qd, qdd = (np.array(p[k]) for k in ("q", "qd", "qdd"))
        M = pinpy.crba(um, ud, q)
        M = np.triu(M) + np.triu(M, 1).T
        tau = pinpy.rnea(um, ud, q, qd, qdd)
        ours = ev("puma560", p["q"], "rne,inertia", qd=p["qd"], qdd=p["qdd"])
        for key, val in (("inertia", M), ("rne", tau)):
            a = np.array(ours[key]).ravel()
            d = float(np.max(np.abs(a - val.ravel())))
            rel = d / float(np.max(np.abs(a)))
            worst = max(worst, rel)
            print(f"{'urdf':8} {key:9} {d:10.3e} {rel:14.3e}   (pin.buildModelFromUrdf(puma560.urdf) vs builtin)")
    except ImportError as e:
        print(f"(python pinocchio not importable, URDF cross-check skipped: {e})")
    print(f"worst relative difference {worst:.3e} -> {'EQUIVALENT' if worst <= 1e-9 else 'MISMATCH'} (tol 1e-9)")
    sys.exit(0 if worst <= 1e-9 else 1)


if __name__ == "__main__":
    main()
