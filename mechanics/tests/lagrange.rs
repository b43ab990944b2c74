//! §6.3 Lagrange closed forms of the textbook arms (`one_link`, `planar_pp`,
//! `planar_rp`, `planar_rr`) against an independent derivation:
//! - M(q) from the kinetic energy of the links, Σ ½ m_i |v_Gi|² + ½ I_i ω_i²,
//!   with the COM velocities and link angular velocities from finite
//!   differences of explicitly written COM positions and link angles;
//! - h(q, q̇) = C(q, q̇) q̇ from the Christoffel symbols of finite-differenced M;
//! - g(q) from the numerical gradient of the potential Σ m_i g y_Gi.

use mechanics::arms::{OneLink, PlanarPp, PlanarRp, PlanarRr};
use mechanics::dynamics::{forward_dynamics, Dynamics, ForwardDynamicsWork};
use mechanics::energy::{kinetic_energy, EnergyWork, PotentialEnergy};
use nalgebra::{DMatrix, DVector, Vector3};

/// Small deterministic generator (xorshift64*), uniform in [lo, hi).
struct Rng(u64);
impl Rng {
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let u = (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64;
        lo + (hi - lo) * u
    }
}

/// A body's planar pose (x, y, θ) as a function of q.
type PoseFn = Box<dyn Fn(&[f64]) -> [f64; 3]>;

/// One link of a planar arm for the independent derivation: mass, moment of
/// inertia about its COM, and its COM position (x, y) and absolute angle φ as
/// explicit functions of q.
struct Body {
    m: f64,
    i: f64,
    pose: PoseFn,
}

/// An arm described only by its bodies (no closed forms).
struct Bodies {
    n: usize,
    g: f64,
    bodies: Vec<Body>,
}

const FD: f64 = 1e-6;

impl Bodies {
    /// ∂(x_G, y_G, φ)/∂q of body b by central differences (3×n).
    fn pose_jacobian(&self, b: &Body, q: &[f64]) -> DMatrix<f64> {
        let mut j = DMatrix::zeros(3, self.n);
        for k in 0..self.n {
            let (mut qp, mut qm) = (q.to_vec(), q.to_vec());
            qp[k] += FD;
            qm[k] -= FD;
            let (p, m) = ((b.pose)(&qp), (b.pose)(&qm));
            for r in 0..3 {
                j[(r, k)] = (p[r] - m[r]) / (2.0 * FD);
            }
        }
        j
    }

    /// M(q) such that T = ½ q̇ᵀ M q̇ = Σ ½ m |v_G|² + ½ I ω², i.e.
    /// M = Σ J_vᵀ m J_v + J_ωᵀ I J_ω.
    fn mass_matrix(&self, q: &[f64]) -> DMatrix<f64> {
        let mut m = DMatrix::zeros(self.n, self.n);
        for b in &self.bodies {
            let j = self.pose_jacobian(b, q);
            let w = DMatrix::from_diagonal(&DVector::from_vec(vec![b.m, b.m, b.i]));
            m += j.transpose() * w * j;
        }
        m
    }

    /// Kinetic energy from link velocities (v_G, ω = φ̇), q̇ given.
    fn kinetic_energy(&self, q: &[f64], qd: &[f64]) -> f64 {
        let qd = DVector::from_column_slice(qd);
        self.bodies
            .iter()
            .map(|b| {
                let v = self.pose_jacobian(b, q) * &qd;
                0.5 * b.m * (v[0] * v[0] + v[1] * v[1]) + 0.5 * b.i * v[2] * v[2]
            })
            .sum()
    }

    /// V(q) = Σ m g y_G.
    fn potential(&self, q: &[f64]) -> f64 {
        self.bodies.iter().map(|b| b.m * self.g * (b.pose)(q)[1]).sum()
    }

    /// ∂V/∂q by central differences.
    fn gravity(&self, q: &[f64]) -> DVector<f64> {
        DVector::from_fn(self.n, |k, _| {
            let (mut qp, mut qm) = (q.to_vec(), q.to_vec());
            qp[k] += FD;
            qm[k] -= FD;
            (self.potential(&qp) - self.potential(&qm)) / (2.0 * FD)
        })
    }
}

