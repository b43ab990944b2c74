//! SPEC §1 hardware chain: encoder quantisation, D/A saturation, driver
//! types, and the abnormal stop on each limit (the arm stays sane afterwards).

mod common;

use common::built;
use sim::{
    Actuator, ActuatorBank, ArmWorld, Dac, Driver, DriverMode, Encoder, JointSensors, Maintenance, Rig, SafetyLimits,
    StepOptions, StopCause, VelocitySource,
};

fn rr_world(q0: &[f64]) -> ArmWorld {
    ArmWorld::new(&built("planar_rr").spec, StepOptions::default(), q0, &[0.0, 0.0]).unwrap()
}

#[test]
fn encoder_reports_the_floor_quantised_angle() {
    let enc = Encoder::new(500, 4, 100.0).unwrap();
    let delta = enc.resolution();
    assert!((delta - std::f64::consts::TAU / (500.0 * 4.0 * 100.0)).abs() < 1e-18);
    let sensors = JointSensors::new(vec![Some(enc), Some(enc)], VelocitySource::Difference);
    let mut rig = Rig::new(rr_world(&[0.7, -1.1]), ActuatorBank::ideal(2), sensors, None, None, 1).unwrap();
    let mut q = [0.0; 2];
    let mut prev = [0.0; 2];
    prev.copy_from_slice(&rig.readings().q);
    for _ in 0..500 {
        rig.tick(&[0.0, 0.0], None).unwrap();
        rig.world.joint_positions(&mut q);
        let r = rig.readings();
        for i in 0..2 {
            assert_eq!(r.q[i].to_bits(), ((q[i] / delta).floor() * delta).to_bits());
            assert_eq!(r.counts[i], (q[i] / delta).floor() as i64);
            assert!(r.q[i] <= q[i] && q[i] - r.q[i] < delta);
            assert!((r.qd[i] - (r.q[i] - prev[i]) / 1e-3).abs() < 1e-9);
        }
        prev.copy_from_slice(&r.q);
    }
}

#[test]
fn dac_quantises_and_saturates() {
    let d = Dac::new(8, 5.0).unwrap();
    assert_eq!(d.convert(100.0), d.max_output());
    assert!(d.max_output() <= 5.0 && d.max_output() > 5.0 - 2.0 * d.lsb());
    assert_eq!(d.convert(-100.0), -5.0);
    for &u in &[1.23, -0.456, 3.999] {
        assert!((d.convert(u) - u).abs() <= d.lsb() / 2.0 + 1e-15);
    }
    // In the chain: a torque-type driver behind a ±2 N·m D/A applies at most 2 N·m.
    let dac = Dac::new(12, 2.0).unwrap();
    let act = Actuator { dac: Some(dac), driver: Driver::new(DriverMode::Torque { gain: 1.0 }, 50.0).unwrap() };
    let mut rig = Rig::new(rr_world(&[0.0, 0.0]), ActuatorBank::new(vec![act; 2]), JointSensors::exact(2), None, None, 1).unwrap();
    rig.tick(&[100.0, -100.0], None).unwrap();
    assert_eq!(rig.world.applied_torques(), &[dac.max_output(), -2.0]);
    assert!(Dac::new(0, 1.0).is_err() && Dac::new(8, 0.0).is_err());
}

