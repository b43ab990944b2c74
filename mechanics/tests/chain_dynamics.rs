//! §6 dynamics of any serial chain — recursive Newton–Euler, M(q) by the
//! unit-vector method and by CRBA, the Coriolis matrix, ABA and Cholesky
//! forward dynamics, potential energy, friction — against the Lagrange closed
//! forms of `mechanics::arms`, a numerical Euler–Lagrange derivation built
//! only from the chain's FK/Jacobians, statics, and energy conservation.

mod common;

use common::{random_q, Rng};
use mechanics::arms::{OneLink, PlanarPp, PlanarRp, PlanarRr};
use mechanics::chain::builtins::{
    one_link_with, panda, planar_pp_with, planar_rp_with, planar_rr_from, puma560, LinkParams, PUMA560_QN,
};
use mechanics::chain::{Friction, Inertial, Joint, JointKind, Model, Placement};
use mechanics::dynamics::aba::{aba, aba_with};
use mechanics::dynamics::coriolis::coriolis_matrix;
use mechanics::dynamics::crba::crba;
use mechanics::dynamics::data::{DynamicsData, ExternalLoads};
use mechanics::energy::{potential_energy, total_energy, EnergyWork, PotentialEnergy};
use mechanics::dynamics::rnea::{
    bias_torques, coriolis_centrifugal_torques, gravity_term, mass_matrix_unit_vector, rnea, rnea_with,
};
use mechanics::dynamics::{forward_dynamics, Dynamics, ForwardDynamicsWork};
use mechanics::error::ModelError;
use mechanics::friction::{friction_torques, with_joint_friction, JointFriction};
use mechanics::integrate::{rk4_step, IntegratorWork};
use mechanics::kinematics::fk_all;
use mechanics::kinematics::jacobian::{jacobian, point_jacobian};
use mechanics::statics::hand_wrench_torques;
use mechanics::transforms::{rot_from_rpy, Rpy, Transform};
use nalgebra::{DMatrix, DVector, Matrix3, Matrix6xX, Vector3, Vector6};

fn rel(a: &[f64], b: &[f64], scale: f64) -> f64 {
    let d: f64 = a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum::<f64>().sqrt();
    d / scale.max(1e-300)
}

fn norm(a: &[f64]) -> f64 {
    a.iter().map(|x| x * x).sum::<f64>().sqrt()
}

fn rand_vec(rng: &mut Rng, n: usize, lo: f64, hi: f64) -> Vec<f64> {
    (0..n).map(|_| rng.range(lo, hi)).collect()
}

/// RNEA, unit-vector M, CRBA M, g, h and C q̇ of `chain` equal the closed
/// forms of `arm` at (q, q̇, q̈), relative 1e-12.
fn check_against_closed_form<D: Dynamics>(arm: &D, chain: &Model, q: &[f64], qd: &[f64], qdd: &[f64], what: &str) {
    let n = 2.min(chain.dof());
    assert_eq!(arm.dof(), n);
    let mut ad = arm.make_data();
    let mut m_ref = DMatrix::zeros(n, n);
    arm.mass_matrix_into(&mut ad, q, &mut m_ref);
    let mut hg_ref = DVector::zeros(n);
    arm.bias_into(&mut ad, q, qd, &mut hg_ref);
    let mut g_ref = DVector::zeros(n);
    arm.bias_into(&mut ad, q, &vec![0.0; n], &mut g_ref);
    let h_ref = &hg_ref - &g_ref;
    let tau_ref = &m_ref * DVector::from_column_slice(qdd) + &hg_ref;

    let mut data = DynamicsData::new(chain);
    let mut tau = vec![0.0; n];
    rnea(chain, &mut data, q, qd, qdd, &mut tau).unwrap();
    let e = rel(&tau, tau_ref.as_slice(), tau_ref.norm());
    assert!(e < 1e-12, "{what}: RNEA vs Lagrange rel {e:e}: {tau:?} vs {tau_ref}");

    let mut m_uv = DMatrix::zeros(n, n);
    mass_matrix_unit_vector(chain, &mut data, q, &mut m_uv).unwrap();
    let e = (&m_uv - &m_ref).norm() / m_ref.norm();
    assert!(e < 1e-12, "{what}: unit-vector M vs Lagrange rel {e:e}");
    let mut m_crba = DMatrix::zeros(n, n);
    crba(chain, &mut data, q, &mut m_crba).unwrap();
    let e = (&m_crba - &m_ref).norm() / m_ref.norm();
    assert!(e < 1e-12, "{what}: CRBA M vs Lagrange rel {e:e}");

    let mut g = vec![0.0; n];
    gravity_term(chain, &mut data, q, &mut g).unwrap();
    let e = rel(&g, g_ref.as_slice(), g_ref.norm().max(1e-12 * tau_ref.norm()));
    assert!(e < 1e-12, "{what}: g vs Lagrange rel {e:e}");

    // h may vanish identically (PP, one link): scale by ‖M‖ ‖q̇‖².
    let h_scale = m_ref.norm() * norm(qd).powi(2);
    let mut h = vec![0.0; n];
    coriolis_centrifugal_torques(chain, &mut data, q, qd, &mut h).unwrap();
    let e = rel(&h, h_ref.as_slice(), h_scale);
    assert!(e < 1e-12, "{what}: h vs Lagrange rel {e:e}");
    let mut c = DMatrix::zeros(n, n);
    coriolis_matrix(chain, &mut data, q, qd, &mut c).unwrap();
    let cqd = &c * DVector::from_column_slice(qd);
    let e = rel(cqd.as_slice(), h_ref.as_slice(), h_scale);
    assert!(e < 1e-12, "{what}: C q̇ vs Lagrange h rel {e:e}");
}