/// ∂M/∂q_k of a closed-form M by central differences, k = 0..n.
fn dm_dq(mass: &dyn Fn(&[f64]) -> DMatrix<f64>, q: &[f64]) -> Vec<DMatrix<f64>> {
    let h = 1e-5;
    (0..q.len())
        .map(|k| {
            let (mut qp, mut qm) = (q.to_vec(), q.to_vec());
            qp[k] += h;
            qm[k] -= h;
            (mass(&qp) - mass(&qm)) / (2.0 * h)
        })
        .collect()
}

/// Coriolis matrix from the Christoffel symbols of the first kind,
/// C_ij = Σ_k ½(∂M_ij/∂q_k + ∂M_ik/∂q_j − ∂M_jk/∂q_i) q̇_k.
fn christoffel_c(mass: &dyn Fn(&[f64]) -> DMatrix<f64>, q: &[f64], qd: &[f64]) -> DMatrix<f64> {
    let d = dm_dq(mass, q);
    let n = q.len();
    DMatrix::from_fn(n, n, |i, j| (0..n).map(|k| 0.5 * (d[k][(i, j)] + d[j][(i, k)] - d[i][(j, k)]) * qd[k]).sum())
}

/// Ṁ = Σ_k ∂M/∂q_k q̇_k.
fn m_dot(mass: &dyn Fn(&[f64]) -> DMatrix<f64>, q: &[f64], qd: &[f64]) -> DMatrix<f64> {
    let d = dm_dq(mass, q);
    d.iter().zip(qd).fold(DMatrix::zeros(q.len(), q.len()), |acc, (dk, v)| acc + dk * *v)
}

fn rel_err(a: &DMatrix<f64>, b: &DMatrix<f64>) -> f64 {
    (a - b).amax() / b.amax().max(1e-12)
}

fn rel_err_v(a: &DVector<f64>, b: &DVector<f64>, scale: f64) -> f64 {
    (a - b).amax() / scale
}

/// Closed forms of a model through the Dynamics trait (M, h + g) and of h, g
/// separately through its gravity-free/velocity-free evaluations.
fn model_m<D: Dynamics>(model: &D, q: &[f64]) -> DMatrix<f64> {
    let n = model.dof();
    let mut data = model.make_data();
    let mut m = DMatrix::zeros(n, n);
    model.mass_matrix_into(&mut data, q, &mut m);
    m
}

fn model_bias<D: Dynamics>(model: &D, q: &[f64], qd: &[f64]) -> DVector<f64> {
    let mut data = model.make_data();
    let mut b = DVector::zeros(model.dof());
    model.bias_into(&mut data, q, qd, &mut b);
    b
}

/// The three checks shared by every arm: M against kinetic energy, h against
/// Christoffel symbols, g against ∇V; plus symmetric positive definite M and
/// the trait's bias = h + g. `h_closed` and `g_closed` are the arm's own
/// closed forms.
fn check_against_bodies<D: Dynamics + PotentialEnergy<Data = ()>>(
    name: &str,
    model: &D,
    bodies: &Bodies,
    q: &[f64],
    qd: &[f64],
    h_closed: DVector<f64>,
    g_closed: DVector<f64>,
) {
    let n = model.dof();
    let m = model_m(model, q);
    // M from link kinetic energy.
    let m_ke = bodies.mass_matrix(q);
    assert!(rel_err(&m, &m_ke) < 1e-8, "{name}: M = {m} vs kinetic-energy M = {m_ke}");
    // T = ½ q̇ᵀ M q̇ equals the sum of link kinetic energies.
    let mut ew = EnergyWork::new(n);
    let t = kinetic_energy(model, &mut (), &mut ew, q, qd).unwrap();
    let t_links = bodies.kinetic_energy(q, qd);
    assert!((t - t_links).abs() < 1e-8 * t_links.abs().max(1e-6), "{name}: T = {t} vs links {t_links}");
    // Symmetric positive definite.
    assert!((&m - m.transpose()).amax() <= 1e-15 * m.amax(), "{name}: M not symmetric");
    let eig = m.clone().symmetric_eigen().eigenvalues;
    assert!(eig.iter().all(|&e| e > 0.0), "{name}: M not positive definite, eigenvalues {eig}");
    // h from Christoffel symbols of finite-differenced M.
    let mass = |q: &[f64]| model_m(model, q);
    let c = christoffel_c(&mass, q, qd);
    let h_chr = &c * DVector::from_column_slice(qd);
    let h_scale = m.amax() * qd.iter().map(|v| v * v).sum::<f64>() + 1e-12;
    assert!(rel_err_v(&h_closed, &h_chr, h_scale) < 1e-8, "{name}: h = {h_closed} vs Christoffel {h_chr}");
    // g from ∇V of the link potentials, and the model's own V agrees.
    let g_num = bodies.gravity(q);
    let g_scale = g_num.amax().max(bodies.g * bodies.bodies.iter().map(|b| b.m).sum::<f64>() * 1e-3);
    assert!(rel_err_v(&g_closed, &g_num, g_scale) < 1e-8, "{name}: g = {g_closed} vs ∇V {g_num}");
    let v_model = model.potential_energy_at(&mut (), q);
    let v_links = bodies.potential(q);
    assert!((v_model - v_links).abs() < 1e-12 * (1.0 + v_links.abs()), "{name}: V = {v_model} vs {v_links}");
    // The Dynamics trait's bias is h + g.
    let b = model_bias(model, q, qd);
    assert!(rel_err_v(&b, &(&h_closed + &g_closed), 1.0 + b.amax()) < 1e-14, "{name}: bias ≠ h + g");
}

