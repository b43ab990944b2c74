//! §6.1 single-body inertia: primitive solids against closed forms and against
//! each other, the parallel-axis theorem against point-mass sums, invariants of
//! a rotated tensor, realisability rules; §6.2.1 Newton–Euler of one body.

use mechanics::inertia::*;
use nalgebra::{Matrix3, Rotation3, Vector3};

struct Rng(u64);
impl Rng {
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let u = (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64;
        lo + (hi - lo) * u
    }
    fn vec3(&mut self, a: f64) -> Vector3<f64> {
        Vector3::new(self.uniform(-a, a), self.uniform(-a, a), self.uniform(-a, a))
    }
    fn rotation(&mut self) -> Matrix3<f64> {
        let axis = self.vec3(1.0);
        Rotation3::from_scaled_axis(axis * (3.0 / axis.norm().max(1e-3)) * self.uniform(0.0, 1.0)).into_inner()
    }
}

fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * b.abs().max(1e-300)
}

fn mclose(a: &Matrix3<f64>, b: &Matrix3<f64>, rel: f64) -> bool {
    (a - b).amax() <= rel * b.amax().max(1e-300)
}

/// Inertia about the origin of point masses (m_k, r_k): Σ m (|r|² E − r rᵀ).
fn cloud_inertia(points: &[(f64, Vector3<f64>)], about: &Vector3<f64>) -> Matrix3<f64> {
    points.iter().fold(Matrix3::zeros(), |acc, (m, r)| acc + point_mass_inertia(*m, &(r - about)))
}

#[test]
fn rod_about_centre_and_end_match_textbook_closed_forms() {
    // m = 3 kg, L = 0.8 m: 3·0.64/12 = 0.16, 3·0.64/3 = 0.64.
    assert!(close(rod_inertia_centre(3.0, 0.8), 0.16, 1e-15));
    assert!(close(rod_inertia_end(3.0, 0.8), 0.64, 1e-15));
}

#[test]
fn rod_about_end_is_rod_about_centre_plus_parallel_axis() {
    let (m, l) = (2.5, 1.3);
    let centre = Matrix3::from_diagonal(&Vector3::new(0.0, rod_inertia_centre(m, l), rod_inertia_centre(m, l)));
    let end = parallel_axis(&centre, m, &Vector3::new(l / 2.0, 0.0, 0.0));
    assert!(close(end[(1, 1)], rod_inertia_end(m, l), 1e-14));
    assert!(close(end[(2, 2)], rod_inertia_end(m, l), 1e-14));
    assert_eq!(end[(0, 0)], 0.0);
    // Same through RigidBodyInertia about the link origin (the rod's end).
    let rod = RigidBodyInertia::uniform_rod_x(m, l);
    assert!(mclose(&rod.inertia_about(&Vector3::zeros()), &end, 1e-14));
}

#[test]
fn rod_is_thin_cylinder_limit() {
    let (m, l) = (1.7, 0.9);
    let thin = cylinder_inertia(m, 1e-6, l);
    assert!(close(thin[(0, 0)], rod_inertia_centre(m, l), 1e-10));
    assert!(close(thin[(1, 1)], rod_inertia_centre(m, l), 1e-10));
    assert!(thin[(2, 2)] < 1e-12);
}

#[test]
fn rod_sampled_by_point_masses_converges_to_ml2_over_12() {
    let (m, l, n) = (2.0, 1.0, 2000);
    let pts: Vec<_> =
        (0..n).map(|k| (m / n as f64, Vector3::new(-l / 2.0 + (k as f64 + 0.5) * l / n as f64, 0.0, 0.0))).collect();
    let i = cloud_inertia(&pts, &Vector3::zeros());
    // Midpoint rule error: m L²/(12 n²).
    assert!(close(i[(1, 1)], rod_inertia_centre(m, l), 1e-6));
}

#[test]
fn box_cylinder_sphere_match_closed_forms() {
    let b = box_inertia(6.0, Vector3::new(0.1, 0.2, 0.3));
    assert!(mclose(&b, &Matrix3::from_diagonal(&Vector3::new(0.065, 0.05, 0.025)), 1e-14));
    let c = cylinder_inertia(4.0, 0.1, 0.6);
    // Axis: 4·0.01/2 = 0.02; transverse: 4(0.03 + 0.36)/12 = 0.13.
    assert!(mclose(&c, &Matrix3::from_diagonal(&Vector3::new(0.13, 0.13, 0.02)), 1e-14));
    let s = sphere_inertia(5.0, 0.2);
    assert!(mclose(&s, &(Matrix3::identity() * 0.08), 1e-14));
}

