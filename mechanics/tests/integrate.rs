//! §6 fixed-step integrators, energy and friction over the `Dynamics` trait:
//! energy conservation of passive RK4 swings, the power balance
//! d/dt (T + V) = τᵀq̇ with applied torque, the bounded and shrinking energy
//! error of semi-implicit Euler, the orders of RK4 and the explicit midpoint
//! scheme, friction dissipation.

use mechanics::arms::{OneLink, PlanarPp, PlanarRp, PlanarRr};
use mechanics::energy::{kinetic_energy, power, total_energy, EnergyWork, PotentialEnergy};
use mechanics::friction::{friction_torques_into, JointFriction, WithFriction};
use mechanics::integrate::{midpoint_step, rk4_step, rk4_step_with, semi_implicit_euler_step, Integrator, IntegratorWork};
use mechanics::ModelError;

fn energy<D: PotentialEnergy>(model: &D, data: &mut D::Data, w: &mut EnergyWork, q: &[f64], qd: &[f64]) -> f64 {
    total_energy(model, data, w, q, qd).unwrap()
}

/// Integrates with τ = 0 for `t_end` at step `h`; returns (E0, max |E − E0|).
fn passive_energy_drift<D: PotentialEnergy>(
    model: &D,
    scheme: Integrator,
    q0: &[f64],
    qd0: &[f64],
    h: f64,
    t_end: f64,
) -> (f64, f64) {
    let n = model.dof();
    let mut data = model.make_data();
    let mut work = IntegratorWork::new(n);
    let mut ew = EnergyWork::new(n);
    let (mut q, mut qd) = (q0.to_vec(), qd0.to_vec());
    let tau = vec![0.0; n];
    let e0 = energy(model, &mut data, &mut ew, &q, &qd);
    let mut max_err: f64 = 0.0;
    let steps = (t_end / h).round() as usize;
    for _ in 0..steps {
        scheme.step(model, &mut data, &mut work, h, &mut q, &mut qd, &tau).unwrap();
        max_err = max_err.max((energy(model, &mut data, &mut ew, &q, &qd) - e0).abs());
    }
    (e0, max_err)
}

#[test]
fn rk4_passive_swing_conserves_energy_planar_rr() {
    let arm = PlanarRr::default();
    let (e0, err) = passive_energy_drift(&arm, Integrator::Rk4, &[0.3, 0.5], &[0.0, 0.0], 1e-4, 5.0);
    assert!(err / e0.abs() < 1e-8, "relative energy error {:e} (E0 = {e0})", err / e0.abs());
}

#[test]
fn rk4_passive_swing_conserves_energy_planar_rp() {
    // Link 2 slides under gravity while link 1 swings; start with the slide moving inwards.
    let arm = PlanarRp::default();
    let (e0, err) = passive_energy_drift(&arm, Integrator::Rk4, &[0.4, 0.3], &[1.0, -0.2], 1e-4, 5.0);
    assert!(err / e0.abs() < 1e-8, "relative energy error {:e} (E0 = {e0})", err / e0.abs());
}