#[test]
fn rnea_and_both_mass_matrices_match_lagrange_one_link() {
    let mut rng = Rng(11);
    for _ in 0..20 {
        let arm = OneLink::new(OneLink {
            l: rng.range(0.2, 1.5),
            m: rng.range(0.1, 5.0),
            lg: rng.range(0.05, 0.8),
            ig: rng.range(0.001, 0.5),
            gravity: rng.range(0.0, 12.0),
        })
        .unwrap();
        let link = LinkParams { length: arm.l, mass: arm.m, lg: arm.lg, inertia: arm.ig };
        let chain = one_link_with(link, Vector3::new(0.0, -arm.gravity, 0.0)).unwrap();
        let (q, qd, qdd) = (rand_vec(&mut rng, 1, -3.0, 3.0), rand_vec(&mut rng, 1, -3.0, 3.0), rand_vec(&mut rng, 1, -5.0, 5.0));
        check_one_dof(&arm, &chain, &q, &qd, &qdd);
    }
}

/// `one_link` is 1-DOF: the same checks as [`check_against_closed_form`] for n = 1.
fn check_one_dof(arm: &OneLink, chain: &Model, q: &[f64], qd: &[f64], qdd: &[f64]) {
    let m_ref = arm.mass_matrix();
    let tau_ref = m_ref * qdd[0] + arm.coriolis_centrifugal(q[0], qd[0]) + arm.gravity_torque(q[0]);
    let mut data = DynamicsData::new(chain);
    let mut tau = [0.0];
    rnea(chain, &mut data, q, qd, qdd, &mut tau).unwrap();
    assert!((tau[0] - tau_ref).abs() < 1e-12 * tau_ref.abs(), "RNEA {} vs {tau_ref}", tau[0]);
    let mut m = DMatrix::zeros(1, 1);
    mass_matrix_unit_vector(chain, &mut data, q, &mut m).unwrap();
    assert!((m[(0, 0)] - m_ref).abs() < 1e-12 * m_ref);
    crba(chain, &mut data, q, &mut m).unwrap();
    assert!((m[(0, 0)] - m_ref).abs() < 1e-12 * m_ref);
    let mut g = [0.0];
    gravity_term(chain, &mut data, q, &mut g).unwrap();
    let g_ref = arm.gravity_torque(q[0]);
    assert!((g[0] - g_ref).abs() <= 1e-12 * tau_ref.abs().max(g_ref.abs()));
}

#[test]
fn rnea_and_both_mass_matrices_match_lagrange_planar_pp() {
    let mut rng = Rng(12);
    for _ in 0..20 {
        let arm = PlanarPp::new(PlanarPp { m1: rng.range(0.1, 5.0), m2: rng.range(0.1, 5.0), gravity: rng.range(0.5, 12.0) }).unwrap();
        let chain = planar_pp_with(arm.m1, arm.m2, Vector3::new(0.0, -arm.gravity, 0.0)).unwrap();
        let (q, qd, qdd) = (rand_vec(&mut rng, 2, -1.0, 1.0), rand_vec(&mut rng, 2, -2.0, 2.0), rand_vec(&mut rng, 2, -5.0, 5.0));
        check_against_closed_form(&arm, &chain, &q, &qd, &qdd, "planar_pp");
    }
}

#[test]
fn rnea_and_both_mass_matrices_match_lagrange_planar_rp() {
    let mut rng = Rng(13);
    for _ in 0..20 {
        let arm = PlanarRp::new(PlanarRp {
            m1: rng.range(0.1, 5.0),
            m2: rng.range(0.1, 5.0),
            lg1: rng.range(0.05, 0.6),
            i1: rng.range(0.001, 0.3),
            i2: rng.range(0.001, 0.3),
            lh: 0.0,
            gravity: rng.range(0.5, 12.0),
        })
        .unwrap();
        let link1 = LinkParams { length: 1.0, mass: arm.m1, lg: arm.lg1, inertia: arm.i1 };
        let chain = planar_rp_with(link1, arm.m2, arm.i2, Vector3::new(0.0, -arm.gravity, 0.0)).unwrap();
        let q = vec![rng.range(-3.0, 3.0), rng.range(0.1, 1.0)];
        let (qd, qdd) = (rand_vec(&mut rng, 2, -2.0, 2.0), rand_vec(&mut rng, 2, -5.0, 5.0));
        check_against_closed_form(&arm, &chain, &q, &qd, &qdd, "planar_rp");
        // The closed-form Christoffel matrix itself.
        let mut data = DynamicsData::new(&chain);
        let mut c = DMatrix::zeros(2, 2);
        coriolis_matrix(&chain, &mut data, &q, &qd, &mut c).unwrap();
        let c_ref = arm.coriolis_matrix(&[q[0], q[1]], &[qd[0], qd[1]]);
        let e = (c.fixed_view::<2, 2>(0, 0) - c_ref).norm() / (c_ref.norm() + 1e-300);
        assert!(e < 1e-12, "planar_rp C vs Christoffel closed form rel {e:e}");
    }
}