fn rr_bodies(a: &PlanarRr) -> Bodies {
    let PlanarRr { l1, m1, m2, lg1, lg2, i1, i2, gravity, .. } = *a;
    Bodies {
        n: 2,
        g: gravity,
        bodies: vec![
            Body { m: m1, i: i1, pose: Box::new(move |q| [lg1 * q[0].cos(), lg1 * q[0].sin(), q[0]]) },
            Body {
                m: m2,
                i: i2,
                pose: Box::new(move |q| {
                    let a = q[0] + q[1];
                    [l1 * q[0].cos() + lg2 * a.cos(), l1 * q[0].sin() + lg2 * a.sin(), a]
                }),
            },
        ],
    }
}

fn rp_bodies(a: &PlanarRp) -> Bodies {
    let PlanarRp { m1, m2, lg1, i1, i2, gravity, .. } = *a;
    Bodies {
        n: 2,
        g: gravity,
        bodies: vec![
            Body { m: m1, i: i1, pose: Box::new(move |q| [lg1 * q[0].cos(), lg1 * q[0].sin(), q[0]]) },
            // Link 2 rotates with link 1; its COM is at r = q2 along link 1.
            Body { m: m2, i: i2, pose: Box::new(move |q| [q[1] * q[0].cos(), q[1] * q[0].sin(), q[0]]) },
        ],
    }
}

fn pp_bodies(a: &PlanarPp) -> Bodies {
    Bodies {
        n: 2,
        g: a.gravity,
        bodies: vec![
            Body { m: a.m1, i: 0.3, pose: Box::new(|q| [q[0], 0.0, 0.0]) },
            Body { m: a.m2, i: 0.2, pose: Box::new(|q| [q[0], q[1], 0.0]) },
        ],
    }
}

fn one_link_bodies(a: &OneLink) -> Bodies {
    let OneLink { m, lg, ig, gravity, .. } = *a;
    Bodies {
        n: 1,
        g: gravity,
        bodies: vec![Body { m, i: ig, pose: Box::new(move |q| [lg * q[0].cos(), lg * q[0].sin(), q[0]]) }],
    }
}

fn random_rr(rng: &mut Rng) -> PlanarRr {
    PlanarRr::new(PlanarRr {
        l1: rng.uniform(0.2, 1.0),
        l2: rng.uniform(0.2, 1.0),
        m1: rng.uniform(0.5, 5.0),
        m2: rng.uniform(0.5, 5.0),
        lg1: rng.uniform(-0.1, 0.8),
        lg2: rng.uniform(-0.1, 0.8),
        i1: rng.uniform(0.0, 0.3),
        i2: rng.uniform(0.0, 0.3),
        gravity: rng.uniform(5.0, 12.0),
    })
    .unwrap()
}

fn random_rp(rng: &mut Rng) -> PlanarRp {
    PlanarRp::new(PlanarRp {
        m1: rng.uniform(0.5, 5.0),
        m2: rng.uniform(0.5, 5.0),
        lg1: rng.uniform(-0.1, 0.8),
        i1: rng.uniform(0.0, 0.3),
        i2: rng.uniform(0.0, 0.3),
        lh: rng.uniform(-0.2, 0.2),
        gravity: rng.uniform(5.0, 12.0),
    })
    .unwrap()
}

fn v2(v: nalgebra::Vector2<f64>) -> DVector<f64> {
    DVector::from_column_slice(v.as_slice())
}