#[test]
fn rk4_power_balance_holds_with_applied_torque() {
    // d/dt (T + V) = τᵀ q̇ along the trajectory: checked pointwise (central
    // difference of E) and integrated (E(t) − E(0) = ∫ τᵀq̇ dt, Simpson).
    let rr = PlanarRr::default();
    let rp = PlanarRp::default();
    fn check<D: PotentialEnergy>(name: &str, model: &D, q0: [f64; 2]) {
        let mut data = model.make_data();
        let mut work = IntegratorWork::new(2);
        let mut ew = EnergyWork::new(2);
        let tau_law = |t: f64, _: &[f64], qd: &[f64], out: &mut [f64]| {
            out[0] = 3.0 * (2.0 * t).sin() - 0.5 * qd[0];
            out[1] = 1.5 * (3.0 * t).cos();
        };
        let (h, steps) = (1e-4, 20_000);
        let (mut q, mut qd) = (q0.to_vec(), vec![0.0, 0.0]);
        let mut e = Vec::with_capacity(steps + 1);
        let mut p = Vec::with_capacity(steps + 1);
        let mut tau = [0.0; 2];
        for k in 0..=steps {
            let t = k as f64 * h;
            e.push(energy(model, &mut data, &mut ew, &q, &qd));
            tau_law(t, &q, &qd, &mut tau);
            p.push(power(&tau, &qd));
            if k < steps {
                rk4_step_with(model, &mut data, &mut work, t, h, &mut q, &mut qd, tau_law).unwrap();
            }
        }
        let p_max = p.iter().fold(0.0f64, |a, &x| a.max(x.abs()));
        for k in 1..steps {
            let de = (e[k + 1] - e[k - 1]) / (2.0 * h);
            assert!((de - p[k]).abs() < 1e-6 * p_max, "{name}: dE/dt = {de} vs τᵀq̇ = {} at step {k}", p[k]);
        }
        let mut work_in = 0.0;
        for k in (0..steps).step_by(2) {
            work_in += h / 3.0 * (p[k] + 4.0 * p[k + 1] + p[k + 2]);
            let de = e[k + 2] - e[0];
            let scale = e.iter().fold(0.0f64, |a, &x| a.max(x.abs()));
            assert!((de - work_in).abs() < 1e-8 * scale, "{name}: E − E0 = {de} vs ∫P = {work_in}");
        }
    }
    check("planar_rr", &rr, [-1.2, 0.4]);
    check("planar_rp", &rp, [-1.0, 0.3]);
}

/// Max |E − E0| over the run relative to the energy above the hanging rest
/// state, E0 − V(q_rest) (the energy that actually swings between T and V).
fn relative_swing_error<D: PotentialEnergy>(model: &D, q0: &[f64], q_rest: &[f64], h: f64, t_end: f64) -> f64 {
    let (e0, err) = passive_energy_drift(model, Integrator::SemiImplicitEuler, q0, &vec![0.0; q0.len()], h, t_end);
    let v_rest = model.potential_energy_at(&mut model.make_data(), q_rest);
    err / (e0 - v_rest)
}

#[test]
fn semi_implicit_euler_energy_error_bounded_and_shrinking_with_h() {
    // One link (constant M: the scheme is symplectic) and the RR arm swinging
    // about its hanging rest (−π/2, 0), 5 s each; then the RR arm's large,
    // chaotic swing from (0.3, 0.5) over its first second (before trajectories
    // at different h diverge). The error is first order: halving h halves it.
    let one = OneLink::default();
    let rr = PlanarRr::default();
    let hang = -std::f64::consts::FRAC_PI_2;
    type Case<'a> = (&'a str, &'a dyn Fn(f64) -> f64, f64);
    let cases: [Case; 3] = [
        ("one_link", &|h| relative_swing_error(&one, &[0.3], &[hang], h, 5.0), 15.0),
        ("planar_rr small swing", &|h| relative_swing_error(&rr, &[hang + 0.3, 0.2], &[hang, 0.0], h, 5.0), 5.0),
        ("planar_rr large swing", &|h| relative_swing_error(&rr, &[0.3, 0.5], &[hang, 0.0], h, 1.0), 20.0),
    ];
    for (name, rel_err, c) in cases {
        let mut prev = f64::INFINITY;
        for h in [1e-3, 5e-4, 2.5e-4] {
            let rel = rel_err(h);
            assert!(rel < c * h, "{name}: relative energy error {rel:e} at h = {h} exceeds {c}·h");
            assert!(rel < 0.6 * prev, "{name}: error {rel:e} at h = {h} did not shrink from {prev:e}");
            prev = rel;
        }
    }
}

