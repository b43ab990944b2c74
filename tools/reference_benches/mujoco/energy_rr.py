#!/usr/bin/env python3
"""MuJoCo passive-swing energy loss of SPEC planar_rr, the twin of
sim/tests/model_vs_physics.rs::passive_swing_rr_keeps_energy: q0 = (0.8, -0.4),
q̇0 = 0, no torque, 5 s; loss = (E0 - E(5 s)) / (E0 - E_min), E_min at
q = (-π/2, 0) (hanging). Energies from MuJoCo's own energy (flag energy).
Also the largest |E(t) - E0| / (E0 - E_min) over the run.
Integrators Euler (semi-implicit), RK4, implicitfast, implicit; dt 1 ms and 20 µs.
Run with /work/pyvenv/bin/python.
"""
import math
import os

import mujoco

HERE = os.path.dirname(os.path.abspath(__file__))


def energy(m, d, q, qd):
    d.qpos[:] = q
    d.qvel[:] = qd
    mujoco.mj_forward(m, d)
    return float(d.energy[0] + d.energy[1])


def loss(integrator, dt, seconds=5.0):
    m = mujoco.MjModel.from_xml_path(os.path.join(HERE, "planar_rr.xml"))
    m.opt.integrator = getattr(mujoco.mjtIntegrator, "mjINT_" + integrator.upper())
    m.opt.timestep = dt
    d = mujoco.MjData(m)
    e_min = energy(m, d, [-math.pi / 2, 0.0], [0.0, 0.0])
    e0 = energy(m, d, [0.8, -0.4], [0.0, 0.0])
    mujoco.mj_resetData(m, d)
    d.qpos[:] = [0.8, -0.4]
    worst = 0.0
    for _ in range(round(seconds / dt)):
        mujoco.mj_step(m, d)  # d.energy = energy of the state this step started from
        worst = max(worst, abs(float(d.energy[0] + d.energy[1]) - e0))
    mujoco.mj_forward(m, d)  # energy at the final state
    e = float(d.energy[0] + d.energy[1])
    worst = max(worst, abs(e - e0))
    return (e0 - e) / (e0 - e_min), worst / (e0 - e_min), e0 - e_min


def main():
    print("planar_rr passive swing, 5 s, q0 = (0.8, -0.4): energy loss (E0 - E) / (E0 - E_min)")
    for dt in (1e-3, 2e-5):
        for integ in ("Euler", "RK4", "implicitfast", "implicit"):
            lo, worst, span = loss(integ, dt)
            print(f"  dt {dt*1e3:6.3f} ms  {integ:12s} loss at 5 s {lo*100:+9.4f} %   max |E - E0| over the run {worst*100:8.4f} %   (E0 - E_min = {span:.4f} J)")


if __name__ == "__main__":
    main()