#[test]
fn rnea_and_both_mass_matrices_match_lagrange_planar_rr() {
    let mut rng = Rng(14);
    for _ in 0..20 {
        let (l1, l2) = (rng.range(0.2, 1.2), rng.range(0.2, 1.2));
        let arm = PlanarRr::new(PlanarRr {
            l1,
            l2,
            m1: rng.range(0.1, 5.0),
            m2: rng.range(0.1, 5.0),
            lg1: rng.range(0.05, l1),
            lg2: rng.range(0.05, l2),
            i1: rng.range(0.001, 0.3),
            i2: rng.range(0.001, 0.3),
            gravity: rng.range(0.5, 12.0),
        })
        .unwrap();
        let chain = planar_rr_from(&arm);
        let (q, qd, qdd) = (rand_vec(&mut rng, 2, -3.0, 3.0), rand_vec(&mut rng, 2, -2.0, 2.0), rand_vec(&mut rng, 2, -5.0, 5.0));
        check_against_closed_form(&arm, &chain, &q, &qd, &qdd, "planar_rr");
    }
}

fn spatial_arms() -> Vec<Model> {
    vec![puma560(), panda()]
}

#[test]
fn unit_vector_mass_matrix_equals_crba_and_is_symmetric_positive_definite() {
    let mut rng = Rng(21);
    for model in spatial_arms() {
        let n = model.dof();
        let mut data = DynamicsData::new(&model);
        for _ in 0..20 {
            let q = random_q(&model, &mut rng);
            let (mut a, mut b) = (DMatrix::zeros(n, n), DMatrix::zeros(n, n));
            mass_matrix_unit_vector(&model, &mut data, &q, &mut a).unwrap();
            crba(&model, &mut data, &q, &mut b).unwrap();
            let e = (&a - &b).norm() / b.norm();
            assert!(e < 1e-12, "{}: unit-vector M vs CRBA rel {e:e}", model.name());
            assert!((&a - a.transpose()).norm() < 1e-14 * a.norm(), "{}: unit-vector M not symmetric", model.name());
            assert_eq!(b, b.transpose(), "{}: CRBA M not exactly symmetric", model.name());
            let eig = b.clone().symmetric_eigenvalues();
            assert!(eig.min() > 0.0, "{}: M not positive definite, eigenvalues {eig}", model.name());
        }
    }
}

#[test]
fn aba_inverts_rnea_and_cholesky_fd_equals_aba_puma560_panda() {
    let mut rng = Rng(22);
    for model in spatial_arms() {
        let n = model.dof();
        let mut data = model.make_data();
        let mut work = ForwardDynamicsWork::new(n);
        for _ in 0..20 {
            let q = random_q(&model, &mut rng);
            let qd = rand_vec(&mut rng, n, -2.0, 2.0);
            let qdd = rand_vec(&mut rng, n, -5.0, 5.0);
            let mut tau = vec![0.0; n];
            rnea(&model, &mut data, &q, &qd, &qdd, &mut tau).unwrap();
            let mut qdd_aba = vec![0.0; n];
            aba(&model, &mut data, &q, &qd, &tau, &mut qdd_aba).unwrap();
            let e = rel(&qdd_aba, &qdd, norm(&qdd));
            assert!(e < 1e-10, "{}: ABA(RNEA(q̈)) vs q̈ rel {e:e}", model.name());
            let mut qdd_chol = vec![0.0; n];
            forward_dynamics(&model, &mut data, &mut work, &q, &qd, &tau, &mut qdd_chol).unwrap();
            let e = rel(&qdd_chol, &qdd_aba, norm(&qdd_aba));
            assert!(e < 1e-10, "{}: Cholesky FD vs ABA rel {e:e}", model.name());
        }
    }
}