#[test]
fn semi_implicit_euler_energy_error_does_not_grow_over_time() {
    // Symplectic on a constant-M pendulum: the error over the last 20 s is no
    // larger than over the first 5 s (an explicit Euler would grow linearly).
    let one = OneLink::default();
    let h = 1e-3;
    let (_, err_short) = passive_energy_drift(&one, Integrator::SemiImplicitEuler, &[0.3], &[0.0], h, 5.0);
    let (_, err_long) = passive_energy_drift(&one, Integrator::SemiImplicitEuler, &[0.3], &[0.0], h, 25.0);
    assert!(err_long < 1.5 * err_short, "error grew: {err_short:e} over 5 s, {err_long:e} over 25 s");
}

#[test]
fn rk4_is_fourth_order() {
    let arm = PlanarRr::default();
    let run = |h: f64| {
        let mut work = IntegratorWork::new(2);
        let (mut q, mut qd) = ([0.3, 0.5], [1.0, -2.0]);
        for _ in 0..(1.0 / h).round() as usize {
            rk4_step(&arm, &mut (), &mut work, h, &mut q, &mut qd, &[0.5, -0.2]).unwrap();
        }
        (q, qd)
    };
    let reference = run(1e-4);
    let err = |h: f64| {
        let (q, qd) = run(h);
        (0..2).map(|i| (q[i] - reference.0[i]).abs() + (qd[i] - reference.1[i]).abs()).sum::<f64>()
    };
    let (e1, e2) = (err(5e-3), err(2.5e-3));
    let order = (e1 / e2).log2();
    assert!((order - 4.0).abs() < 0.3, "observed order {order} ({e1:e}, {e2:e})");
}

#[test]
fn midpoint_is_second_order_and_follows_its_definition() {
    let arm = PlanarRr::default();
    let tau = [0.5, -0.2];
    let run = |h: f64, scheme: Integrator| {
        let mut work = IntegratorWork::new(2);
        let (mut q, mut qd) = ([0.3, 0.5], [1.0, -2.0]);
        for _ in 0..(1.0 / h).round() as usize {
            scheme.step(&arm, &mut (), &mut work, h, &mut q, &mut qd, &tau).unwrap();
        }
        (q, qd)
    };
    let reference = run(1e-4, Integrator::Rk4);
    let err = |h: f64, scheme: Integrator| {
        let (q, qd) = run(h, scheme);
        (0..2).map(|i| (q[i] - reference.0[i]).abs() + (qd[i] - reference.1[i]).abs()).sum::<f64>()
    };
    let (e1, e2) = (err(5e-3, Integrator::Midpoint), err(2.5e-3, Integrator::Midpoint));
    let order = (e1 / e2).log2();
    assert!((order - 2.0).abs() < 0.2, "observed order {order} ({e1:e}, {e2:e})");
    // Far better than first-order semi-implicit Euler at the same step.
    let euler = err(5e-3, Integrator::SemiImplicitEuler);
    assert!(e1 < 0.1 * euler, "midpoint {e1:e} vs semi-implicit Euler {euler:e}");
    // One step by its definition.
    let (q0, qd0, h) = ([0.3, -0.4], [1.2, 0.3], 1e-2);
    let a0 = arm.forward_dynamics(&q0, &qd0, &tau);
    let (qm, qdm) = ([q0[0] + 0.5 * h * qd0[0], q0[1] + 0.5 * h * qd0[1]], [qd0[0] + 0.5 * h * a0[0], qd0[1] + 0.5 * h * a0[1]]);
    let a1 = arm.forward_dynamics(&qm, &qdm, &tau);
    let (mut q, mut qd) = (q0, qd0);
    midpoint_step(&arm, &mut (), &mut IntegratorWork::new(2), h, &mut q, &mut qd, &tau).unwrap();
    for i in 0..2 {
        assert!((qd[i] - (qd0[i] + h * a1[i])).abs() < 1e-14);
        assert!((q[i] - (q0[i] + h * qdm[i])).abs() < 1e-14);
    }
}

