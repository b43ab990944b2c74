"""MuJoCo's offscreen frame and ours, interleaved round by round (issue 19 item 5).

On this shared 2-core machine the load of other sessions changes within
seconds, and both renderers run on the same Mesa llvmpipe whose worker
threads want both cores, so separate runs of `frame_bench.py` and of our
bench can differ by 1.5x for either side. This driver alternates one round
(the 16 poses, render + read-back) of MuJoCo with one round of each of our
binaries (`renders/examples/frame_time --serve`, e.g. a before and an after
build), and reports per binary the median over rounds of ours / MuJoCo of
the same round (wall clock, and the processes' CPU time of all threads).

    cargo build --release -p renders --example frame_time
    MUJOCO_GL=egl /work/pyvenv/bin/python tools/reference_benches/mujoco/frame_ab.py \\
        [--rounds N] [--backend gl|vulkan] target/release/examples/frame_time [other builds...]
"""
import argparse, os, subprocess, sys, time
import frame_bench
import mujoco

ap = argparse.ArgumentParser()
ap.add_argument("bins", nargs="+", help="frame_time example binaries (ours)")
ap.add_argument("--rounds", type=int, default=15)
ap.add_argument("--backend", default="gl", help="WGPU_BACKEND for ours (gl, vulkan)")
ap.add_argument("--model", default=os.path.join(os.path.dirname(os.path.abspath(__file__)), "puma560.xml"))
a = ap.parse_args()

frame, poses, m = frame_bench.setup(a.model)
env = dict(os.environ, WGPU_BACKEND=a.backend)
procs = []
for b in a.bins:
    p = subprocess.Popen([b, "--serve"], stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True, env=env)
    ready = p.stdout.readline().strip()
    if not ready.startswith("ready"):
        sys.exit(f"{b}: no 'ready' line (got {ready!r})")
    procs.append((b, p, ready[6:]))

def ours(p):
    p.stdin.write("\n"); p.stdin.flush()
    wall, cpu = map(float, p.stdout.readline().split())
    return wall, cpu

def mj():
    t = time.process_time(); w = time.perf_counter()
    for q in poses:
        frame(q)
    return (time.perf_counter() - w) / len(poses) * 1e3, (time.process_time() - t) / len(poses) * 1e3

for _, p, _ in procs:  # one warm-up round each
    ours(p)
mj()
rows = {"mujoco": []} | {b: [] for b, _, _ in procs}
for k in range(a.rounds):
    rows["mujoco"].append(mj())
    for b, p, _ in procs:
        rows[b].append(ours(p))
for _, p, _ in procs:
    p.stdin.close(); p.wait()

med = lambda v: sorted(v)[len(v) // 2]
print(f"# {a.rounds} rounds of 16 frames, 1280x720 4x MSAA; load:{open('/proc/loadavg').read().split()[:3]}")
mjw = [r[0] for r in rows["mujoco"]]; mjc = [r[1] for r in rows["mujoco"]]
print(f"mujoco {mujoco.__version__} (EGL, {m.vis.quality.offsamples}x MSAA, no shadows): wall median {med(mjw):.2f} ms [min {min(mjw):.2f}]  cpu median {med(mjc):.2f}")
for b, _, adapter in procs:
    w = [r[0] for r in rows[b]]; c = [r[1] for r in rows[b]]
    rw = [x / y for x, y in zip(w, mjw)]; rc = [x / y for x, y in zip(c, mjc)]
    print(f"{b} [{adapter}]: wall median {med(w):.2f} ms [min {min(w):.2f}]  cpu median {med(c):.2f}  "
          f"ours/mujoco per round: wall median {med(rw):.3f} [q1 {sorted(rw)[len(rw)//4]:.3f}, q3 {sorted(rw)[3*len(rw)//4]:.3f}]  cpu median {med(rc):.3f}")
