// MuJoCo reference bench: one 1 kHz control tick of the (adjusted) Puma 560,
// the analogue of `cargo bench -p sim --bench step` (sim/benches/step.rs,
// sim/tests/common/puma.rs).
//
//   step_ct/puma560_free   mj_step1; computed torque from MuJoCo's own M(q)
//                          and bias of that step: τ = M (q̈r + Kp e + Kd ė) + c(q, q̇),
//                          Kp = 400, Kd = 40 (critically damped ω = 20 rad/s),
//                          reference qn + 0.2 sin(2t) on every joint; mj_step2.
//   step_ct/puma560_wall   the same with the reference held at qn and a 20 N push
//                          along +x added as Jᵀ f (J = mj_jacSite at the hand),
//                          the hand ball pressing the box wall (puma560_wall.xml).
//   step_engine/...        plain mj_step with the torque of the last CT tick held.
// Not modelled here (they are in our step_ct): encoders, the noisy force sensor,
// the actuator bank. Euler integrator, dt = 1 ms, 1 step per tick; the models
// (gen_models.py) carry the rig's collision geometry: 2 cm link capsules, the
// hand ball, the wall.
//
// usage: mj_bench MODEL_DIR [samples] [steps_per_sample]
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <mujoco/mujoco.h>

static const double QN[6] = {0.0, M_PI / 4, -M_PI, 0.0, M_PI / 4, 0.0};
static const double KP = 400.0, KD = 40.0;

typedef struct {
  mjModel *m;
  mjData *d;
  int wall, site;
  long k;
  double tau[6], push;
  double *jacp;
} Rig;

static double now_ns(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return ts.tv_sec * 1e9 + ts.tv_nsec;
}

static void load(Rig *r, const char *dir, int wall) {
  char path[4096], err[1000] = "";
  snprintf(path, sizeof path, "%s/%s", dir, wall ? "puma560_wall.xml" : "puma560.xml");
  r->m = mj_loadXML(path, NULL, err, sizeof err);
  if (!r->m) {
    fprintf(stderr, "%s: %s\n", path, err);
    exit(2);
  }
  r->d = mj_makeData(r->m);
  for (int i = 0; i < 6; ++i) r->d->qpos[i] = QN[i];
  r->wall = wall;
  r->push = wall ? 20.0 : 0.0;
  r->k = 0;
  r->site = mj_name2id(r->m, mjOBJ_SITE, "hand");
  r->jacp = (double *)calloc(3 * r->m->nv, sizeof(double));
  memset(r->tau, 0, sizeof r->tau);
  mj_forward(r->m, r->d);
}

// one control tick: step1, CT torque (+ Jᵀ f), step2
static void tick(Rig *r) {
  const mjModel *m = r->m;
  mjData *d = r->d;
  const double t = r->k * 1e-3;
  r->k++;
  const double s = sin(2 * t), c = cos(2 * t), a = r->push > 0 ? 0.0 : 0.2;
  mj_step1(m, d);  // kinematics, M(q), bias c(q, q̇) at the current state
  double v[6], Mv[6];
  for (int i = 0; i < 6; ++i) {
    const double qr = QN[i] + a * s, qdr = 2 * a * c, qddr = -4 * a * s;
    v[i] = qddr + KP * (qr - d->qpos[i]) + KD * (qdr - d->qvel[i]);
  }
  mj_mulM(m, d, Mv, v);
  for (int i = 0; i < 6; ++i) r->tau[i] = Mv[i] + d->qfrc_bias[i];
  if (r->push > 0) {
    mj_jacSite(m, d, r->jacp, NULL, r->site);
    for (int i = 0; i < 6; ++i) r->tau[i] += r->jacp[i] * r->push;  // row 0 (x) of the 3×nv jacp
  }
  for (int i = 0; i < 6; ++i) d->qfrc_applied[i] = r->tau[i];
  mj_step2(m, d);
}

static double cpu_ns(void) {
  struct timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec * 1e9 + ts.tv_nsec;
}

static int cmp(const void *a, const void *b) {
  double x = *(const double *)a, y = *(const double *)b;
  return (x > y) - (x < y);
}

