"""MuJoCo offscreen frame time: the anchor of `frame/puma560_720p` (issue 19 item 5).

The benchmark Puma XML (gen_models.py) has no drawn link geoms (its 2 cm
collision capsules are in geom group 3, which MuJoCo does not draw), so each link is
drawn as a 4 cm capsule from its origin to its child's, over a 3 m floor;
1280x720, the offscreen 4x MSAA, shadows off, an iso-like free camera; 16
poses, 4 warm-up frames, then N samples of 16 frames (render + read-back).
Run with MUJOCO_GL=egl (Mesa llvmpipe on a machine without a GPU):

    MUJOCO_GL=egl /work/pyvenv/bin/python tools/reference_benches/mujoco/frame_bench.py tools/reference_benches/mujoco/puma560.xml [N]

Ours, same session: `cargo bench -p renders --bench render -- frame/puma560_720p$`,
or round by round interleaved with this one: `frame_ab.py`.
"""
import sys, time
import numpy as np
import mujoco

W, H = 1280, 720


def setup(xml):
    """The benchmark's model, renderer and camera: returns (frame, poses, model),
    frame(q) rendering and reading back one frame at joint angles q."""
    spec = mujoco.MjSpec.from_file(xml)
    # Draw each link as a capsule from its origin to its child's (the model's own are not drawn).
    def walk(body):
        for child in body.bodies:
            p = np.array(child.pos)
            if np.linalg.norm(p) > 1e-6:
                body.add_geom(type=mujoco.mjtGeom.mjGEOM_CAPSULE, fromto=[0, 0, 0, *p], size=[0.04, 0, 0], contype=0, conaffinity=0, rgba=[0.16, 0.40, 0.72, 1])
            walk(child)
    walk(spec.worldbody)
    spec.worldbody.add_geom(type=mujoco.mjtGeom.mjGEOM_PLANE, size=[1.5, 1.5, 0.05], rgba=[0.95, 0.95, 0.95, 1], contype=0, conaffinity=0)
    spec.visual.global_.offwidth = W
    spec.visual.global_.offheight = H
    m = spec.compile()
    d = mujoco.MjData(m)
    r = mujoco.Renderer(m, H, W)
    r.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = 0
    cam = mujoco.MjvCamera()
    cam.lookat[:] = [0.3, 0.0, 0.6]
    cam.distance, cam.azimuth, cam.elevation = 2.6, 135.0, -25.0
    poses = []
    for k in range(16):
        d.qpos[:] = 0.1 * k
        mujoco.mj_forward(m, d)
        poses.append(d.qpos.copy())
    def frame(q):
        d.qpos[:] = q
        mujoco.mj_kinematics(m, d)
        r.update_scene(d, camera=cam)
        r.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = 0
        return r.render()
    for q in poses[:4]:
        frame(q)
    return frame, poses, m


if __name__ == "__main__":
    frame, frames, m = setup(sys.argv[1] if len(sys.argv) > 1 else "puma560.xml")
    samples = []
    for rep in range(int(sys.argv[2]) if len(sys.argv) > 2 else 7):
        t = time.process_time(); w = time.perf_counter()
        for q in frames:
            img = frame(q)
        samples.append(((time.perf_counter() - w) / 16, (time.process_time() - t) / 16))
    wall = sorted(s[0] for s in samples); cpu = sorted(s[1] for s in samples)
    print(f"frame/puma560_720p (MuJoCo {mujoco.__version__} offscreen, {m.vis.quality.offsamples}x MSAA, no shadows) wall median {wall[len(wall)//2]*1e3:.2f} ms [min {wall[0]*1e3:.2f}]  cpu median {cpu[len(cpu)//2]*1e3:.2f} [min {cpu[0]*1e3:.2f}]")
    if len(sys.argv) > 3:
        import PIL.Image
        PIL.Image.fromarray(img).save(sys.argv[3])  # the last frame, to look at