#[test]
fn rk4_constant_torque_matches_closure_and_enum_dispatch() {
    let arm = PlanarRp::default();
    let tau = [0.7, -1.1];
    let mut work = IntegratorWork::new(2);
    let (mut qa, mut qda) = ([0.2, 0.4], [0.5, 0.1]);
    let (mut qb, mut qdb) = (qa, qda);
    let (mut qc, mut qdc) = (qa, qda);
    for k in 0..100 {
        rk4_step(&arm, &mut (), &mut work, 1e-3, &mut qa, &mut qda, &tau).unwrap();
        rk4_step_with(&arm, &mut (), &mut work, k as f64 * 1e-3, 1e-3, &mut qb, &mut qdb, |_, _, _, o: &mut [f64]| {
            o.copy_from_slice(&tau)
        })
        .unwrap();
        Integrator::Rk4.step(&arm, &mut (), &mut work, 1e-3, &mut qc, &mut qdc, &tau).unwrap();
    }
    assert_eq!((qa, qda), (qb, qdb));
    assert_eq!((qa, qda), (qc, qdc));
}

#[test]
fn semi_implicit_euler_step_follows_its_definition() {
    // q̇₁ = q̇₀ + h q̈(q₀, q̇₀, τ), q₁ = q₀ + h q̇₁.
    let arm = PlanarRr::default();
    let (q0, qd0, tau, h) = ([0.3, -0.4], [1.2, 0.3], [2.0, -1.0], 1e-2);
    let qdd = arm.forward_dynamics(&q0, &qd0, &tau);
    let (mut q, mut qd) = (q0, qd0);
    semi_implicit_euler_step(&arm, &mut (), &mut IntegratorWork::new(2), h, &mut q, &mut qd, &tau).unwrap();
    for i in 0..2 {
        let qd1 = qd0[i] + h * qdd[i];
        assert!((qd[i] - qd1).abs() < 1e-14);
        assert!((q[i] - (q0[i] + h * qd1)).abs() < 1e-14);
    }
}

#[test]
fn pp_free_fall_is_exact_under_rk4() {
    // Constant acceleration: RK4 integrates it exactly; link 2 falls with g.
    let arm = PlanarPp::default();
    let mut work = IntegratorWork::new(2);
    let (mut q, mut qd) = ([0.0, 1.0], [0.5, 0.0]);
    for _ in 0..1000 {
        rk4_step(&arm, &mut (), &mut work, 1e-3, &mut q, &mut qd, &[0.0, 0.0]).unwrap();
    }
    assert!((q[0] - 0.5).abs() < 1e-12);
    assert!((q[1] - (1.0 - 0.5 * arm.gravity)).abs() < 1e-12);
    assert!((qd[1] + arm.gravity).abs() < 1e-12);
}

#[test]
fn integrators_reject_wrong_lengths() {
    let arm = PlanarRr::default();
    let mut work = IntegratorWork::new(2);
    let (mut q, mut qd) = (vec![0.0; 2], vec![0.0; 2]);
    let e = rk4_step(&arm, &mut (), &mut work, 1e-3, &mut q, &mut qd, &[0.0]).unwrap_err();
    assert_eq!(e, ModelError::WrongLength { what: "tau", got: 1, expected: 2 });
    let mut q3 = vec![0.0; 3];
    assert!(semi_implicit_euler_step(&arm, &mut (), &mut work, 1e-3, &mut q3, &mut qd, &[0.0; 2]).is_err());
    let mut small = IntegratorWork::new(1);
    assert!(matches!(
        rk4_step(&arm, &mut (), &mut small, 1e-3, &mut q, &mut qd, &[0.0; 2]),
        Err(ModelError::WrongLength { what: "integrator work", .. })
    ));
}

