#!/usr/bin/env python3
"""Writes the MuJoCo models of the reference benches (run with /work/pyvenv/bin/python).

  puma560.xml            Puma 560 as the `sim` crate builds it: shared/puma560.md
                         with sim::builder::realisable_model's default adjustments
                         (link 1 mass 0 -> 1e-3 kg and its principal moments
                         (0, 0.35, 0) -> (0.175, 0.35, 0.175) kg·m²; link 3 Izz
                         0.0125 -> 0.02 kg·m² for the triangle inequality);
                         ball hand r = 0.03 m at Σ6 (massless), and the rig's
                         collision geometry (sim::BuildOptions' default 2 cm link
                         capsules, from joint i's point to joint i+1's, a ball
                         where the two coincide; sim/tests/common/puma.rs), massless
                         and in geom group 3 (not drawn: frame_bench.py draws its
                         own); arm geoms never collide with each other (contype 1,
                         conaffinity 0, as the rig's arm collision group), the
                         environment does (contype 0, conaffinity 1);
                         no joint damping / armature / friction loss, Euler, dt 1 ms,
                         no energy flag (our tick computes no energy).
  puma560_wall.xml       the same + the step bench's wall: a static box of half
                         extents (0.05, 0.3, 0.3) m whose face is 1 mm in front of
                         the hand ball at qn (as sim/tests/common/puma.rs).
  puma560_adjusted.urdf  the same adjusted parameters as URDF, so that
                         `mechlab eval` can be compared with MuJoCo.
  planar_rr.xml          SPEC planar_rr (rods 0.4/0.3 m, 2/1.5 kg, vertical x-y
                         plane, g along -y), for the passive-swing energy test.

Body frames: MuJoCo body i = mechlab Σ_{i-1}·Rz(q_i) (joint about its z), placed
by F_{i-1} = Tz(d) Tx(a) Rx(α) of the previous DH row; body i's inertial is
link i's (given in Σ_i = body frame · F_i) moved by F_i.
"""
import math
import os
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))

DH = [  # d, a, alpha (shared/puma560.md)
    (0.6718299999999999, 0.0, 1.5707963267948966),
    (0.0, 0.4318, 0.0),
    (0.15005, 0.0203, -1.5707963267948966),
    (0.4318, 0.0, 1.5707963267948966),
    (0.0, 0.0, -1.5707963267948966),
    (0.0, 0.0, 0.0),
]
LIMITS = [
    (-2.792526803190927, 2.792526803190927),
    (-0.7853981633974483, 3.9269908169872414),
    (-3.9269908169872414, 0.7853981633974483),
    (-1.9198621771937625, 2.9670597283903604),
    (-1.7453292519943295, 1.7453292519943295),
    (-4.642575810304916, 4.642575810304916),
]
# m, r (Σ_i), (Ixx, Iyy, Izz) about the COM, Σ_i axes -- ADJUSTED as sim does
INERTIAL = [
    (1e-3, (0.0, 0.0, 0.0), (0.175, 0.35, 0.175)),  # was m 0, (0, 0.35, 0)
    (17.4, (-0.3638, 0.006, 0.2275), (0.13, 0.524, 0.539)),
    (4.8, (-0.0203, -0.0141, 0.07), (0.066, 0.086, 0.02)),  # Izz was 0.0125
    (0.82, (0.0, 0.019, 0.0), (0.0018, 0.0013, 0.0018)),
    (0.34, (0.0, 0.0, 0.0), (0.0003, 0.0004, 0.0003)),
    (0.09, (0.0, 0.0, 0.032), (0.00015, 0.00015, 4e-05)),
]
QN = (0.0, math.pi / 4, -math.pi, 0.0, math.pi / 4, 0.0)


def f(x):
    return repr(float(x))


def vec(v):
    return " ".join(f(x) for x in v)


def F(i):
    """(position, alpha) of F_i = Tz(d) Tx(a) Rx(alpha)."""
    d, a, al = DH[i]
    return np.array([a, 0.0, d]), al


def rotx(al):
    c, s = math.cos(al), math.sin(al)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def quat_x(al):
    return (math.cos(al / 2), math.sin(al / 2), 0.0, 0.0)


LINK_RADIUS = 0.02  # sim::BuildOptions::default().link_radius
ARM = 'contype="1" conaffinity="0"'  # arm geoms: never with each other, with the environment
ENV = 'contype="0" conaffinity="1"'


def link_geom(i, p_i, sp):
    """Link i+1's collision geometry in its body frame: the capsule from joint
    i+1's point (the body origin) to joint i+2's (the child's origin, F_i's
    position; the hand for link 6), a ball where they coincide (sim::builder)."""
    kind = f'type="capsule" fromto="0 0 0 {vec(p_i)}"' if np.linalg.norm(p_i) > 0 else 'type="sphere"'
    return f'{sp}  <geom name="link{i+1}" {kind} size="{f(LINK_RADIUS)}" {ARM} group="3" mass="0"/>\n'