/// A random 4-DOF chain mixing revolute and prismatic joints and all three
/// placements, with a rotated base, a tool and tilted gravity.
fn random_mixed_chain(rng: &mut Rng) -> Model {
    let inertial = |rng: &mut Rng| {
        let a = Matrix3::from_fn(|_, _| rng.range(-0.3, 0.3));
        let inertia = a * a.transpose() + Matrix3::identity() * 0.01;
        Inertial::new(rng.range(0.5, 4.0), Vector3::new(rng.range(-0.2, 0.2), rng.range(-0.2, 0.2), rng.range(-0.2, 0.2)), inertia)
    };
    let pose = |rng: &mut Rng| {
        Transform::new(
            rot_from_rpy(Rpy::new(rng.range(-3.0, 3.0), rng.range(-1.5, 1.5), rng.range(-3.0, 3.0))),
            Vector3::new(rng.range(-0.3, 0.3), rng.range(-0.3, 0.3), rng.range(-0.3, 0.3)),
        )
    };
    let axis = Vector3::new(rng.range(-1.0, 1.0), rng.range(-1.0, 1.0), rng.range(-1.0, 1.0));
    let axis2 = Vector3::new(rng.range(-1.0, 1.0), rng.range(-1.0, 1.0), rng.range(-1.0, 1.0));
    let j1 = Joint::revolute("r1", Placement::standard_dh(rng.range(-0.4, 0.4), rng.range(-3.0, 3.0), rng.range(-0.4, 0.4), rng.range(-3.0, 3.0)))
        .with_offset(rng.range(-1.0, 1.0))
        .with_inertial(inertial(rng));
    let j2 = Joint::prismatic("p2", Placement::modified_dh(rng.range(-0.4, 0.4), rng.range(-3.0, 3.0), rng.range(-0.4, 0.4), rng.range(-3.0, 3.0)))
        .with_offset(rng.range(-0.2, 0.2))
        .with_inertial(inertial(rng));
    let j3 = Joint::revolute("r3", Placement::origin_axis(pose(rng), axis)).with_offset(rng.range(-1.0, 1.0)).with_inertial(inertial(rng));
    let j4 = Joint::prismatic("p4", Placement::origin_axis(pose(rng), axis2)).with_offset(rng.range(-0.2, 0.2)).with_inertial(inertial(rng));
    let g = Vector3::new(rng.range(-3.0, 3.0), rng.range(-3.0, 3.0), -9.81);
    Model::builder("mixed4").base(pose(rng)).tool(pose(rng)).gravity(g).joint(j1).joint(j2).joint(j3).joint(j4).build().unwrap()
}

/// Lagrangian L = T − V of a chain built only from its FK and point
/// Jacobians: T = Σ ½ m |v_c|² + ½ ωᵀ (R I Rᵀ) ω, V = −Σ m gᵀ p_c.
fn lagrangian(model: &Model, q: &[f64], qd: &[f64]) -> f64 {
    let mut kin = model.create_data();
    fk_all(model, &mut kin, q).unwrap();
    let n = model.dof();
    let mut jac = Matrix6xX::zeros(n);
    let qdv = DVector::from_column_slice(qd);
    let mut l = 0.0;
    for (k, joint) in model.joints().iter().enumerate() {
        let inert = &joint.inertial;
        point_jacobian(model, &kin, k + 1, &inert.com, &mut jac).unwrap();
        let tw = &jac * &qdv;
        let v = tw.fixed_rows::<3>(0).into_owned();
        let w = tw.fixed_rows::<3>(3).into_owned();
        let r = kin.frames[k + 1].rot;
        let iw = r * inert.inertia * r.transpose();
        let pc = kin.frames[k + 1].transform_point(&inert.com);
        l += 0.5 * inert.mass * v.dot(&v) + 0.5 * w.dot(&(iw * w)) + inert.mass * model.gravity().dot(&pc);
    }
    l
}

