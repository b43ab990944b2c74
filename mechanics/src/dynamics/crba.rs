//! §6.4.2 inertia matrix M(q) of any serial chain by the composite-rigid-body
//! algorithm (Walker–Orin method 3, Featherstone's CRBA), in joint-frame
//! (local) coordinates.
//!
//! The kinetic energy is T = ½ Σ_i v_iᵀ I_i v_i with the spatial velocity of
//! link i v_i = Σ_{j≤i} S_j q̇_j, so M_jk = S_jᵀ Ic_k S_k for j ≤ k, where
//! Ic_k = Σ_{i≥k} I_i is the composite inertia of links k…n. Every quantity
//! of link k is kept in its joint frame F_k (see [`super::data`]), where the
//! motion subspace is the z axis, S_k = `[0; e_z]` (revolute) or `[e_z; 0]`
//! (prismatic). One inward pass, k = n … 1:
//! - Ic_k = I_k + ᵏX_{k+1} Ic_{k+1}, the child's composite carried into F_k
//!   (a spatial inertia about F_k's origin: mass, first moment, 3×3);
//! - F_k = Ic_k S_k (a column of Ic_k, no arithmetic), M_kk = S_kᵀ F_k;
//! - F carried up the chain, F ← ʲ⁻¹X_jᵀ F, M_{j−1,k} = S_{j−1}ᵀ F (the z
//!   component of its moment or force).
//!
//! For a DH placement Tx(a) Rx(α) Rz(θ) Tz(d) each carry is two shifts along
//! one axis, one turn about z and a twist about x that, for α ∈ {0, ±π/2, π},
//! is moves and signs only ([`Twist`]); other placements use the general
//! rotation and translation. Fewer operations than summing the links'
//! inertias in reference axes (the world-frame form: R I Rᵀ and a parallel
//! axis shift for every link, a 6-vector dot product for every M_jk), and
//! no 6×6 matrix anywhere. The unit-vector method of §6.4.2 is
//! [`super::rnea::mass_matrix_unit_vector`]; both agree to rounding.

use nalgebra::{DMatrix, Matrix3, Vector3};

use super::data::{BodyInertia, CrbaConst, CrbaStep, DynamicsData, Place, Twist};
use crate::chain::Model;
use crate::error::ModelError;