#[test]
fn cube_is_isotropic_and_box_sampled_by_point_masses_converges() {
    let cube = box_inertia(3.0, Vector3::new(0.5, 0.5, 0.5));
    assert!(mclose(&cube, &(Matrix3::identity() * (3.0 * 0.25 / 6.0)), 1e-14));
    // A box sampled on an n³ grid (each sample a point mass).
    let (m, size, n) = (2.0, Vector3::new(0.3, 0.5, 0.7), 40);
    let mut pts = Vec::with_capacity(n * n * n);
    for i in 0..n {
        for j in 0..n {
            for k in 0..n {
                let f = |idx: usize, a: f64| -a / 2.0 + (idx as f64 + 0.5) * a / n as f64;
                pts.push((m / (n * n * n) as f64, Vector3::new(f(i, size.x), f(j, size.y), f(k, size.z))));
            }
        }
    }
    assert!(mclose(&cloud_inertia(&pts, &Vector3::zeros()), &box_inertia(m, size), 1e-3));
}

#[test]
fn thin_disc_and_sphere_relations_hold() {
    // A thin disc (cylinder with L → 0): I_xx + I_yy = I_zz (perpendicular-axis theorem).
    let d = cylinder_inertia(2.0, 0.3, 1e-9);
    assert!(close(d[(0, 0)] + d[(1, 1)], d[(2, 2)], 1e-12));
    // A sphere of radius r has less inertia than the circumscribing cube (side 2r) of equal
    // mass: 2mr²/5 < m(2r)²/6 = 2mr²/3.
    let (m, r) = (1.0, 0.4);
    assert!(sphere_inertia(m, r)[(0, 0)] < box_inertia(m, Vector3::repeat(2.0 * r))[(0, 0)]);
}

#[test]
fn parallel_axis_full_tensor_equals_point_mass_sum_about_any_point() {
    let mut rng = Rng(0xA11CE);
    for _ in 0..20 {
        let pts: Vec<_> = (0..30).map(|_| (rng.uniform(0.1, 2.0), rng.vec3(1.0))).collect();
        let mass: f64 = pts.iter().map(|p| p.0).sum();
        let com = pts.iter().fold(Vector3::zeros(), |a, (m, r)| a + r * *m) / mass;
        let i_g = cloud_inertia(&pts, &com);
        let o = rng.vec3(2.0);
        let i_o = cloud_inertia(&pts, &o);
        assert!(mclose(&parallel_axis(&i_g, mass, &(com - o)), &i_o, 1e-12));
        // Sign of r does not matter; the inverse recovers I_G.
        assert!(mclose(&parallel_axis(&i_g, mass, &(o - com)), &i_o, 1e-12));
        assert!(mclose(&parallel_axis_to_com(&i_o, mass, &(com - o)), &i_g, 1e-10));
        // Off-diagonal products of inertia appear: not just m d² on the diagonal.
        let body = RigidBodyInertia::new(mass, com, i_g).unwrap();
        assert!(mclose(&body.inertia_about(&o), &i_o, 1e-12));
    }
}

#[test]
fn combined_bodies_equal_the_union_of_their_point_masses() {
    let mut rng = Rng(0xC0FFEE);
    let a: Vec<_> = (0..10).map(|_| (rng.uniform(0.1, 2.0), rng.vec3(1.0))).collect();
    let b: Vec<_> = (0..10).map(|_| (rng.uniform(0.1, 2.0), rng.vec3(1.0) + Vector3::new(1.0, 0.0, 0.0))).collect();
    let body = |pts: &[(f64, Vector3<f64>)]| {
        let m: f64 = pts.iter().map(|p| p.0).sum();
        let c = pts.iter().fold(Vector3::zeros(), |acc, (mi, r)| acc + r * *mi) / m;
        RigidBodyInertia { mass: m, com: c, inertia: cloud_inertia(pts, &c) }
    };
    let all: Vec<_> = a.iter().chain(&b).cloned().collect();
    let (ab, expect) = (body(&a).combined(&body(&b)), body(&all));
    assert!(close(ab.mass, expect.mass, 1e-14));
    assert!((ab.com - expect.com).norm() < 1e-14);
    assert!(mclose(&ab.inertia, &expect.inertia, 1e-12));
}

