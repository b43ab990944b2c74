//! Times the same calls as `cargo bench -p mechanics --bench dynamics`,
//! `--bench kinematics` and `cargo bench -p sim --bench step` (same ids, same
//! states), but like the reference benches: `reps` samples of many calls, wall
//! clock and this thread's CPU time (CLOCK_THREAD_CPUTIME_ID), median / min / max.
//! usage: mechlab-ref-ours [reps] [filter]   (filter: only the ids containing it;
//! a trailing `$` asks for the id itself, e.g. `step_ct/puma560_free$`)

use std::hint::black_box;
use std::time::Instant;

use mechanics::chain::builtins::{panda, puma560, PANDA_QR, PUMA560_QN};
use mechanics::chain::{Data, Model};
use mechanics::dynamics::aba::aba;
use mechanics::dynamics::crba::crba;
use mechanics::dynamics::data::DynamicsData;
use mechanics::dynamics::rnea::rnea;
use mechanics::dynamics::{forward_dynamics, ForwardDynamicsWork};
use mechanics::kinematics::{fk_all, fk_hand, jacobian};
use nalgebra::DMatrix;

#[path = "../../../../sim/tests/common/puma.rs"]
#[allow(dead_code)]
mod puma;

fn thread_cpu_ns() -> f64 {
    #[repr(C)]
    struct Timespec {
        sec: i64,
        nsec: i64,
    }
    extern "C" {
        fn clock_gettime(clk: i32, ts: *mut Timespec) -> i32;
    }
    const CLOCK_THREAD_CPUTIME_ID: i32 = 3;
    let mut ts = Timespec { sec: 0, nsec: 0 };
    unsafe { clock_gettime(CLOCK_THREAD_CPUTIME_ID, &mut ts) };
    ts.sec as f64 * 1e9 + ts.nsec as f64
}

fn state(model: &Model) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let mut s: u64 = 0x2545_F491_4F6C_DD1D;
    let mut u = move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64
    };
    let q = model.joints().iter().map(|j| j.limits.lower + (j.limits.upper - j.limits.lower) * u()).collect();
    let n = model.dof();
    let qd = (0..n).map(|_| 2.0 * u() - 1.0).collect();
    let qdd = (0..n).map(|_| 2.0 * u() - 1.0).collect();
    (q, qd, qdd)
}

fn med(v: &[f64]) -> f64 {
    let n = v.len();
    if n % 2 == 1 { v[n / 2] } else { 0.5 * (v[n / 2 - 1] + v[n / 2]) }
}

/// Whether the command line's filter selects `id` (no filter: every id).
fn selected(id: &str) -> bool {
    match std::env::args().nth(2) {
        None => true,
        Some(f) => match f.strip_suffix('$') {
            Some(exact) => id == exact,
            None => id.contains(f.as_str()),
        },
    }
}

/// `reps` samples of `iters` calls; prints ns per call (or µs for `us`).
fn time(id: &str, iters: usize, reps: usize, us: bool, mut f: impl FnMut()) {
    time_from(id, iters, reps, us, || (), |_| f());
}

/// [`time`] with every sample (and the warm-up) starting from a fresh `start()` state, untimed.
fn time_from<S>(id: &str, iters: usize, reps: usize, us: bool, mut start: impl FnMut() -> S, mut f: impl FnMut(&mut S)) {
    if !selected(id) {
        return;
    }
    let mut state = start();
    for _ in 0..iters / 4 + 1 {
        f(&mut state);
    }
    let (mut w, mut c) = (Vec::new(), Vec::new());
    for _ in 0..reps {
        let mut state = start();
        let c0 = thread_cpu_ns();
        let t0 = Instant::now();
        for _ in 0..iters {
            f(&mut state);
        }
        let dt = t0.elapsed().as_nanos() as f64;
        let dc = thread_cpu_ns() - c0;
        w.push(dt / iters as f64);
        c.push(dc / iters as f64);
    }
    w.sort_by(f64::total_cmp);
    c.sort_by(f64::total_cmp);
    let k = if us { 1e-3 } else { 1.0 };
    let unit = if us { "us" } else { "ns" };
    println!(
        "{id:<30} wall median {:9.3} {unit} [min {:9.3}, max {:9.3}]   cpu median {:9.3} [min {:9.3}]  ({reps} samples)",
        med(&w) * k,
        w[0] * k,
        w[reps - 1] * k,
        med(&c) * k,
        c[0] * k
    );
}

fn main() {
    let reps: usize = std::env::args().nth(1).and_then(|s| s.parse().ok()).unwrap_or(15);
    let it = 200_000;
    let arms = [("puma560", puma560(), PUMA560_QN.to_vec()), ("panda", panda(), PANDA_QR.to_vec())];
    for (name, m, qn) in &arms {
        let n = m.dof();
        let (q, qd, qdd) = state(m);
        let mut data = DynamicsData::new(m);
        let mut tau = vec![0.0; n];
        time(&format!("rnea/{name}"), it, reps, false, || {
            rnea(m, &mut data, black_box(&q), black_box(&qd), black_box(&qdd), &mut tau).unwrap();
            black_box(&tau);
        });
        let mut mm = DMatrix::zeros(n, n);
        time(&format!("crba/{name}"), it, reps, false, || {
            crba(m, &mut data, black_box(&q), &mut mm).unwrap();
            black_box(&mm);
        });
        rnea(m, &mut data, &q, &qd, &qdd, &mut tau).unwrap();
        let mut out = vec![0.0; n];
        time(&format!("aba/{name}"), it, reps, false, || {
            aba(m, &mut data, black_box(&q), black_box(&qd), black_box(&tau), &mut out).unwrap();
            black_box(&out);
        });
        let mut work = ForwardDynamicsWork::new(n);
        time(&format!("minv_cholesky/{name}"), it, reps, false, || {
            forward_dynamics(m, &mut data, &mut work, black_box(&q), black_box(&qd), black_box(&tau), &mut out).unwrap();
            black_box(&out);
        });
        time(&format!("fk/{name}"), it, reps, false, || {
            black_box(fk_hand(black_box(m), black_box(qn)).unwrap());
        });
        let mut kd = Data::new(m);
        time(&format!("fk_all/{name}"), it, reps, false, || {
            fk_all(black_box(m), &mut kd, black_box(qn)).unwrap();
            black_box(&kd.hand);
        });
        time(&format!("jacobian/{name}"), it, reps, false, || {
            black_box(jacobian(black_box(m), &mut kd, black_box(qn)).unwrap());
        });
    }
    for (name, wall, integrator) in puma::STEP_CT_CASES {
        let id = format!("step_ct/{name}");
        if !selected(&id) {
            continue;
        }
        let mut p = puma::puma_ct_warm(wall, integrator);
        time(&id, 5000, reps, true, || p.tick());
    }
    // The bare engine step under the last tick's torque, held: each 1000-step sample starts again
    // from the state after 300 ticks (as MuJoCo's mj_bench does), since with the torque held the
    // arm drifts and speeds up until an explicit scheme diverges (after ≈ 7 s here).
    for (id, wall) in [("step_engine/puma560_free", false), ("step_engine/puma560_wall", true)] {
        let start = || {
            let p = puma::puma_ct_warm(wall, sim::Integrator::default());
            let tau = p.tau.clone();
            (p, tau)
        };
        time_from(id, 1000, reps, true, start, |(p, tau)| p.rig.world.step(tau).unwrap());
    }
}