/// sin x and cos x within 2 ulp of `f64::sin_cos` (the CRBA's one
/// transcendental per revolute joint, inlined: the libm call took about a
/// third of the algorithm's time). Reduction to
/// r = x − k π/2, |r| ≤ π/4, with π/2 in three parts (Cody–Waite: the first
/// two of 33 bits, so that k·part is exact for |k| < 2²⁰), then the fdlibm
/// kernels of sin and cos on r (|error| < 2⁻⁵⁸) and the quadrant k mod 4.
/// Arguments beyond 10⁵ rad, and NaN, go to `f64::sin_cos`.
#[inline(always)]
fn sin_cos(x: f64) -> (f64, f64) {
    if !(x.abs() <= 1.0e5) {
        return x.sin_cos();
    }
    const FRAC_2_PI: f64 = std::f64::consts::FRAC_2_PI;
    // 1.5·2⁵²: adding it rounds to an integer (round to nearest), held in the low bits.
    const SHIFT: f64 = 6_755_399_441_055_744.0;
    // fdlibm's constants (e_rem_pio2.c, k_sin.c, k_cos.c), bit for bit: π/2 =
    // PIO2_1 + PIO2_2 + PIO2_2T, and the kernels' polynomial coefficients.
    const PIO2_1: f64 = f64::from_bits(0x3FF9_21FB_5440_0000);
    const PIO2_2: f64 = f64::from_bits(0x3DD0_B461_1A60_0000);
    const PIO2_2T: f64 = f64::from_bits(0x3BA3_198A_2E03_7073);
    const S1: f64 = f64::from_bits(0xBFC5_5555_5555_5549);
    const S2: f64 = f64::from_bits(0x3F81_1111_1110_F8A6);
    const S3: f64 = f64::from_bits(0xBF2A_01A0_19C1_61D5);
    const S4: f64 = f64::from_bits(0x3EC7_1DE3_57B1_FE7D);
    const S5: f64 = f64::from_bits(0xBE5A_E5E6_8A2B_9CEB);
    const S6: f64 = f64::from_bits(0x3DE5_D93A_5ACF_D57C);
    const C1: f64 = f64::from_bits(0x3FA5_5555_5555_554C);
    const C2: f64 = f64::from_bits(0xBF56_C16C_16C1_5177);
    const C3: f64 = f64::from_bits(0x3EFA_01A0_19CB_1590);
    const C4: f64 = f64::from_bits(0xBE92_7E4F_809C_52AD);
    const C5: f64 = f64::from_bits(0x3E21_EE9E_BDB4_B1C4);
    const C6: f64 = f64::from_bits(0xBDA8_FAE9_BE88_38D4);
    let t = x * FRAC_2_PI + SHIFT;
    let k = t.to_bits();
    let kf = t - SHIFT;
    let r = ((x - kf * PIO2_1) - kf * PIO2_2) - kf * PIO2_2T;
    let z = r * r;
    // The kernels' polynomials in z by Estrin's scheme (pairs, then z², z⁴):
    // a shorter dependency chain than Horner's.
    let (z2, z4) = (z * z, (z * z) * (z * z));
    let p_sin = ((S1 + z * S2) + z2 * (S3 + z * S4)) + z4 * (S5 + z * S6);
    let p_cos = ((C1 + z * C2) + z2 * (C3 + z * C4)) + z4 * (C5 + z * C6);
    let ps = r + (z * r) * p_sin;
    let hz = 0.5 * z;
    let w = 1.0 - hz;
    let pc = w + (((1.0 - w) - hz) + z2 * p_cos);
    // Quadrant k mod 4: (s, c) = (ps, pc), (pc, −ps), (−ps, −pc), (−pc, ps).
    let swap = (k & 1).wrapping_neg();
    let (ps, pc) = (ps.to_bits(), pc.to_bits());
    let s = (ps & !swap) | (pc & swap);
    let c = (pc & !swap) | (ps & swap);
    (f64::from_bits(s ^ ((k & 2) << 62)), f64::from_bits(c ^ ((k.wrapping_add(1) & 2) << 62)))
}

/// Shift of a spatial inertia's reference point: the old origin lies at
/// t e_x in the new frame (same axes). With h' = h + m p, g = h + h':
/// I' = I + (p·g) 1 − (p h'ᵀ + h pᵀ).
#[inline(always)]
fn shift_x(b: &mut BodyInertia, t: f64) {
    let [hx, hy, hz] = b.h;
    let g = t * (2.0 * hx + b.m * t);
    b.i[1] += g;
    b.i[2] += g;
    b.i[3] -= t * hy;
    b.i[4] -= t * hz;
    b.h[0] = hx + b.m * t;
}

/// As [`shift_x`], the old origin at t e_z.
#[inline(always)]
fn shift_z(b: &mut BodyInertia, t: f64) {
    let [hx, hy, hz] = b.h;
    let g = t * (2.0 * hz + b.m * t);
    b.i[0] += g;
    b.i[1] += g;
    b.i[4] -= t * hx;
    b.i[5] -= t * hy;
    b.h[2] = hz + b.m * t;
}