#[test]
fn rnea_matches_numerical_euler_lagrange_random_mixed_4dof_chain() {
    let mut rng = Rng(31);
    for _ in 0..5 {
        let model = random_mixed_chain(&mut rng);
        let n = model.dof();
        let q = rand_vec(&mut rng, n, -1.0, 1.0);
        let qd = rand_vec(&mut rng, n, -1.5, 1.5);
        let qdd = rand_vec(&mut rng, n, -3.0, 3.0);
        // ∂L/∂q̇ by central differences in q̇ (exact up to rounding: L is quadratic in q̇).
        let dl_dqd = |q: &[f64], qd: &[f64]| -> Vec<f64> {
            let d = 1e-3;
            (0..n)
                .map(|i| {
                    let (mut p, mut m) = (qd.to_vec(), qd.to_vec());
                    p[i] += d;
                    m[i] -= d;
                    (lagrangian(&model, q, &p) - lagrangian(&model, q, &m)) / (2.0 * d)
                })
                .collect()
        };
        // d/dt along q(t) = q + q̇t + ½q̈t², q̇(t) = q̇ + q̈t, by central differences in t.
        let eps = 1e-4;
        let at = |t: f64| -> (Vec<f64>, Vec<f64>) {
            ((0..n).map(|i| q[i] + qd[i] * t + 0.5 * qdd[i] * t * t).collect(), (0..n).map(|i| qd[i] + qdd[i] * t).collect())
        };
        let (qp, qdp) = at(eps);
        let (qm, qdm) = at(-eps);
        let (pp, pm) = (dl_dqd(&qp, &qdp), dl_dqd(&qm, &qdm));
        let h = 1e-6;
        let tau_el: Vec<f64> = (0..n)
            .map(|i| {
                let (mut a, mut b) = (q.clone(), q.clone());
                a[i] += h;
                b[i] -= h;
                let dl_dq = (lagrangian(&model, &a, &qd) - lagrangian(&model, &b, &qd)) / (2.0 * h);
                (pp[i] - pm[i]) / (2.0 * eps) - dl_dq
            })
            .collect();
        let mut data = DynamicsData::new(&model);
        let mut tau = vec![0.0; n];
        rnea(&model, &mut data, &q, &qd, &qdd, &mut tau).unwrap();
        let e = rel(&tau, &tau_el, norm(&tau_el));
        assert!(e < 1e-6, "RNEA vs numerical Euler–Lagrange rel {e:e}: {tau:?} vs {tau_el:?}");
        // ...and the other algorithms agree with RNEA on this chain.
        let mut m = DMatrix::zeros(n, n);
        crba(&model, &mut data, &q, &mut m).unwrap();
        let mut m_uv = DMatrix::zeros(n, n);
        mass_matrix_unit_vector(&model, &mut data, &q, &mut m_uv).unwrap();
        assert!((&m - &m_uv).norm() < 1e-12 * m.norm());
        let mut qdd_aba = vec![0.0; n];
        aba(&model, &mut data, &q, &qd, &tau, &mut qdd_aba).unwrap();
        assert!(rel(&qdd_aba, &qdd, norm(&qdd)) < 1e-10);
        let mut g = vec![0.0; n];
        gravity_term(&model, &mut data, &q, &mut g).unwrap();
        let v = |q: &[f64]| potential_energy(&model, &mut DynamicsData::new(&model), q).unwrap();
        let g_fd: Vec<f64> = (0..n)
            .map(|i| {
                let (mut a, mut b) = (q.clone(), q.clone());
                a[i] += h;
                b[i] -= h;
                (v(&a) - v(&b)) / (2.0 * h)
            })
            .collect();
        assert!(rel(&g, &g_fd, norm(&g)) < 1e-7, "g = ∂V/∂q: {g:?} vs {g_fd:?}");
    }
}

fn mass_matrix(model: &Model, data: &mut DynamicsData, q: &[f64]) -> DMatrix<f64> {
    let n = model.dof();
    let mut m = DMatrix::zeros(n, n);
    crba(model, data, q, &mut m).unwrap();
    m
}

#[test]
fn coriolis_matrix_gives_h_and_skew_mdot_minus_2c_and_christoffel_symbols() {
    let mut rng = Rng(41);
    let mut models = spatial_arms();
    models.push(random_mixed_chain(&mut rng));
    for model in models {
        let n = model.dof();
        let mut data = DynamicsData::new(&model);
        for _ in 0..3 {
            let q = random_q(&model, &mut rng);
            let qd = rand_vec(&mut rng, n, -2.0, 2.0);
            let mut c = DMatrix::zeros(n, n);
            coriolis_matrix(&model, &mut data, &q, &qd, &mut c).unwrap();
            // C q̇ = h.
            let mut h = vec![0.0; n];
            coriolis_centrifugal_torques(&model, &mut data, &q, &qd, &mut h).unwrap();
            let cqd = &c * DVector::from_column_slice(&qd);
            assert!(rel(cqd.as_slice(), &h, norm(&h)) < 1e-12, "{}: C q̇ ≠ h", model.name());
            // Ṁ by central differences along q̇.
            let eps = 1e-6;
            let qp: Vec<f64> = q.iter().zip(&qd).map(|(a, b)| a + eps * b).collect();
            let qm: Vec<f64> = q.iter().zip(&qd).map(|(a, b)| a - eps * b).collect();
            let mdot = (mass_matrix(&model, &mut data, &qp) - mass_matrix(&model, &mut data, &qm)) / (2.0 * eps);
            let s = &mdot - &c * 2.0;
            let e = (&s + s.transpose()).norm() / mdot.norm().max(c.norm());
            assert!(e < 1e-6, "{}: Ṁ − 2C not skew, rel {e:e}", model.name());
            // Christoffel symbols of finite-differenced M.
            let dm: Vec<DMatrix<f64>> = (0..n)
                .map(|k| {
                    let (mut a, mut b) = (q.clone(), q.clone());
                    a[k] += eps;
                    b[k] -= eps;
                    (mass_matrix(&model, &mut data, &a) - mass_matrix(&model, &mut data, &b)) / (2.0 * eps)
                })
                .collect();
            let christoffel = DMatrix::from_fn(n, n, |i, j| {
                (0..n).map(|k| 0.5 * (dm[k][(i, j)] + dm[j][(i, k)] - dm[i][(j, k)]) * qd[k]).sum::<f64>()
            });
            let e = (&christoffel - &c).norm() / c.norm();
            assert!(e < 1e-6, "{}: C vs Christoffel symbols rel {e:e}", model.name());
        }
    }
}