#[test]
fn generic_kinetic_energy_matches_closed_forms_and_power_is_dot_product() {
    let rr = PlanarRr::default();
    let rp = PlanarRp::default();
    let one = OneLink::default();
    let mut w = EnergyWork::new(2);
    let (q, qd) = ([0.4, -0.9], [1.3, -0.7]);
    let t = kinetic_energy(&rr, &mut (), &mut w, &q, &qd).unwrap();
    assert!((t - rr.kinetic_energy(&q, &qd)).abs() < 1e-14);
    let t = kinetic_energy(&rp, &mut (), &mut w, &q, &qd).unwrap();
    assert!((t - rp.kinetic_energy(&q, &qd)).abs() < 1e-14);
    let t = kinetic_energy(&one, &mut (), &mut EnergyWork::new(1), &[0.4], &[1.3]).unwrap();
    assert!((t - one.kinetic_energy(1.3)).abs() < 1e-14);
    let e = total_energy(&rr, &mut (), &mut w, &q, &qd).unwrap();
    assert!((e - rr.kinetic_energy(&q, &qd) - rr.potential_energy(&q)).abs() < 1e-14);
    assert_eq!(power(&[2.0, -3.0], &[0.5, 1.0]), -2.0);
    assert!(kinetic_energy(&rr, &mut (), &mut w, &[0.0], &qd).is_err());
}

#[test]
fn friction_smooth_form_approaches_sign_form_and_opposes_motion() {
    let f = JointFriction::new(0.2, 1.5, 1e-3).unwrap();
    assert_eq!(f.torque_sign(0.0), 0.0);
    assert_eq!(f.torque_sign(2.0), 0.2 * 2.0 + 1.5);
    assert_eq!(f.torque_sign(-2.0), -0.2 * 2.0 - 1.5);
    assert!((f.torque(2.0) - f.torque_sign(2.0)).abs() < 1e-12);
    assert_eq!(f.torque(0.0), 0.0);
    // At |q̇| = v_s the smooth Coulomb term is tanh(1) f_c.
    assert!((f.torque(1e-3) - (0.2e-3 + 1.5 * 1f64.tanh())).abs() < 1e-14);
    for v in [-3.0, -1e-4, 1e-4, 3.0] {
        assert!(f.torque(v) * v > 0.0, "friction must oppose motion (τ_f q̇ > 0)");
    }
    let mut out = [0.0; 2];
    friction_torques_into(&[f, JointFriction::none()], &[1.0, 1.0], &mut out);
    assert_eq!(out, [f.torque(1.0), 0.0]);
    assert!(JointFriction::new(-0.1, 0.0, 1e-3).is_err());
    assert!(JointFriction::new(0.1, 0.0, 0.0).is_err());
}

#[test]
fn friction_dissipates_energy_at_the_rate_of_its_power() {
    // With friction and τ = 0: d/dt (T + V) = −τ_fᵀ q̇ ≤ 0.
    let f = JointFriction::new(0.05, 0.1, 1e-2).unwrap();
    let model = WithFriction::new(PlanarRr::default(), vec![f, f]).unwrap();
    let mut work = IntegratorWork::new(2);
    let mut ew = EnergyWork::new(2);
    let (mut q, mut qd) = ([0.3, 0.5], [0.0, 0.0]);
    let h = 1e-4;
    let mut prev = energy(&model, &mut (), &mut ew, &q, &qd);
    let e0 = prev;
    let mut dissipated = 0.0;
    for k in 0..10_000 {
        let mut tf = [0.0; 2];
        friction_torques_into(&model.friction, &qd, &mut tf);
        let p0 = power(&tf, &qd);
        rk4_step(&model, &mut (), &mut work, h, &mut q, &mut qd, &[0.0, 0.0]).unwrap();
        friction_torques_into(&model.friction, &qd, &mut tf);
        dissipated += 0.5 * h * (p0 + power(&tf, &qd));
        let e = energy(&model, &mut (), &mut ew, &q, &qd);
        assert!(e <= prev + 1e-12, "energy rose at step {k}: {prev} -> {e}");
        prev = e;
    }
    assert!(e0 - prev > 0.05 * e0.abs(), "friction removed too little energy");
    // Trapezoid over 1 s at 1e-4: agreement to 1e-5 of the energy scale.
    assert!(((e0 - prev) - dissipated).abs() < 1e-5 * e0.abs(), "ΔE = {} vs ∫τ_f q̇ = {dissipated}", e0 - prev);
    assert!(WithFriction::new(PlanarRr::default(), vec![f]).is_err());
}