/// Turn of a spatial inertia by Rz(θ) (c, s = cos θ, sin θ): h ← R h, I ← R I Rᵀ.
#[inline(always)]
fn turn_z(b: &mut BodyInertia, c: f64, s: f64) {
    let [hx, hy, _] = b.h;
    b.h[0] = c * hx - s * hy;
    b.h[1] = s * hx + c * hy;
    let [ixx, iyy, _, ixy, ixz, iyz] = b.i;
    // cos 2θ, sin 2θ: the xy block turns by 2θ about its mean.
    let (c2, s2) = (c * c - s * s, 2.0 * c * s);
    let mean = 0.5 * (ixx + iyy);
    let half = 0.5 * (ixx - iyy);
    let xx = mean + half * c2 - ixy * s2;
    b.i[0] = xx;
    b.i[1] = (ixx + iyy) - xx;
    b.i[3] = half * s2 + ixy * c2;
    b.i[4] = c * ixz - s * iyz;
    b.i[5] = s * ixz + c * iyz;
}

/// Turn of a spatial inertia by the twist Rx(α).
#[inline(always)]
fn twist_inertia(b: &mut BodyInertia, twist: Twist) {
    let [hx, hy, hz] = b.h;
    let [ixx, iyy, izz, ixy, ixz, iyz] = b.i;
    match twist {
        Twist::Zero => {}
        Twist::Quarter { sa } => {
            b.h = [hx, -sa * hz, sa * hy];
            b.i = [ixx, izz, iyy, -sa * ixz, sa * ixy, -iyz];
        }
        Twist::Half => {
            b.h = [hx, -hy, -hz];
            b.i = [ixx, iyy, izz, -ixy, -ixz, iyz];
        }
        Twist::General { ca, sa } => {
            b.h = [hx, ca * hy - sa * hz, sa * hy + ca * hz];
            let (c2, s2) = (ca * ca - sa * sa, 2.0 * ca * sa);
            let mean = 0.5 * (iyy + izz);
            let half = 0.5 * (iyy - izz);
            let yy = mean + half * c2 - iyz * s2;
            b.i = [ixx, yy, (iyy + izz) - yy, ca * ixy - sa * ixz, sa * ixy + ca * ixz, half * s2 + iyz * c2];
        }
    }
}

/// Turn of a 3-vector by the twist Rx(α).
#[inline(always)]
fn twist_vector(v: [f64; 3], twist: Twist) -> [f64; 3] {
    let [x, y, z] = v;
    match twist {
        Twist::Zero => v,
        Twist::Quarter { sa } => [x, -sa * z, sa * y],
        Twist::Half => [x, -y, -z],
        Twist::General { ca, sa } => [x, ca * y - sa * z, sa * y + ca * z],
    }
}

#[inline(always)]
fn mat_vec(r: &Matrix3<f64>, v: [f64; 3]) -> [f64; 3] {
    let w = r * Vector3::from(v);
    [w.x, w.y, w.z]
}

/// Carries a spatial inertia from F_k into F_{k−1} (placement `step` of
/// F_k in F_{k−1}).
#[inline(always)]
fn inertia_to_parent(b: &mut BodyInertia, lc: &CrbaConst, step: &CrbaStep) {
    if lc.dh {
        shift_z(b, step.d);
        turn_z(b, step.c, step.s);
        twist_inertia(b, lc.twist);
        shift_x(b, lc.a);
    } else {
        // h ← R h, I ← R I Rᵀ, then the shift to the origin of F_{k−1}: the old
        // origin at p.
        let r = &step.r;
        let [ixx, iyy, izz, ixy, ixz, iyz] = b.i;
        let i = Matrix3::new(ixx, ixy, ixz, ixy, iyy, iyz, ixz, iyz, izz);
        let t = r * i * r.transpose();
        let h = mat_vec(r, b.h);
        let p = step.p;
        let hn = [h[0] + b.m * p.x, h[1] + b.m * p.y, h[2] + b.m * p.z];
        let g = [h[0] + hn[0], h[1] + hn[1], h[2] + hn[2]];
        let pg = p.x * g[0] + p.y * g[1] + p.z * g[2];
        b.i = [
            t[(0, 0)] + pg - p.x * g[0],
            t[(1, 1)] + pg - p.y * g[1],
            t[(2, 2)] + pg - p.z * g[2],
            t[(0, 1)] - (p.x * hn[1] + h[0] * p.y),
            t[(0, 2)] - (p.x * hn[2] + h[0] * p.z),
            t[(1, 2)] - (p.y * hn[2] + h[1] * p.z),
        ];
        b.h = hn;
    }
}