#[test]
fn hand_wrench_enters_rnea_as_minus_jt_f_consistent_with_statics() {
    let mut rng = Rng(51);
    let mut models = spatial_arms();
    models.push(random_mixed_chain(&mut rng));
    for model in models {
        let n = model.dof();
        let mut data = DynamicsData::new(&model);
        let mut kin = model.create_data();
        for _ in 0..5 {
            let q = random_q(&model, &mut rng);
            let f = Vector6::from_fn(|_, _| rng.range(-20.0, 20.0));
            let zeros = vec![0.0; n];
            let mut tau = vec![0.0; n];
            rnea_with(&model, &mut data, &q, &zeros, &zeros, &ExternalLoads::of(&model).with_hand_wrench(f), &mut tau).unwrap();
            let mut g = vec![0.0; n];
            gravity_term(&model, &mut data, &q, &mut g).unwrap();
            let j = jacobian(&model, &mut kin, &q).unwrap().clone();
            let jtf = j.transpose() * f;
            let diff: Vec<f64> = tau.iter().zip(&g).map(|(a, b)| a - b).collect();
            let minus_jtf: Vec<f64> = jtf.iter().map(|x| -x).collect();
            assert!(rel(&diff, &minus_jtf, jtf.norm()) < 1e-12, "{}: RNEA(q,0,0,f) − g ≠ −Jᵀf", model.name());
            // Statics §5.2: to exert F = −f on the environment the hand needs Jᵀ F on top of g.
            let mut statics = vec![0.0; n];
            hand_wrench_torques(&model, &mut kin, &q, &(-f), &mut statics).unwrap();
            assert!(rel(&diff, &statics, jtf.norm()) < 1e-12, "{}: RNEA wrench vs statics", model.name());
            // ABA with the same loads inverts RNEA with them (velocities and a base acceleration too).
            let qd = rand_vec(&mut rng, n, -1.0, 1.0);
            let qdd = rand_vec(&mut rng, n, -3.0, 3.0);
            let loads = ExternalLoads::of(&model)
                .with_hand_wrench(f)
                .with_base_acceleration(Vector6::from_fn(|_, _| rng.range(-3.0, 3.0)));
            rnea_with(&model, &mut data, &q, &qd, &qdd, &loads, &mut tau).unwrap();
            let mut back = vec![0.0; n];
            aba_with(&model, &mut data, &q, &qd, &tau, &loads, &mut back).unwrap();
            assert!(rel(&back, &qdd, norm(&qdd)) < 1e-10, "{}: ABA_with(RNEA_with) ≠ q̈", model.name());
        }
    }
}

#[test]
fn base_acceleration_equals_driving_extra_base_joints() {
    // Puma 560 on a base that accelerates with [a; α] (at rest now) = the same
    // arm behind three massless prismatic joints (x, y, z) and three revolute
    // joints (x, y, z) at the base origin driven with those accelerations.
    let puma = puma560();
    let mut b = Model::builder("puma_on_carriage").gravity(*puma.gravity());
    let axes = [Vector3::x(), Vector3::y(), Vector3::z()];
    for (k, ax) in axes.iter().enumerate() {
        b = b.joint(Joint::prismatic(format!("t{k}"), Placement::origin_axis(Transform::identity(), *ax)));
    }
    for (k, ax) in axes.iter().enumerate() {
        b = b.joint(Joint::revolute(format!("r{k}"), Placement::origin_axis(Transform::identity(), *ax)));
    }
    for j in puma.joints() {
        b = b.joint(j.clone());
    }
    let big = b.build().unwrap();
    let mut rng = Rng(61);
    let (mut d_small, mut d_big) = (DynamicsData::new(&puma), DynamicsData::new(&big));
    for _ in 0..5 {
        let q = random_q(&puma, &mut rng);
        let qd = rand_vec(&mut rng, 6, -1.0, 1.0);
        let qdd = rand_vec(&mut rng, 6, -3.0, 3.0);
        let acc = Vector6::from_fn(|_, _| rng.range(-3.0, 3.0));
        let mut tau = vec![0.0; 6];
        rnea_with(&puma, &mut d_small, &q, &qd, &qdd, &ExternalLoads::of(&puma).with_base_acceleration(acc), &mut tau).unwrap();
        // At zero base angles the three revolute axes are the reference x, y, z axes.
        let qb: Vec<f64> = [0.0; 6].iter().chain(&q).copied().collect();
        let qdb: Vec<f64> = [0.0; 6].iter().chain(&qd).copied().collect();
        let qddb: Vec<f64> = acc.iter().chain(&qdd).copied().collect();
        let mut tau_big = vec![0.0; 12];
        rnea(&big, &mut d_big, &qb, &qdb, &qddb, &mut tau_big).unwrap();
        assert!(rel(&tau, &tau_big[6..], norm(&tau)) < 1e-12, "base acceleration: {tau:?} vs {:?}", &tau_big[6..]);
    }
}