#[test]
fn planar_rr_closed_forms_match_kinetic_energy_christoffel_and_potential() {
    let mut rng = Rng(0x5EED_0001);
    let arms = std::iter::once(PlanarRr::default()).chain((0..20).map(|_| random_rr(&mut rng))).collect::<Vec<_>>();
    for arm in &arms {
        for _ in 0..10 {
            let q = [rng.uniform(-3.1, 3.1), rng.uniform(-3.1, 3.1)];
            let qd = [rng.uniform(-4.0, 4.0), rng.uniform(-4.0, 4.0)];
            let h = v2(arm.coriolis_centrifugal(&q, &qd));
            let g = v2(arm.gravity_torque(&q));
            check_against_bodies("planar_rr", arm, &rr_bodies(arm), &q, &qd, h, g);
        }
    }
}

#[test]
fn planar_rp_closed_forms_match_kinetic_energy_christoffel_and_potential() {
    let mut rng = Rng(0x5EED_0002);
    let arms = std::iter::once(PlanarRp::default()).chain((0..20).map(|_| random_rp(&mut rng))).collect::<Vec<_>>();
    for arm in &arms {
        for _ in 0..10 {
            let q = [rng.uniform(-3.1, 3.1), rng.uniform(-1.0, 1.5)];
            let qd = [rng.uniform(-4.0, 4.0), rng.uniform(-2.0, 2.0)];
            let h = v2(arm.coriolis_centrifugal(&q, &qd));
            let g = v2(arm.gravity_torque(&q));
            check_against_bodies("planar_rp", arm, &rp_bodies(arm), &q, &qd, h, g);
        }
    }
}

#[test]
fn planar_pp_closed_forms_match_kinetic_energy_christoffel_and_potential() {
    let mut rng = Rng(0x5EED_0003);
    for _ in 0..20 {
        let arm = PlanarPp::new(PlanarPp {
            m1: rng.uniform(0.5, 5.0),
            m2: rng.uniform(0.5, 5.0),
            gravity: rng.uniform(5.0, 12.0),
        })
        .unwrap();
        let q = [rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0)];
        let qd = [rng.uniform(-2.0, 2.0), rng.uniform(-2.0, 2.0)];
        let h = v2(arm.coriolis_centrifugal(&q, &qd));
        let g = v2(arm.gravity_torque(&q));
        check_against_bodies("planar_pp", &arm, &pp_bodies(&arm), &q, &qd, h.clone(), g.clone());
        // M = diag(m1 + m2, m2), h = 0, g = (0, m2 g) exactly.
        assert_eq!(arm.mass_matrix(&q), nalgebra::Matrix2::new(arm.m1 + arm.m2, 0.0, 0.0, arm.m2));
        assert_eq!(h, DVector::zeros(2));
        assert_eq!(g[1], arm.m2 * arm.gravity);
    }
}

#[test]
fn one_link_closed_form_matches_kinetic_energy_and_potential() {
    let mut rng = Rng(0x5EED_0004);
    for _ in 0..20 {
        let arm = OneLink::new(OneLink {
            l: rng.uniform(0.2, 1.0),
            m: rng.uniform(0.5, 5.0),
            lg: rng.uniform(-0.1, 0.8),
            ig: rng.uniform(0.0, 0.3),
            gravity: rng.uniform(5.0, 12.0),
        })
        .unwrap();
        let q = [rng.uniform(-3.1, 3.1)];
        let qd = [rng.uniform(-4.0, 4.0)];
        let h = DVector::from_element(1, arm.coriolis_centrifugal(q[0], qd[0]));
        let g = DVector::from_element(1, arm.gravity_torque(q[0]));
        check_against_bodies("one_link", &arm, &one_link_bodies(&arm), &q, &qd, h, g);
        // §1: (I_g + m l_g²) θ̈ + m g l_g cos θ = τ.
        let tau = rng.uniform(-5.0, 5.0);
        let thdd = arm.forward_dynamics(q[0], qd[0], tau);
        let lhs = (arm.ig + arm.m * arm.lg * arm.lg) * thdd + arm.m * arm.gravity * arm.lg * q[0].cos();
        assert!((lhs - tau).abs() < 1e-12 * (1.0 + tau.abs()));
    }
}