def puma_body(i, indent):
    p_prev, al_prev = F(i - 1) if i > 0 else (np.zeros(3), 0.0)
    p_i, al_i = F(i)
    m, r, ii = INERTIAL[i]
    ipos = p_i + rotx(al_i) @ np.array(r)
    sp = " " * indent
    s = f'{sp}<body name="link{i+1}" pos="{vec(p_prev)}" quat="{vec(quat_x(al_prev))}">\n'
    s += f'{sp}  <joint name="q{i+1}" type="hinge" axis="0 0 1" range="{f(LIMITS[i][0])} {f(LIMITS[i][1])}"/>\n'
    s += f'{sp}  <inertial pos="{vec(ipos)}" quat="{vec(quat_x(al_i))}" mass="{f(m)}" diaginertia="{vec(ii)}"/>\n'
    s += link_geom(i, p_i, sp)
    if i == 5:
        # hand Σe = Σ6 = body 6 frame · F_6 (F_6 = identity, tool = identity)
        s += f'{sp}  <site name="hand" pos="{vec(p_i)}"/>\n'
        s += f'{sp}  <geom name="hand" type="sphere" size="0.03" pos="{vec(p_i)}" friction="0.5 0.005 0.0001" {ARM} mass="0"/>\n'
    else:
        s += puma_body(i + 1, indent + 2)
    s += f"{sp}</body>\n"
    return s


def puma_xml(wall=None):
    s = '<mujoco model="puma560">\n'
    s += '  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>\n'
    s += '  <option timestep="0.001" integrator="Euler" gravity="0 0 -9.81"/>\n'
    s += '  <default><joint damping="0" armature="0" frictionloss="0" limited="false"/></default>\n'
    s += "  <worldbody>\n"
    s += puma_body(0, 4)
    if wall is not None:
        c, h = wall
        s += f'    <geom name="wall" type="box" pos="{vec(c)}" size="{vec(h)}" friction="0.5 0.005 0.0001" {ENV}/>\n'
    s += "  </worldbody>\n</mujoco>\n"
    return s


def puma_urdf():
    s = '<?xml version="1.0"?>\n<!-- Generated by tools/reference_benches/mujoco/gen_models.py: puma560 with the\n'
    s += '     sim crate\'s realisable-body adjustments (see there); frames as mechanics/models/puma560.urdf. -->\n'
    s += '<robot name="puma560_adjusted">\n  <link name="base_link"/>\n'
    for i in range(6):
        m, r, ii = INERTIAL[i]
        p_i, al_i = F(i)
        ipos = p_i + rotx(al_i) @ np.array(r)
        s += f'  <link name="link{i+1}">\n    <inertial>\n      <origin xyz="{vec(ipos)}" rpy="{f(al_i)} 0 0"/>\n'
        s += f'      <mass value="{f(m)}"/>\n      <inertia ixx="{f(ii[0])}" ixy="0" ixz="0" iyy="{f(ii[1])}" iyz="0" izz="{f(ii[2])}"/>\n'
        s += "    </inertial>\n  </link>\n"
    s += '  <link name="hand"/>\n'
    for i in range(6):
        p_prev, al_prev = F(i - 1) if i > 0 else (np.zeros(3), 0.0)
        s += f'  <joint name="q{i+1}" type="revolute">\n    <parent link="{"base_link" if i == 0 else f"link{i}"}"/>\n'
        s += f'    <child link="link{i+1}"/>\n    <origin xyz="{vec(p_prev)}" rpy="{f(al_prev)} 0 0"/>\n'
        s += f'    <axis xyz="0 0 1"/>\n    <limit lower="{f(LIMITS[i][0])}" upper="{f(LIMITS[i][1])}" effort="0" velocity="0"/>\n  </joint>\n'
    p6, al6 = F(5)
    s += f'  <joint name="hand_fixed" type="fixed">\n    <parent link="link6"/>\n    <child link="hand"/>\n'
    s += f'    <origin xyz="{vec(p6)}" rpy="{f(al6)} 0 0"/>\n  </joint>\n</robot>\n'
    return s


def planar_rr_xml(integrator):
    l1, l2, m1, m2 = 0.4, 0.3, 2.0, 1.5
    i1, i2 = m1 * l1 * l1 / 12, m2 * l2 * l2 / 12
    # rods along x; the moment about the rod axis only needs to be > 0 (planar motion about z)
    return f"""<mujoco model="planar_rr">
  <compiler angle="radian" inertiafromgeom="false"/>
  <option timestep="0.001" integrator="{integrator}" gravity="0 -9.81 0">
    <flag energy="enable" contact="disable"/>
  </option>
  <worldbody>
    <body name="link1">
      <joint name="q1" type="hinge" axis="0 0 1"/>
      <inertial pos="{f(l1/2)} 0 0" mass="{f(m1)}" diaginertia="{f(i1*1e-3)} {f(i1)} {f(i1)}"/>
      <body name="link2" pos="{f(l1)} 0 0">
        <joint name="q2" type="hinge" axis="0 0 1"/>
        <inertial pos="{f(l2/2)} 0 0" mass="{f(m2)}" diaginertia="{f(i2*1e-3)} {f(i2)} {f(i2)}"/>
      </body>
    </body>
  </worldbody>
</mujoco>
"""


def main():
    import mujoco

    out = sys.argv[1] if len(sys.argv) > 1 else HERE
    free = puma_xml()
    m = mujoco.MjModel.from_xml_string(free)
    d = mujoco.MjData(m)
    d.qpos[:] = QN
    mujoco.mj_forward(m, d)
    p = d.site_xpos[m.site("hand").id].copy()
    face = p[0] + 0.03 + 1e-3
    wall = ((face + 0.05, p[1], p[2]), (0.05, 0.3, 0.3))
    files = {
        "puma560.xml": free,
        "puma560_wall.xml": puma_xml(wall),
        "puma560_adjusted.urdf": puma_urdf(),
        "planar_rr.xml": planar_rr_xml("Euler"),
    }
    for name, text in files.items():
        with open(os.path.join(out, name), "w") as fh:
            fh.write(text)
    print(f"hand at qn {p}, wall face x = {face}")


if __name__ == "__main__":
    main()