#[test]
fn base_linear_acceleration_is_reversed_gravity() {
    let model = panda();
    let mut data = DynamicsData::new(&model);
    let q = mechanics::chain::builtins::PANDA_QR;
    let z = [0.0; 7];
    let a = Vector3::new(1.0, -2.0, 3.0);
    let mut t1 = vec![0.0; 7];
    let loads = ExternalLoads::none().with_base_acceleration(Vector6::new(a.x, a.y, a.z, 0.0, 0.0, 0.0));
    rnea_with(&model, &mut data, &q, &z, &z, &loads, &mut t1).unwrap();
    let mut t2 = vec![0.0; 7];
    rnea_with(&model, &mut data, &q, &z, &z, &ExternalLoads::none().with_gravity(-a), &mut t2).unwrap();
    assert!(rel(&t1, &t2, norm(&t2)) < 1e-14);
}

#[test]
fn passive_rk4_swing_of_puma560_conserves_energy() {
    let model = puma560();
    let mut data = model.make_data();
    let mut work = IntegratorWork::new(6);
    let mut ework = EnergyWork::new(6);
    let mut q = PUMA560_QN.to_vec();
    let mut qd = vec![0.5, -0.3, 0.8, 1.0, -0.7, 1.2];
    let tau = [0.0; 6];
    let e0 = total_energy(&model, &mut data, &mut ework, &q, &qd).unwrap();
    let dt = 1e-4;
    let mut worst: f64 = 0.0;
    for step in 0..50_000 {
        rk4_step(&model, &mut data, &mut work, dt, &mut q, &mut qd, &tau).unwrap();
        if step % 100 == 99 {
            let e = total_energy(&model, &mut data, &mut ework, &q, &qd).unwrap();
            worst = worst.max((e - e0).abs() / e0.abs());
        }
    }
    assert!(worst < 1e-8, "energy drift {worst:e} over 5 s (E0 = {e0} J)");
    // It did swing: gravity moved the arm far from qn.
    assert!((q[1] - PUMA560_QN[1]).abs() > 0.1, "q2 = {}", q[1]);
}

#[test]
fn potential_energy_of_chain_is_minus_m_g_dot_com_and_its_gradient_is_g() {
    let model = puma560();
    let mut data = DynamicsData::new(&model);
    let q = PUMA560_QN;
    // Direct from FK: V = −Σ m gᵀ p_c.
    let frames = model.fkine_all(&q).unwrap();
    let v_ref: f64 = model
        .joints()
        .iter()
        .enumerate()
        .map(|(k, j)| -j.inertial.mass * model.gravity().dot(&frames[k + 1].transform_point(&j.inertial.com)))
        .sum();
    let v = model.potential_energy_at(&mut data, &q);
    assert!((v - v_ref).abs() < 1e-12 * v_ref.abs());
    let mut g = vec![0.0; 6];
    gravity_term(&model, &mut data, &q, &mut g).unwrap();
    let h = 1e-6;
    for i in 0..6 {
        let (mut a, mut b) = (q.to_vec(), q.to_vec());
        a[i] += h;
        b[i] -= h;
        let d = (model.potential_energy_at(&mut data, &a) - model.potential_energy_at(&mut data, &b)) / (2.0 * h);
        assert!((d - g[i]).abs() < 1e-7 * norm(&g), "∂V/∂q{} = {d} vs g = {}", i + 1, g[i]);
    }
}

#[test]
fn bias_is_h_plus_g_and_dynamics_trait_uses_crba_and_rnea() {
    let model = panda();
    let mut rng = Rng(71);
    let mut data = model.make_data();
    let q = random_q(&model, &mut rng);
    let qd = rand_vec(&mut rng, 7, -1.0, 1.0);
    let (mut hg, mut h, mut g) = (vec![0.0; 7], vec![0.0; 7], vec![0.0; 7]);
    bias_torques(&model, &mut data, &q, &qd, &mut hg).unwrap();
    coriolis_centrifugal_torques(&model, &mut data, &q, &qd, &mut h).unwrap();
    gravity_term(&model, &mut data, &q, &mut g).unwrap();
    let sum: Vec<f64> = h.iter().zip(&g).map(|(a, b)| a + b).collect();
    assert!(rel(&hg, &sum, norm(&hg)) < 1e-13);
    let mut out = DVector::zeros(7);
    model.bias_into(&mut data, &q, &qd, &mut out);
    assert_eq!(out.as_slice(), hg.as_slice());
    let mut m = DMatrix::zeros(7, 7);
    model.mass_matrix_into(&mut data, &q, &mut m);
    assert_eq!(m, model.inertia(&q).unwrap());
    // Teaching forms.
    assert!(rel(model.gravload(&q).unwrap().as_slice(), &g, norm(&g)) < 1e-15);
    let tau = model.rne(&q, &qd, &[0.0; 7]).unwrap();
    assert!(rel(tau.as_slice(), &hg, norm(&hg)) < 1e-15);
    let qdd = model.accel(&q, &qd, tau.as_slice()).unwrap();
    assert!(qdd.norm() < 1e-10);
    let c = model.coriolis(&q, &qd).unwrap();
    assert!(rel((c * DVector::from_column_slice(&qd)).as_slice(), &h, norm(&h)) < 1e-12);
}