#[test]
fn one_link_default_is_uniform_rod_about_its_end() {
    let arm = OneLink::default();
    // A uniform rod about its end: m L² / 3.
    assert!((arm.mass_matrix() - arm.m * arm.l * arm.l / 3.0).abs() < 1e-15);
}

#[test]
fn coriolis_matrix_rr_rp_makes_mdot_minus_2c_skew_symmetric() {
    let mut rng = Rng(0x5EED_0005);
    for _ in 0..20 {
        let rr = random_rr(&mut rng);
        let rp = random_rp(&mut rng);
        let q = [rng.uniform(-3.1, 3.1), rng.uniform(-1.0, 1.5)];
        let qd = [rng.uniform(-4.0, 4.0), rng.uniform(-2.0, 2.0)];
        // RR: C from Christoffel symbols (planar_rr has no closed-form C).
        for (name, mass, h) in [
            (
                "planar_rr",
                Box::new(|q: &[f64]| model_m(&rr, q)) as Box<dyn Fn(&[f64]) -> DMatrix<f64>>,
                v2(rr.coriolis_centrifugal(&q, &qd)),
            ),
            ("planar_rp", Box::new(|q: &[f64]| model_m(&rp, q)), v2(rp.coriolis_centrifugal(&q, &qd))),
        ] {
            let c = christoffel_c(&mass, &q, &qd);
            let md = m_dot(&mass, &q, &qd);
            let n = &md - 2.0 * &c;
            let scale = md.amax().max(c.amax());
            assert!((&n + n.transpose()).amax() < 1e-8 * scale, "{name}: Ṁ − 2C not skew: {n}");
            let qdv = DVector::from_column_slice(&qd);
            assert!((qdv.transpose() * &n * &qdv)[0].abs() < 1e-8 * scale * qdv.norm_squared());
            assert!((&c * &qdv - &h).amax() < 1e-8 * scale * qdv.norm(), "{name}: C q̇ ≠ h");
        }
        // RP's closed-form C equals the Christoffel C, hence Ṁ − 2C skew.
        let mass = |q: &[f64]| model_m(&rp, q);
        let c_chr = christoffel_c(&mass, &q, &qd);
        let c = rp.coriolis_matrix(&q, &qd);
        let c = DMatrix::from_column_slice(2, 2, c.as_slice());
        assert!((&c - &c_chr).amax() < 1e-8 * c.amax().max(1e-9), "planar_rp C = {c} vs Christoffel {c_chr}");
        let md = m_dot(&mass, &q, &qd);
        let n = md - 2.0 * c;
        assert!((&n + n.transpose()).amax() < 1e-8 * n.amax().max(1e-9));
    }
}

#[test]
fn forward_dynamics_closed_forms_agree_with_cholesky_and_invert_the_eom() {
    let mut rng = Rng(0x5EED_0006);
    for _ in 0..20 {
        let rr = random_rr(&mut rng);
        let rp = random_rp(&mut rng);
        let pp = PlanarPp::default();
        let q = [rng.uniform(-3.1, 3.1), rng.uniform(-1.0, 1.5)];
        let qd = [rng.uniform(-4.0, 4.0), rng.uniform(-2.0, 2.0)];
        let tau = [rng.uniform(-10.0, 10.0), rng.uniform(-10.0, 10.0)];
        let check = |name: &str, closed: nalgebra::Vector2<f64>, m: DMatrix<f64>, b: DVector<f64>, chol: Vec<f64>| {
            // M q̈ + h + g = τ.
            let res = m * DVector::from_column_slice(closed.as_slice()) + b - DVector::from_column_slice(&tau);
            assert!(res.amax() < 1e-10 * (1.0 + tau[0].abs() + tau[1].abs()), "{name}: residual {res}");
            assert!((closed[0] - chol[0]).abs() + (closed[1] - chol[1]).abs() < 1e-10 * (1.0 + closed.amax()));
        };
        fn chol<D: Dynamics<Data = ()>>(d: &D, q: &[f64], qd: &[f64], tau: &[f64]) -> Vec<f64> {
            let mut w = ForwardDynamicsWork::new(2);
            let mut out = vec![0.0; 2];
            forward_dynamics(d, &mut (), &mut w, q, qd, tau, &mut out).unwrap();
            out
        }
        check(
            "planar_rr",
            rr.forward_dynamics(&q, &qd, &tau),
            model_m(&rr, &q),
            model_bias(&rr, &q, &qd),
            chol(&rr, &q, &qd, &tau),
        );
        check(
            "planar_rp",
            rp.forward_dynamics(&q, &qd, &tau),
            model_m(&rp, &q),
            model_bias(&rp, &q, &qd),
            chol(&rp, &q, &qd, &tau),
        );
        check(
            "planar_pp",
            pp.forward_dynamics(&q, &qd, &tau),
            model_m(&pp, &q),
            model_bias(&pp, &q, &qd),
            chol(&pp, &q, &qd, &tau),
        );
    }
}