// s: wall ns/step per sample, c: thread-CPU ns/step per sample (both sorted here)
static void report(const char *id, double *s, double *c, int n) {
  qsort(s, n, sizeof(double), cmp);
  qsort(c, n, sizeof(double), cmp);
  double med = n % 2 ? s[n / 2] : 0.5 * (s[n / 2 - 1] + s[n / 2]);
  double cmed = n % 2 ? c[n / 2] : 0.5 * (c[n / 2 - 1] + c[n / 2]);
  printf("%-26s wall median %7.3f us/step (%7.0f steps/s) [min %7.3f, max %7.3f]   cpu median %7.3f [min %7.3f]  (%d samples)\n",
         id, med / 1e3, 1e9 / med, s[0] / 1e3, s[n - 1] / 1e3, cmed / 1e3, c[0] / 1e3, n);
  fflush(stdout);
}

static void state_note(Rig *r) {
  double err = 0, fn = 0;
  for (int i = 0; i < 6; ++i) err = fmax(err, fabs(r->d->qpos[i] - QN[i]));
  for (int i = 0; i < r->d->ncon; ++i) {
    double f6[6];
    mj_contactForce(r->m, r->d, i, f6);
    fn += f6[0];
  }
  printf("    after %ld ticks: ncon %d, contact normal force %.3f N, max |q - qn| %.4f rad, hand x %.5f m\n", r->k,
         r->d->ncon, fn, err, r->d->site_xpos[3 * r->site]);
}

int main(int argc, char **argv) {
  const char *dir = argc > 1 ? argv[1] : ".";
  const int samples = argc > 2 ? atoi(argv[2]) : 15;
  const int steps = argc > 3 ? atoi(argv[3]) : 20000;
  printf("MuJoCo %s, %d samples of %d steps per id\n", mj_versionString(), samples, steps);
  double *s = (double *)malloc(sizeof(double) * samples), *cs = (double *)malloc(sizeof(double) * samples);
  const char *names[2] = {"puma560_free", "puma560_wall"};
  for (int w = 0; w < 2; ++w) {
    Rig r;
    load(&r, dir, w);
    for (int i = 0; i < 300; ++i) tick(&r);
    for (int k = 0; k < samples; ++k) {
      double c0 = cpu_ns(), t0 = now_ns();
      for (int i = 0; i < steps; ++i) tick(&r);
      s[k] = (now_ns() - t0) / steps;
      cs[k] = (cpu_ns() - c0) / steps;
    }
    char id[64];
    snprintf(id, sizeof id, "step_ct/%s", names[w]);
    report(id, s, cs, samples);
    state_note(&r);
    mj_deleteData(r.d);
    mj_deleteModel(r.m);
    free(r.jacp);
  }
  // Bare engine: mj_step with the last CT torque held. Held torque lets the arm
  // drift (and, left alone for seconds, spin up until MuJoCo resets an unstable
  // state), so every sample restarts from the post-warm-up state and runs only
  // engine_steps (1 s of simulated time by default).
  const int engine_steps = steps < 1000 ? steps : 1000;
  for (int w = 0; w < 2; ++w) {
    Rig r;
    load(&r, dir, w);
    for (int i = 0; i < 300; ++i) tick(&r);
    for (int i = 0; i < 6; ++i) r.d->qfrc_applied[i] = r.tau[i];
    mjData *snap = mj_copyData(NULL, r.m, r.d);
    long contact_steps = 0, total = 0;
    const int reps = samples * (steps / engine_steps > 0 ? steps / engine_steps : 1);
    double *e = (double *)malloc(sizeof(double) * reps), *ec = (double *)malloc(sizeof(double) * reps);
    for (int k = 0; k < reps; ++k) {
      mj_copyData(r.d, r.m, snap);
      double c0 = cpu_ns(), t0 = now_ns();
      for (int i = 0; i < engine_steps; ++i) {
        mj_step(r.m, r.d);
        contact_steps += r.d->ncon > 0;
      }
      e[k] = (now_ns() - t0) / engine_steps;
      ec[k] = (cpu_ns() - c0) / engine_steps;
      total += engine_steps;
    }
    char id[64];
    snprintf(id, sizeof id, "step_engine/%s", names[w]);
    report(id, e, ec, reps);
    printf("    %d-step samples from the post-warm-up state; steps with a contact: %.1f %%\n", engine_steps,
           100.0 * contact_steps / total);
    free(e);
    free(ec);
    mj_deleteData(snap);
    mj_deleteData(r.d);
    mj_deleteModel(r.m);
    free(r.jacp);
  }
  free(s);
  free(cs);
  return 0;
}