#[test]
fn chain_friction_matches_joint_friction_and_enters_the_bias() {
    let base = puma560();
    let mut b = Model::builder("puma_friction");
    for (i, j) in base.joints().iter().enumerate() {
        b = b.joint(j.clone().with_friction(Friction { viscous: 0.5 + i as f64, coulomb: 0.2 * (i + 1) as f64 }));
    }
    let model = b.build().unwrap();
    let qd = [0.3, -0.2, 0.0, 1e-4, -2.0, 0.7];
    let mut tf = vec![0.0; 6];
    friction_torques(&model, &qd, 1e-3, &mut tf).unwrap();
    for (i, j) in model.joints().iter().enumerate() {
        let f = JointFriction::new(j.friction.viscous, j.friction.coulomb, 1e-3).unwrap();
        assert_eq!(tf[i], f.torque(qd[i]));
    }
    assert_eq!(tf[2], 0.0);
    let wf = with_joint_friction(&model, 1e-3).unwrap();
    let mut data = wf.make_data();
    let q = PUMA560_QN;
    let mut with = DVector::zeros(6);
    wf.bias_into(&mut data, &q, &qd, &mut with);
    let mut without = vec![0.0; 6];
    bias_torques(&model, &mut data, &q, &qd, &mut without).unwrap();
    for i in 0..6 {
        assert!((with[i] - without[i] - tf[i]).abs() < 1e-12);
    }
    assert!(friction_torques(&model, &qd, 0.0, &mut tf).is_err());
}

#[test]
fn wrong_lengths_are_errors_naming_the_argument() {
    let model = puma560();
    let mut data = DynamicsData::new(&model);
    let mut tau = vec![0.0; 6];
    let e = rnea(&model, &mut data, &[0.0; 5], &[0.0; 6], &[0.0; 6], &mut tau).unwrap_err();
    assert_eq!(e, ModelError::WrongLength { what: "q", got: 5, expected: 6 });
    let mut other = DynamicsData::new(&panda());
    assert!(rnea(&model, &mut other, &[0.0; 6], &[0.0; 6], &[0.0; 6], &mut tau).is_err());
    let mut m = DMatrix::zeros(5, 6);
    assert!(crba(&model, &mut data, &[0.0; 6], &mut m).is_err());
    let mut qdd = vec![0.0; 7];
    assert!(aba(&model, &mut data, &[0.0; 6], &[0.0; 6], &[0.0; 6], &mut qdd).is_err());
    assert_eq!(JointKind::Revolute, model.joints()[0].kind);
}

#[test]
fn dynamics_do_not_depend_on_a_translated_base_or_the_tool() {
    // A translated base (general first-joint placement) and a tool change no torque.
    let puma = puma560();
    let moved = puma.to_builder().base(Transform::translation(0.3, -0.2, 1.0)).tool(Transform::translation(0.0, 0.0, 0.2)).build().unwrap();
    let mut rng = Rng(81);
    let (mut d1, mut d2) = (DynamicsData::new(&puma), DynamicsData::new(&moved));
    for _ in 0..5 {
        let q = random_q(&puma, &mut rng);
        let qd = rand_vec(&mut rng, 6, -1.0, 1.0);
        let qdd = rand_vec(&mut rng, 6, -3.0, 3.0);
        let (mut t1, mut t2) = (vec![0.0; 6], vec![0.0; 6]);
        rnea(&puma, &mut d1, &q, &qd, &qdd, &mut t1).unwrap();
        rnea(&moved, &mut d2, &q, &qd, &qdd, &mut t2).unwrap();
        assert!(rel(&t1, &t2, norm(&t1)) < 1e-12);
        let (m1, m2) = (mass_matrix(&puma, &mut d1, &q), mass_matrix(&moved, &mut d2, &q));
        assert!((&m1 - &m2).norm() < 1e-12 * m1.norm());
    }
}

#[test]
fn trait_inverse_dynamics_of_a_chain_is_m_qdd_plus_bias() {
    // Model overrides Dynamics::inverse_dynamics_into with one RNEA pass; it
    // must equal the trait's default M(q) q̈ + h + g (CRBA + bias).
    let mut rng = Rng(31);
    for model in [puma560(), panda()] {
        let n = model.dof();
        let mut data = model.make_data();
        let (mut m, mut bias, mut tau) = (DMatrix::zeros(n, n), DVector::zeros(n), DVector::zeros(n));
        for _ in 0..20 {
            let q = random_q(&model, &mut rng);
            let qd: Vec<f64> = (0..n).map(|_| rng.range(-1.0, 1.0)).collect();
            let qdd: Vec<f64> = (0..n).map(|_| rng.range(-2.0, 2.0)).collect();
            model.inverse_dynamics_into(&mut data, &q, &qd, &qdd, &mut m, &mut tau);
            model.mass_matrix_into(&mut data, &q, &mut m);
            model.bias_into(&mut data, &q, &qd, &mut bias);
            let want = &m * DVector::from_column_slice(&qdd) + &bias;
            assert!((&tau - &want).amax() <= 1e-12 * want.amax().max(1.0), "{}: {tau} vs {want}", model.name());
        }
    }
}
