//! §7.2 two-finger hand, controller pieces: the exact (null-space) grasp-force
//! solver agrees with the `clarabel` QP, including its infeasibility verdict;
//! best-effort forces stay in the cones; the Jacobian of an off-tip contact
//! point maps forces to the torques of virtual work; a grasp read from round
//! fingertips has its contacts on the rim.

use mechanics::hand::{two_finger_hand, HandError};
use mechanics::parallel::Branch;
use nalgebra::{Vector2, Vector3};

struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.next()
    }
}

#[test]
fn grasp_forces_exact_matches_clarabel_hand() {
    let hand = two_finger_hand();
    let mut rng = Rng(7);
    let (mut solved, mut refused, mut max_err) = (0, 0, 0.0f64);
    for _ in 0..300 {
        let centre = Vector2::new(rng.range(-0.02, 0.02), rng.range(0.07, 0.12));
        let angles = [std::f64::consts::PI + rng.range(-0.4, 0.4), rng.range(-0.4, 0.4)];
        let Ok(g) = hand.grasp_disk(centre, angles, [Branch::Plus, Branch::Minus]) else { continue };
        let w = hand.gravity_wrench() + Vector3::new(rng.range(-15.0, 15.0), rng.range(-30.0, 30.0), rng.range(-0.3, 0.3));
        match (hand.grasp_forces(&g, &w), hand.grasp_forces_exact(&g, &w)) {
            (Ok(a), Ok(b)) => {
                solved += 1;
                let err = (a.forces - b.forces).abs().max();
                max_err = max_err.max(err);
                assert!(err < 1e-5 * (1.0 + a.forces.abs().max()), "clarabel {} vs exact {}", a.forces, b.forces);
                assert!(hand.in_cones(&g, &b.forces, 1e-9));
                assert!((hand.grasp_matrix(&g) * b.forces + w).abs().max() < 1e-10);
            }
            (Err(HandError::Infeasible { .. }), Err(HandError::Infeasible { .. })) => {
                refused += 1;
                let be = hand.grasp_forces_best_effort(&g, &w).unwrap();
                assert!(hand.in_cones(&g, &be.forces, 1e-9), "best effort outside the cones: {}", be.forces);
                assert!((hand.grasp_matrix(&g) * be.forces + w).norm() > 1e-6, "best effort should not balance an infeasible wrench");
            }
            (a, b) => panic!("verdicts differ at w = {w:?}: clarabel {a:?}, exact {b:?}"),
        }
    }
    eprintln!("exact vs clarabel: {solved} solved (max |Δf| {max_err:.2e} N), {refused} infeasible in both");
    assert!(solved >= 50 && refused >= 20, "{solved} solved, {refused} refused");
}

#[test]
fn contact_point_jacobian_gives_virtual_work_torques_hand() {
    let hand = two_finger_hand();
    let f = &hand.fingers[0];
    let q = [1.9, -1.2];
    assert!((f.jacobian_at(&q, &f.fk(&q)) - f.jacobian(&q)).abs().max() < 1e-15);
    // A point 5 mm beyond the tip, rigidly on link 2: finite-difference velocity.
    let tip = f.fk(&q);
    let off = Vector2::new(0.003, -0.004);
    let point = |q: &[f64; 2]| {
        let (s, c) = (q[0] + q[1] - 0.7).sin_cos();
        let r = nalgebra::Matrix2::new(c, -s, s, c);
        f.fk(q) + r * off
    };
    let _ = tip;
    let p = point(&q);
    let j = f.jacobian_at(&q, &p);
    let h = 1e-7;
    for col in 0..2 {
        let mut qp = q;
        qp[col] += h;
        let mut qm = q;
        qm[col] -= h;
        let fd = (point(&qp) - point(&qm)) / (2.0 * h);
        assert!((fd - j.column(col)).norm() < 1e-7, "column {col}: {fd} vs {}", j.column(col));
    }
}

#[test]
fn grasp_from_round_tips_puts_contacts_on_the_rim_hand() {
    let hand = two_finger_hand();
    let rho = 0.005;
    let o = Vector2::new(0.004, 0.09);
    let tips = [o + Vector2::new(-(hand.object.radius + rho), 0.002), o + Vector2::new(hand.object.radius + rho, -0.001)];
    let g = hand.grasp_from_tips(o, &tips, [[0.0; 2]; 2]);
    for k in 0..2 {
        let c = g.contacts[k];
        assert!(((c.point - o).norm() - hand.object.radius).abs() < 1e-15);
        assert!((c.normal.norm() - 1.0).abs() < 1e-15);
        assert!(c.normal.dot(&(o - tips[k])) > 0.0);
    }
    // The gravity hold of this grasp is feasible and balanced.
    let sol = hand.grasp_forces_exact(&g, &hand.gravity_wrench()).unwrap();
    assert!((hand.grasp_matrix(&g) * sol.forces + hand.gravity_wrench()).abs().max() < 1e-12);
}
