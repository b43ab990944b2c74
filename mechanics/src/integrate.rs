//! §6 fixed-step integrators of the equation of motion M q̈ + h + g = τ for
//! model-side trajectories (e.g. replaying a simulation's inputs on the
//! analytic model): classical Runge–Kutta 4, explicit midpoint (RK2) and
//! semi-implicit (symplectic) Euler, over any [`Dynamics`] model.
//!
//! The state is (q, q̇), advanced in place by one step of length h \[s\]. q̈ comes
//! from [`dynamics::forward_dynamics`](crate::dynamics::forward_dynamics)
//! (Cholesky of M). All scratch space lives in an [`IntegratorWork`] made once;
//! a step allocates nothing.

use crate::dynamics::{forward_dynamics, Dynamics, ForwardDynamicsWork};
use crate::error::ModelError;

/// Reusable buffers of the integrators for an n-joint model.
#[derive(Debug, Clone)]
pub struct IntegratorWork {
    fd: ForwardDynamicsWork,
    /// Stage positions and velocities.
    qs: Vec<f64>,
    qds: Vec<f64>,
    /// Stage torque.
    tau: Vec<f64>,
    /// RK4 stage derivatives: k_q = q̇ of the stage, k_qd = q̈ of the stage.
    kq: [Vec<f64>; 4],
    kqd: [Vec<f64>; 4],
}

impl IntegratorWork {
    /// Buffers for an n-joint model.
    pub fn new(n: usize) -> Self {
        let z = || vec![0.0; n];
        IntegratorWork {
            fd: ForwardDynamicsWork::new(n),
            qs: z(),
            qds: z(),
            tau: z(),
            kq: [z(), z(), z(), z()],
            kqd: [z(), z(), z(), z()],
        }
    }

    /// Number of joints these buffers are for.
    pub fn dof(&self) -> usize {
        self.qs.len()
    }
}

/// Which fixed-step scheme [`Integrator::step`] applies.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Integrator {
    /// Classical 4th-order Runge–Kutta ([`rk4_step`]): global error O(h⁴).
    Rk4,
    /// Semi-implicit (symplectic) Euler ([`semi_implicit_euler_step`]): the
    /// scheme rapier uses; first order, energy error bounded for constant M.
    SemiImplicitEuler,
    /// Explicit midpoint (RK2, [`midpoint_step`]): second order; the scheme
    /// of the patched engine's `Midpoint` integrator (third_party/PATCHES.md).
    Midpoint,
}

impl Integrator {
    /// One step of length `h` \[s\] with torque `tau` held constant over the step.
    #[allow(clippy::too_many_arguments)]
    pub fn step<D: Dynamics>(
        self,
        model: &D,
        data: &mut D::Data,
        work: &mut IntegratorWork,
        h: f64,
        q: &mut [f64],
        qd: &mut [f64],
        tau: &[f64],
    ) -> Result<(), ModelError> {
        match self {
            Integrator::Rk4 => rk4_step(model, data, work, h, q, qd, tau),
            Integrator::SemiImplicitEuler => semi_implicit_euler_step(model, data, work, h, q, qd, tau),
            Integrator::Midpoint => midpoint_step(model, data, work, h, q, qd, tau),
        }
    }
}

fn check_len(what: &'static str, got: usize, expected: usize) -> Result<(), ModelError> {
    if got == expected {
        Ok(())
    } else {
        Err(ModelError::WrongLength { what, got, expected })
    }
}

fn check_entry<D: Dynamics>(model: &D, work: &IntegratorWork, q: &[f64], qd: &[f64]) -> Result<usize, ModelError> {
    let n = model.dof();
    check_len("q", q.len(), n)?;
    check_len("qd", qd.len(), n)?;
    check_len("integrator work", work.dof(), n)?;
    Ok(n)
}

/// Semi-implicit (symplectic) Euler step of length `h` \[s\], torque `tau`
/// constant over the step, advancing (q, q̇) in place:
/// q̇ₖ₊₁ = q̇ₖ + h q̈(qₖ, q̇ₖ, τ), qₖ₊₁ = qₖ + h q̇ₖ₊₁ (rapier's scheme).
/// Errors on wrong lengths or a singular M(q).
pub fn semi_implicit_euler_step<D: Dynamics>(
    model: &D,
    data: &mut D::Data,
    work: &mut IntegratorWork,
    h: f64,
    q: &mut [f64],
    qd: &mut [f64],
    tau: &[f64],
) -> Result<(), ModelError> {
    let n = check_entry(model, work, q, qd)?;
    check_len("tau", tau.len(), n)?;
    let qdd = &mut work.kqd[0];
    forward_dynamics(model, data, &mut work.fd, q, qd, tau, qdd)?;
    for i in 0..n {
        qd[i] += h * qdd[i];
        q[i] += h * qd[i];
    }
    Ok(())
}