#[test]
fn rotated_tensor_keeps_trace_determinant_and_principal_moments() {
    let mut rng = Rng(0xB0B);
    for _ in 0..20 {
        // A random physical tensor: box rotated arbitrarily and shifted.
        let i = rotate_inertia(&rng.rotation(), &box_inertia(rng.uniform(0.5, 5.0), rng.vec3(1.0).abs()));
        let rot = rng.rotation();
        let ir = rotate_inertia(&rot, &i);
        assert!(close(ir.trace(), i.trace(), 1e-13));
        assert!((ir.determinant() - i.determinant()).abs() <= 1e-12 * i.amax().powi(3));
        let (p, pr) = (principal_moments(&i), principal_moments(&ir));
        for k in 0..3 {
            assert!((p[k] - pr[k]).abs() <= 1e-13 * i.amax());
        }
        // Rotating back recovers the tensor; the rotated tensor is that of the rotated point cloud.
        assert!(mclose(&rotate_inertia(&rot.transpose(), &ir), &i, 1e-13));
        let pts: Vec<_> = (0..8).map(|_| (rng.uniform(0.1, 1.0), rng.vec3(1.0))).collect();
        let rotated: Vec<_> = pts.iter().map(|(m, r)| (*m, rot * r)).collect();
        let o = Vector3::zeros();
        assert!(mclose(&rotate_inertia(&rot, &cloud_inertia(&pts, &o)), &cloud_inertia(&rotated, &o), 1e-13));
        // Shift then rotate keeps the physical rules.
        let body = RigidBodyInertia { mass: 2.0, com: rng.vec3(0.5), inertia: i }.transformed(&rot, &rng.vec3(1.0));
        assert!(body.check_physically_realisable().is_ok());
        assert!(close(body.inertia.trace(), i.trace(), 1e-13));
    }
}

#[test]
fn realisability_check_names_the_broken_rule() {
    let good = box_inertia(1.0, Vector3::new(0.1, 0.2, 0.3));
    assert!(is_physically_realisable(1.0, &good));
    // A thin rod (one principal moment zero) and a flat plate (I_a + I_b = I_c) are limits that pass.
    assert!(is_physically_realisable(1.0, &Matrix3::from_diagonal(&Vector3::new(0.0, 0.1, 0.1))));
    assert!(is_physically_realisable(1.0, &box_inertia(1.0, Vector3::new(0.3, 0.2, 0.0))));
    assert_eq!(check_physically_realisable(0.0, &good), Err(InertiaViolation::NonPositiveMass { mass: 0.0 }));
    let mut asym = good;
    asym[(0, 1)] = 1e-3;
    assert!(matches!(check_physically_realisable(1.0, &asym), Err(InertiaViolation::NotSymmetric { .. })));
    let neg = Matrix3::from_diagonal(&Vector3::new(-0.01, 0.1, 0.1));
    assert!(matches!(check_physically_realisable(1.0, &neg), Err(InertiaViolation::NotPositiveSemidefinite { .. })));
    let tri = rotate_inertia(
        &Rotation3::from_euler_angles(0.3, 0.2, 0.1).into_inner(),
        &Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, 3.0)),
    );
    match check_physically_realisable(1.0, &tri) {
        Err(InertiaViolation::TriangleInequality { principal_moments: p }) => {
            assert!((p[0] - 1.0).abs() < 1e-12 && (p[2] - 3.0).abs() < 1e-12)
        }
        other => panic!("expected triangle inequality, got {other:?}"),
    }
    let mut nan = good;
    nan[(2, 2)] = f64::NAN;
    assert_eq!(check_physically_realisable(1.0, &nan), Err(InertiaViolation::NonFinite));
    // The analytic library accepts a PSD tensor that is not a physical body (lumped rotor inertia).
    assert!(RigidBodyInertia::new(0.0, Vector3::zeros(), Matrix3::from_diagonal(&Vector3::new(0.0, 0.0, 0.35))).is_ok());
    assert!(RigidBodyInertia::new(1.0, Vector3::zeros(), neg).is_err());
    assert!(RigidBodyInertia::new(1.0, Vector3::zeros(), asym).is_err());
    assert!(RigidBodyInertia::new(-1.0, Vector3::zeros(), good).is_err());
}