#[test]
fn position_and_velocity_drivers_close_their_inner_loops() {
    let b = built("planar_rr");
    // Position type, PD inner loop: static deflection u − q = g(q)/kp.
    // Gains per joint: the light link 2 needs kd·dt/M22 well below 2 at 1 kHz.
    let kp = [400.0, 100.0];
    let pd = |kp: f64, kd: f64| Actuator { dac: None, driver: Driver::new(DriverMode::Position { kp, kd }, 100.0).unwrap() };
    let bank = ActuatorBank::new(vec![pd(kp[0], 30.0), pd(kp[1], 3.0)]);
    let mut rig = Rig::new(rr_world(&[0.0, 0.0]), bank, JointSensors::exact(2), None, None, 1).unwrap();
    let u = [0.4, 0.3];
    for _ in 0..4000 {
        rig.tick(&u, None).unwrap();
    }
    let q = rig.readings().q.clone();
    let g = common::gravity(&b.model, &q);
    eprintln!("position driver: q {q:?} q̇ {:?} applied {:?} g {g:?}", rig.readings().qd, rig.world.applied_torques());
    for i in 0..2 {
        assert!((u[i] - q[i] - g[i] / kp[i]).abs() < 1e-6, "joint {}: {} vs {}", i + 1, u[i] - q[i], g[i] / kp[i]);
    }
    // Velocity type, PI inner loop: tracks the commanded speed against gravity.
    let act = Actuator { dac: None, driver: Driver::new(DriverMode::Velocity { kv: 20.0, ki: 400.0 }, 200.0).unwrap() };
    let mut rig = Rig::new(rr_world(&[0.0, 0.0]), ActuatorBank::new(vec![act; 2]), JointSensors::exact(2), None, None, 1).unwrap();
    for _ in 0..1000 {
        rig.tick(&[0.5, 0.0], None).unwrap();
    }
    let qd = &rig.readings().qd;
    eprintln!("velocity driver after 1 s: q̇ = {qd:?} (command 0.5, 0)");
    assert!((qd[0] - 0.5).abs() < 2e-2 && qd[1].abs() < 2e-2, "{qd:?}");
}

/// Runs the RR rig until the stop fires (≤ 2 s), checks the cause, then 2 s
/// more with the drives cut: zero torque and a sane (finite, bounded) state.
fn stop_case(limits: SafetyLimits, command: [f64; 2], reference: Option<[f64; 2]>, q0: [f64; 2]) -> StopCause {
    let maint = Maintenance::new(limits, 2).unwrap();
    let act = Actuator { dac: None, driver: Driver::new(DriverMode::Torque { gain: 1.0 }, 1000.0).unwrap() };
    let mut rig =
        Rig::new(rr_world(&q0), ActuatorBank::new(vec![act; 2]), JointSensors::exact(2), None, Some(maint), 1).unwrap();
    let mut cause = None;
    for _ in 0..2000 {
        if let Some(ev) = rig.tick(&command, reference.as_ref().map(|r| &r[..])).unwrap() {
            eprintln!("{ev}");
            cause = Some(ev.cause);
            break;
        }
    }
    let cause = cause.expect("the abnormal stop did not fire");
    assert!(!rig.readings().drives_on);
    for _ in 0..2000 {
        rig.tick(&command, None).unwrap();
        assert_eq!(rig.world.applied_torques(), &[0.0, 0.0], "driver output not cut");
    }
    let r = rig.readings();
    assert!(r.q.iter().chain(&r.qd).all(|v| v.is_finite()) && r.qd.iter().all(|v| v.abs() < 30.0), "{r:?}");
    assert_eq!(rig.events().len(), 1);
    cause
}

#[test]
fn abnormal_stop_fires_on_each_limit() {
    let none = SafetyLimits::none(2);
    let mut l = none.clone();
    l.position[0] = (0.5, 2.0);
    assert!(matches!(stop_case(l, [0.0, 0.0], None, [0.7, -1.1]), StopCause::Position { joint: 1, .. }));
    let mut l = none.clone();
    l.velocity[1] = 1.0;
    assert!(matches!(stop_case(l, [0.0, 0.0], None, [0.7, -1.1]), StopCause::Velocity { joint: 2, .. }));
    let mut l = none.clone();
    l.effort[0] = 20.0;
    assert!(matches!(stop_case(l, [50.0, 0.0], None, [0.7, -1.1]), StopCause::Effort { joint: 1, .. }));
    let mut l = none.clone();
    l.tracking_error[0] = 0.1;
    assert!(matches!(stop_case(l, [0.0, 0.0], Some([0.7, -1.1]), [0.7, -1.1]), StopCause::TrackingError { joint: 1, .. }));
}