/// Carries a spatial force (f, n about the origin) from F_k into F_{k−1}
/// (placement `step` of F_k in F_{k−1}).
#[inline(always)]
fn force_to_parent(f: &mut [f64; 3], n: &mut [f64; 3], lc: &CrbaConst, step: &CrbaStep) {
    if lc.dh {
        let (c, s, d, a) = (step.c, step.s, step.d, lc.a);
        // Tz(d): n += d e_z × f; Rz(θ); Rx(α); Tx(a): n += a e_x × f.
        let (nx, ny) = (n[0] - d * f[1], n[1] + d * f[0]);
        let fr = [c * f[0] - s * f[1], s * f[0] + c * f[1], f[2]];
        let nr = [c * nx - s * ny, s * nx + c * ny, n[2]];
        let ft = twist_vector(fr, lc.twist);
        let nt = twist_vector(nr, lc.twist);
        *f = ft;
        *n = [nt[0], nt[1] - a * ft[2], nt[2] + a * ft[1]];
    } else {
        // f ← r f, n ← r n + p × (r f).
        let p = &step.p;
        let fr = mat_vec(&step.r, *f);
        let nr = mat_vec(&step.r, *n);
        *f = fr;
        *n = [nr[0] + p.y * fr[2] - p.z * fr[1], nr[1] + p.z * fr[0] - p.x * fr[2], nr[2] + p.x * fr[1] - p.y * fr[0]];
    }
}

/// Adds link k's own inertia to the composite of links k+1…n (already in
/// F_k); returns F_k = Ic_k S_k as (f, n) and M_kk = S_kᵀ F_k.
#[inline(always)]
fn composite(ic: &mut BodyInertia, lc: &CrbaConst) -> ([f64; 3], [f64; 3], f64) {
    let own = &lc.body;
    ic.m += own.m;
    for (a, b) in ic.h.iter_mut().zip(&own.h) {
        *a += b;
    }
    for (a, b) in ic.i.iter_mut().zip(&own.i) {
        *a += b;
    }
    // S_k = [0; e_z] (revolute) or [e_z; 0] (prismatic): F_k is a column of Ic_k.
    let [hx, hy, _] = ic.h;
    if lc.prismatic {
        ([0.0, 0.0, ic.m], [hy, -hx, 0.0], ic.m)
    } else {
        ([-hy, hx, 0.0], [ic.i[4], ic.i[5], ic.i[2]], ic.i[2])
    }
}