/// Rotation R(t) = exp(t [a]) exp(t² [b]), angular velocity ω = vee(Ṙ Rᵀ) (base frame).
fn motion(t: f64, a: Vector3<f64>, b: Vector3<f64>) -> Matrix3<f64> {
    (Rotation3::from_scaled_axis(a * t) * Rotation3::from_scaled_axis(b * t * t)).into_inner()
}

fn omega_at(t: f64, a: Vector3<f64>, b: Vector3<f64>) -> Vector3<f64> {
    let h = 1e-6;
    let rd = (motion(t + h, a, b) - motion(t - h, a, b)) / (2.0 * h);
    let w = rd * motion(t, a, b).transpose();
    Vector3::new(w[(2, 1)] - w[(1, 2)], w[(0, 2)] - w[(2, 0)], w[(1, 0)] - w[(0, 1)]) * 0.5
}

#[test]
fn euler_equation_equals_rate_of_angular_momentum_in_base_and_body_frames() {
    let (a, b) = (Vector3::new(0.4, -1.1, 0.7), Vector3::new(0.9, 0.3, -0.5));
    let i_body = box_inertia(2.0, Vector3::new(0.2, 0.5, 0.9));
    let t = 0.8;
    // Angular momentum about the COM in the base frame, L = R I Rᵀ ω; n = dL/dt.
    let l = |t: f64| rotate_inertia(&motion(t, a, b), &i_body) * omega_at(t, a, b);
    let h = 1e-4;
    let n_fd = (l(t + h) - l(t - h)) / (2.0 * h);
    let w = omega_at(t, a, b);
    let wd = (omega_at(t + h, a, b) - omega_at(t - h, a, b)) / (2.0 * h);
    let r = motion(t, a, b);
    let n_base = euler_moment(&rotate_inertia(&r, &i_body), &w, &wd);
    assert!((n_base - n_fd).norm() < 1e-5 * n_fd.norm(), "{n_base} vs {n_fd}");
    // Body frame: the same moment expressed in body axes.
    let n_body = euler_moment(&i_body, &(r.transpose() * w), &(r.transpose() * wd));
    assert!((r * n_body - n_base).norm() < 1e-12 * n_base.norm());
}

#[test]
fn euler_equation_needs_no_moment_for_steady_spin_about_a_principal_axis() {
    let i = box_inertia(1.0, Vector3::new(0.1, 0.4, 0.7));
    assert_eq!(euler_moment(&i, &Vector3::new(0.0, 5.0, 0.0), &Vector3::zeros()), Vector3::zeros());
    // Off-principal steady spin needs the gyroscopic moment ω × I ω ≠ 0.
    let w = Vector3::new(1.0, 2.0, 0.0);
    assert!(euler_moment(&i, &w, &Vector3::zeros()).norm() > 1e-3);
}

#[test]
fn newton_force_is_mass_times_com_acceleration() {
    assert_eq!(newton_force(2.0, &Vector3::new(1.0, -3.0, 0.5)), Vector3::new(2.0, -6.0, 1.0));
}

#[test]
fn rigid_body_kinetic_energy_matches_point_mass_sum() {
    let mut rng = Rng(0xDEAD);
    let pts: Vec<_> = (0..20).map(|_| (rng.uniform(0.1, 2.0), rng.vec3(1.0))).collect();
    let mass: f64 = pts.iter().map(|p| p.0).sum();
    let com = pts.iter().fold(Vector3::zeros(), |a, (m, r)| a + r * *m) / mass;
    let body = RigidBodyInertia { mass, com, inertia: cloud_inertia(&pts, &com) };
    let (v, w) = (rng.vec3(1.0), rng.vec3(2.0));
    // Velocity of each point: v_G + ω × (r − r_G).
    let t: f64 = pts.iter().map(|(m, r)| 0.5 * m * (v + w.cross(&(r - com))).norm_squared()).sum();
    assert!(close(body.kinetic_energy(&v, &w), t, 1e-12));
}