#[test]
fn hand_jacobians_match_finite_differences_of_hand_position() {
    let mut rng = Rng(0x5EED_0007);
    for _ in 0..20 {
        let rp = random_rp(&mut rng);
        let pp = PlanarPp::default();
        let one = OneLink::default();
        let q = [rng.uniform(-3.1, 3.1), rng.uniform(-1.0, 1.5)];
        let fd = |f: &dyn Fn(&[f64; 2]) -> nalgebra::Vector2<f64>, k: usize| {
            let (mut qp, mut qm) = (q, q);
            qp[k] += FD;
            qm[k] -= FD;
            (f(&qp) - f(&qm)) / (2.0 * FD)
        };
        for (name, j, f) in [
            ("planar_rp", rp.jacobian(&q), Box::new(|q: &[f64; 2]| rp.hand_position(q)) as Box<dyn Fn(&[f64; 2]) -> _>),
            ("planar_pp", pp.jacobian(&q), Box::new(|q: &[f64; 2]| pp.hand_position(q))),
        ] {
            for k in 0..2 {
                assert!((j.column(k) - fd(&*f, k)).amax() < 1e-8, "{name}: J column {k}");
            }
        }
        assert!((rp.jacobian(&q).determinant() - rp.jacobian_det(&q)).abs() < 1e-12);
        let jd = (one.hand_position(q[0] + FD) - one.hand_position(q[0] - FD)) / (2.0 * FD);
        assert!((one.jacobian(q[0]) - jd).amax() < 1e-8);
    }
}

#[test]
fn frames_place_hands_and_link2_com_consistently() {
    let rp = PlanarRp { lh: 0.1, ..PlanarRp::default() };
    let q = [0.7, 0.35];
    let f = rp.frames(&q);
    let hand = f.hand.translation.vector;
    let hp = rp.hand_position(&q);
    assert!((hand - Vector3::new(hp[0], hp[1], 0.0)).norm() < 1e-15);
    // Σ2's origin is link 2's COM at r = q2 along link 1.
    let com2 = f.link2.translation.vector;
    assert!((com2 - Vector3::new(q[1] * q[0].cos(), q[1] * q[0].sin(), 0.0)).norm() < 1e-15);
    // SPEC §3: with lh = 0 the hand is (q2 cos q1, q2 sin q1).
    let spec = PlanarRp::default().hand_position(&q);
    assert!((spec - nalgebra::Vector2::new(q[1] * q[0].cos(), q[1] * q[0].sin())).norm() < 1e-15);

    let pp = PlanarPp::default();
    let f = pp.frames(&[0.2, -0.3]);
    assert!((f.hand.translation.vector - Vector3::new(0.2, -0.3, 0.0)).norm() < 1e-15);
    assert!((f.link1.translation.vector - Vector3::new(0.2, 0.0, 0.0)).norm() < 1e-15);

    let one = OneLink::default();
    let f = one.frames(1.1);
    let hp = one.hand_position(1.1);
    assert!((f.hand.translation.vector - Vector3::new(hp[0], hp[1], 0.0)).norm() < 1e-15);
}

#[test]
fn new_rejects_invalid_parameters_and_names_the_field() {
    let e = PlanarRp::new(PlanarRp { m2: -1.0, ..PlanarRp::default() }).unwrap_err();
    assert!(e.to_string().contains("m2"), "{e}");
    let e = PlanarPp::new(PlanarPp { m1: 0.0, ..PlanarPp::default() }).unwrap_err();
    assert!(e.to_string().contains("m1"), "{e}");
    let e = OneLink::new(OneLink { ig: f64::NAN, ..OneLink::default() }).unwrap_err();
    assert!(e.to_string().contains("ig"), "{e}");
    assert!(PlanarRp::new(PlanarRp::default()).is_ok());
    assert!(PlanarPp::new(PlanarPp::default()).is_ok());
    assert!(OneLink::new(OneLink::default()).is_ok());
}