/// §6.4.2 inertia matrix M(q) [kg·m² (revolute–revolute), kg·m, kg] by the
/// composite-rigid-body algorithm, written into the n×n matrix `m` (symmetric
/// positive definite for a valid chain, exactly symmetric). Allocation-free;
/// errors on wrong lengths of `q`, `m` or the workspace.
pub fn crba(model: &Model, data: &mut DynamicsData, q: &[f64], m: &mut DMatrix<f64>) -> Result<(), ModelError> {
    data.check(model, &[("q", q.len()), ("mass matrix rows", m.nrows()), ("mass matrix columns", m.ncols())])?;
    let n = data.links.len();
    let (links, consts, steps) = (&data.links[..n], &data.crba_const[..n], &mut data.crba_step[..n]);
    // Placement of every F_k in F_{k−1} for q.
    for ((lc, step), &qk) in links.iter().zip(steps.iter_mut()).zip(&q[..n]).rev() {
        match lc.place {
            Place::Dh { theta0, ct, st, d0, .. } => {
                let ((s, c), d) = if lc.prismatic { ((st, ct), d0 + qk) } else { (sin_cos(theta0 + qk), d0) };
                step.c = c;
                step.s = s;
                step.d = d;
            }
            Place::General { .. } => (step.r, step.p) = lc.relative(qk),
        }
    }
    let steps = &*steps;
    let out = &mut m.as_mut_slice()[..n * n];
    // Composite inertia of links k…n in F_k.
    let mut ic = BodyInertia::default();
    for k in (0..n).rev() {
        let (mut f, mut nn, mkk) = composite(&mut ic, &consts[k]);
        out[k * n + k] = mkk;
        if k == 0 {
            break;
        }
        // F_k up the chain, into F_j: M_jk = S_jᵀ F (z of the force or of the
        // moment); into F_0 only that component is needed.
        for j in (1..k).rev() {
            force_to_parent(&mut f, &mut nn, &consts[j + 1], &steps[j + 1]);
            let mjk = if consts[j].prismatic { f[2] } else { nn[2] };
            out[k * n + j] = mjk;
            out[j * n + k] = mjk;
        }
        force_to_parent(&mut f, &mut nn, &consts[1], &steps[1]);
        let m0k = if consts[0].prismatic { f[2] } else { nn[2] };
        out[k * n] = m0k;
        out[k] = m0k;
        inertia_to_parent(&mut ic, &consts[k], &steps[k]);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use std::f64::consts::{FRAC_PI_2, PI};

    use nalgebra::{DMatrix, Matrix3, Vector3};

    use super::{crba, sin_cos};
    use crate::chain::{Inertial, Joint, Model, Placement};
    use crate::dynamics::data::DynamicsData;
    use crate::dynamics::rnea::mass_matrix_unit_vector;
    use crate::transforms::Transform;

    struct Rng(u64);

    impl Rng {
        fn next(&mut self) -> f64 {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 7;
            self.0 ^= self.0 << 17;
            (self.0 >> 11) as f64 / (1u64 << 53) as f64
        }
        fn range(&mut self, lo: f64, hi: f64) -> f64 {
            lo + (hi - lo) * self.next()
        }
        fn pick(&mut self, n: usize) -> usize {
            ((self.next() * n as f64) as usize).min(n - 1)
        }
    }

    fn random_transform(rng: &mut Rng) -> Transform {
        let v = |rng: &mut Rng| rng.range(-0.4, 0.4);
        Transform::rz(rng.range(-PI, PI))
            * Transform::rx(rng.range(-PI, PI))
            * Transform::rz(rng.range(-PI, PI))
            * Transform::translation(v(rng), v(rng), v(rng))
    }

    /// Chains of every joint placement the workspace compiles: standard and
    /// modified DH with the twists 0, ±π/2, π and a general one, origin +
    /// axis, revolute and prismatic, offsets, a base transform, full inertias
    /// (massless links too). CRBA against the unit-vector method (n RNEA
    /// calls, another algorithm in other frames).
    #[test]
    fn crba_equals_the_unit_vector_method_for_every_placement_and_twist() {
        let mut rng = Rng(0x5DEE_CE66_D1CE_4E5B);
        for case in 0..120 {
            let n = 1 + case % 7;
            let mut b = Model::builder(format!("random {case}"));
            if case % 3 == 0 {
                b = b.base(random_transform(&mut rng));
            }
            for i in 0..n {
                let alpha = [0.0, FRAC_PI_2, -FRAC_PI_2, PI, -PI, rng.range(-PI, PI)][rng.pick(6)];
                let (a, d, theta) = (rng.range(-0.5, 0.5), rng.range(-0.5, 0.5), rng.range(-PI, PI));
                let placement = match rng.pick(3) {
                    0 => Placement::standard_dh(a, alpha, d, theta),
                    1 => Placement::modified_dh(a, alpha, d, theta),
                    _ => {
                        let axis = Vector3::new(rng.range(-1.0, 1.0), rng.range(-1.0, 1.0), rng.range(-1.0, 1.0));
                        let axis = [Vector3::x(), -Vector3::y(), Vector3::z(), axis][rng.pick(4)];
                        Placement::origin_axis(random_transform(&mut rng), axis)
                    }
                };
                let name = format!("q{i}");
                let joint = if rng.next() < 0.3 { Joint::prismatic(name, placement) } else { Joint::revolute(name, placement) };
                let r = random_transform(&mut rng).rot;
                let diag = Vector3::new(rng.range(0.0, 0.2), rng.range(0.0, 0.2), rng.range(0.0, 0.2));
                let inertia = r * Matrix3::from_diagonal(&diag) * r.transpose();
                let mass = if rng.next() < 0.1 { 0.0 } else { rng.range(0.1, 5.0) };
                let com = Vector3::new(rng.range(-0.3, 0.3), rng.range(-0.3, 0.3), rng.range(-0.3, 0.3));
                let inertia = (inertia + inertia.transpose()) * 0.5;
                b = b.joint(joint.with_offset(rng.range(-1.0, 1.0)).with_inertial(Inertial::new(mass, com, inertia)));
            }
            let model = b.build().unwrap();
            let mut data = DynamicsData::new(&model);
            for _ in 0..3 {
                let q: Vec<f64> = (0..n).map(|_| rng.range(-4.0, 4.0)).collect();
                let (mut want, mut got) = (DMatrix::zeros(n, n), DMatrix::zeros(n, n));
                mass_matrix_unit_vector(&model, &mut data, &q, &mut want).unwrap();
                crba(&model, &mut data, &q, &mut got).unwrap();
                let e = (&got - &want).norm() / want.norm().max(1e-300);
                assert!(e < 1e-12, "case {case}: CRBA vs unit-vector M rel {e:e}\n{got}{want}");
                assert_eq!(got, got.transpose(), "case {case}: not exactly symmetric");
            }
        }
    }

    /// Distance in units in the last place (u64::MAX across a sign change).
    fn ulps(a: f64, b: f64) -> u64 {
        if a == b {
            return 0;
        }
        let (a, b) = (a.to_bits() as i64, b.to_bits() as i64);
        if (a < 0) != (b < 0) {
            return u64::MAX;
        }
        a.abs_diff(b)
    }

    /// The inlined sin_cos against libm, relative (ulp) error everywhere,
    /// near the zeros of sin and cos too.
    #[test]
    fn sin_cos_within_two_ulp_of_libm() {
        let mut rng = Rng(0x9E37_79B9_7F4A_7C15);
        let mut xs: Vec<f64> = Vec::new();
        for _ in 0..200_000 {
            xs.push(rng.range(-20.0, 20.0));
            xs.push(rng.range(-1e5, 1e5));
        }
        // Around the multiples of π/4 (quadrant and reduction edges), and specials.
        for k in -400..=400 {
            let mut x = k as f64 * std::f64::consts::FRAC_PI_4;
            for _ in 0..20 {
                xs.push(x);
                xs.push(-x);
                x = f64::from_bits(x.to_bits() + 1);
            }
        }
        xs.extend([0.0, -0.0, 1e-300, -1e-300, 1e-8, 0.5, 1e5, -1e5, 1.5e5, -3e7, 1e300]);
        for &x in &xs {
            let (s, c) = sin_cos(x);
            let (s0, c0) = x.sin_cos();
            let (es, ec) = (ulps(s, s0), ulps(c, c0));
            assert!(es <= 2 && ec <= 2, "x = {x:e}: sin {s:e} vs {s0:e} ({es} ulp), cos {c:e} vs {c0:e} ({ec} ulp)");
        }
        assert!(sin_cos(f64::NAN).0.is_nan() && sin_cos(f64::INFINITY).1.is_nan());
    }
}