/// Explicit midpoint (RK2) step of length `h` \[s\], torque `tau` constant
/// over the step, advancing (q, q̇) in place:
/// q̈₀ = q̈(qₖ, q̇ₖ, τ); q_m = qₖ + h/2 q̇ₖ, q̇_m = q̇ₖ + h/2 q̈₀;
/// q̇ₖ₊₁ = q̇ₖ + h q̈(q_m, q̇_m, τ), qₖ₊₁ = qₖ + h q̇_m. Global error O(h²).
/// Errors on wrong lengths or a singular M(q).
pub fn midpoint_step<D: Dynamics>(
    model: &D,
    data: &mut D::Data,
    work: &mut IntegratorWork,
    h: f64,
    q: &mut [f64],
    qd: &mut [f64],
    tau: &[f64],
) -> Result<(), ModelError> {
    let n = check_entry(model, work, q, qd)?;
    check_len("tau", tau.len(), n)?;
    forward_dynamics(model, data, &mut work.fd, q, qd, tau, &mut work.kqd[0])?;
    for i in 0..n {
        work.qs[i] = q[i] + 0.5 * h * qd[i];
        work.qds[i] = qd[i] + 0.5 * h * work.kqd[0][i];
    }
    forward_dynamics(model, data, &mut work.fd, &work.qs, &work.qds, tau, &mut work.kqd[1])?;
    for i in 0..n {
        qd[i] += h * work.kqd[1][i];
        q[i] += h * work.qds[i];
    }
    Ok(())
}

/// Classical RK4 step of length `h` \[s\] with torque `tau` held constant over
/// the step (zero-order hold, as a digital controller applies it), advancing
/// (q, q̇) in place. Errors on wrong lengths or a singular M(q).
pub fn rk4_step<D: Dynamics>(
    model: &D,
    data: &mut D::Data,
    work: &mut IntegratorWork,
    h: f64,
    q: &mut [f64],
    qd: &mut [f64],
    tau: &[f64],
) -> Result<(), ModelError> {
    let n = check_entry(model, work, q, qd)?;
    check_len("tau", tau.len(), n)?;
    rk4_core(model, data, work, 0.0, h, q, qd, &mut |_, _, _, out: &mut [f64]| out.copy_from_slice(tau))
}

/// Classical RK4 step of length `h` \[s\] from time `t` \[s\] with a torque law
/// τ(t, q, q̇) evaluated at every stage: `tau_fn(t, q, qd, tau_out)` writes τ
/// into `tau_out` (length dof). Advances (q, q̇) in place; errors on wrong
/// lengths or a singular M(q).
#[allow(clippy::too_many_arguments)]
pub fn rk4_step_with<D, F>(
    model: &D,
    data: &mut D::Data,
    work: &mut IntegratorWork,
    t: f64,
    h: f64,
    q: &mut [f64],
    qd: &mut [f64],
    mut tau_fn: F,
) -> Result<(), ModelError>
where
    D: Dynamics,
    F: FnMut(f64, &[f64], &[f64], &mut [f64]),
{
    check_entry(model, work, q, qd)?;
    rk4_core(model, data, work, t, h, q, qd, &mut tau_fn)
}

#[allow(clippy::too_many_arguments)]
fn rk4_core<D, F>(
    model: &D,
    data: &mut D::Data,
    work: &mut IntegratorWork,
    t: f64,
    h: f64,
    q: &mut [f64],
    qd: &mut [f64],
    tau_fn: &mut F,
) -> Result<(), ModelError>
where
    D: Dynamics,
    F: FnMut(f64, &[f64], &[f64], &mut [f64]) + ?Sized,
{
    let n = q.len();
    // Stage s evaluates the derivative at (q + c_s h k_q[s-1], q̇ + c_s h k_qd[s-1]).
    const C: [f64; 4] = [0.0, 0.5, 0.5, 1.0];
    for s in 0..4 {
        let IntegratorWork { fd, qs, qds, tau, kq, kqd } = work;
        if s == 0 {
            qs.copy_from_slice(q);
            qds.copy_from_slice(qd);
        } else {
            for i in 0..n {
                qs[i] = q[i] + C[s] * h * kq[s - 1][i];
                qds[i] = qd[i] + C[s] * h * kqd[s - 1][i];
            }
        }
        tau_fn(t + C[s] * h, qs, qds, tau);
        kq[s].copy_from_slice(qds);
        forward_dynamics(model, data, fd, qs, qds, tau, &mut kqd[s])?;
    }
    let (kq, kqd) = (&work.kq, &work.kqd);
    for i in 0..n {
        q[i] += h / 6.0 * (kq[0][i] + 2.0 * kq[1][i] + 2.0 * kq[2][i] + kq[3][i]);
        qd[i] += h / 6.0 * (kqd[0][i] + 2.0 * kqd[1][i] + 2.0 * kqd[2][i] + kqd[3][i]);
    }
    Ok(())
}