/// A stop's message reads right for a signed value against its symmetric band (`-3.2 > 3` was
/// wrong): velocity and effort print the signed value `outside ±limit`, naming the joint.
#[test]
fn stop_messages_read_right_for_negative_values() {
    let names = ["shoulder".to_string(), "elbow".to_string()];
    let ev = sim::StopEvent { time: 0.123, cause: StopCause::Velocity { joint: 2, value: -3.2, limit: 3.0 } };
    assert_eq!(ev.describe(&names), "t = 0.1230 s: abnormal stop, joint 2 (elbow) velocity -3.20000 outside ±3");
    let ev = sim::StopEvent { time: 1.5, cause: StopCause::Effort { joint: 1, value: -25.00005, limit: 25.0 } };
    assert_eq!(ev.to_string(), "t = 1.5000 s: abnormal stop, joint 1 effort -25.00005 outside ±25");
    // From a real stop: a negative command beyond the effort limit.
    let mut l = SafetyLimits::none(2);
    l.effort[0] = 20.0;
    let cause = stop_case(l, [-50.0, 0.0], None, [0.7, -1.1]);
    let StopCause::Effort { joint: 1, value, limit } = cause else { panic!("{cause:?}") };
    assert!(value < -limit, "{value} {limit}");
    assert!(sim::StopEvent { time: 0.0, cause }.to_string().contains(&format!("effort {value:.5} outside ±20")));
}

/// §1 A/D noise: `sim::Rng::gaussian` is standard normal (moments and tail
/// frequencies of 200 000 samples within 5σ of their sampling error), seeded
/// (the same seed, the same bits), and an A/D channel with noise σ reads a
/// constant with mean error ≈ 0 and spread √(σ² + LSB²/12).
#[test]
fn adc_noise_is_seeded_standard_normal() {
    let n = 200_000;
    let draw = |seed| {
        let mut rng = sim::Rng::new(seed);
        (0..n).map(|_| rng.gaussian()).collect::<Vec<f64>>()
    };
    let x = draw(42);
    let nf = n as f64;
    let mean = x.iter().sum::<f64>() / nf;
    let m2 = x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / nf;
    let m4 = x.iter().map(|v| (v - mean).powi(4)).sum::<f64>() / nf;
    let tail = |k: f64| x.iter().filter(|v| v.abs() > k).count() as f64 / nf;
    eprintln!("N(0,1) by ziggurat, {n} samples: mean {mean:.2e}, variance {m2:.4}, E x⁴ {m4:.3}, P(|x|>1,2,3) {:.4} {:.4} {:.5}", tail(1.0), tail(2.0), tail(3.0));
    assert!(mean.abs() < 5.0 / nf.sqrt(), "mean {mean}");
    assert!((m2 - 1.0).abs() < 5.0 * (2.0 / nf).sqrt(), "variance {m2}");
    assert!((m4 - 3.0).abs() < 5.0 * (96.0 / nf).sqrt(), "fourth moment {m4}");
    // Two-sided normal tails: 0.317311, 0.045500, 0.002700.
    for (k, p) in [(1.0, 0.317_310_5), (2.0, 0.045_500_3), (3.0, 0.002_699_8)] {
        assert!((tail(k) - p).abs() < 5.0 * (p * (1.0 - p) / nf).sqrt(), "P(|x| > {k}) = {} (normal {p})", tail(k));
    }
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<u64>>();
    assert_eq!(bits(&x), bits(&draw(42)), "the same seed gave other samples");
    assert_ne!(bits(&x[..100]), bits(&draw(43)[..100]), "another seed gave the same samples");
    // Through a 16-bit ±200 N channel with σ = 0.05 N.
    let adc = sim::Adc::new(16, 200.0, 0.05).unwrap();
    let mut rng = sim::Rng::new(7);
    let reads: Vec<f64> = (0..n).map(|_| adc.convert(12.3, &mut rng)).collect();
    let mean = reads.iter().sum::<f64>() / nf;
    let sd = (reads.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / nf).sqrt();
    let expected = (0.05f64.powi(2) + adc.lsb().powi(2) / 12.0).sqrt();
    eprintln!("16-bit ±200 N channel, σ = 0.05 N, at 12.3 N: mean error {:.2e} N, spread {sd:.5} N (expected {expected:.5})", mean - 12.3);
    assert!((mean - 12.3).abs() < 5.0 * expected / nf.sqrt() + 1e-12, "mean {mean}");
    assert!((sd / expected - 1.0).abs() < 0.02, "spread {sd} vs {expected}");
}
