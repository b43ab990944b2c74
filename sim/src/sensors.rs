//! §1 sensors of the controller hardware chain: joint angle through an
//! incremental encoder on the motor read by a pulse counter (pulses/rev,
//! ×1/×2/×4 decoding, gear ratio → quantised joint angle; velocity by
//! difference or from the engine), and a 6-axis hand force sensor through an
//! optional A/D converter (bits, range, seeded Gaussian noise).

use nalgebra::Vector6;

use crate::error::SimError;

/// §1 incremental encoder on the motor shaft, geared to the joint: the motor
/// turns `gear_ratio` times the joint (for a prismatic joint: motor rad per m
/// of travel). One joint-side count is
/// Δ = 2π / (pulses_per_rev · decoding · gear_ratio) [rad or m].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Encoder {
    /// Pulses per motor revolution (per channel).
    pub pulses_per_rev: u32,
    /// Edge decoding factor: 1, 2 or 4 (×4 = both edges of both channels A/B).
    pub decoding: u32,
    /// Motor angle / joint variable (N for an N:1 reducer) [rad/rad or rad/m].
    pub gear_ratio: f64,
}

impl Encoder {
    /// Checks pulses/rev ≥ 1, decoding ∈ {1, 2, 4}, gear ratio > 0.
    pub fn new(pulses_per_rev: u32, decoding: u32, gear_ratio: f64) -> Result<Encoder, SimError> {
        if pulses_per_rev == 0 {
            return Err(SimError::InvalidOption { name: "encoder.pulses_per_rev", value: 0.0, rule: "must be ≥ 1" });
        }
        if ![1, 2, 4].contains(&decoding) {
            return Err(SimError::InvalidOption { name: "encoder.decoding", value: decoding as f64, rule: "must be 1, 2 or 4" });
        }
        if !(gear_ratio.is_finite() && gear_ratio > 0.0) {
            return Err(SimError::InvalidOption { name: "encoder.gear_ratio", value: gear_ratio, rule: "must be > 0" });
        }
        Ok(Encoder { pulses_per_rev, decoding, gear_ratio })
    }

    /// Joint-side resolution Δ of one count [rad or m].
    pub fn resolution(&self) -> f64 {
        std::f64::consts::TAU / (self.pulses_per_rev as f64 * self.decoding as f64 * self.gear_ratio)
    }

    /// Pulse-counter value for joint variable `q` measured from the homed
    /// zero: ⌊q / Δ⌋ (an up/down counter of decoded edges started at a count
    /// boundary at q = 0).
    pub fn counts(&self, q: f64) -> i64 {
        (q / self.resolution()).floor() as i64
    }

    /// Joint variable reported for a counter value: counts · Δ [rad or m].
    pub fn angle(&self, counts: i64) -> f64 {
        counts as f64 * self.resolution()
    }

    /// The floor-quantised joint variable ⌊q / Δ⌋ · Δ [rad or m].
    pub fn quantise(&self, q: f64) -> f64 {
        self.read(q).1
    }

    /// [`Encoder::counts`] and [`Encoder::angle`] of joint variable `q` in one
    /// go (Δ computed once; the same values bit for bit).
    pub fn read(&self, q: f64) -> (i64, f64) {
        let delta = self.resolution();
        let counts = (q / delta).floor() as i64;
        (counts, counts as f64 * delta)
    }
}

/// How the joint velocity reading is formed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VelocitySource {
    /// Difference of successive encoder angles over the control period.
    Difference,
    /// The engine's joint velocity (an ideal tachometer).
    Engine,
}

/// The joint sensors of all n joints: encoders (or exact angles where `None`)
/// and the velocity source. Allocation-free per read.
#[derive(Debug, Clone, PartialEq)]
pub struct JointSensors {
    /// One optional encoder per joint (`None` = exact joint variable).
    pub encoders: Vec<Option<Encoder>>,
    /// Velocity reading.
    pub velocity: VelocitySource,
    counts: Vec<i64>,
    q: Vec<f64>,
    qd: Vec<f64>,
    primed: bool,
}

impl JointSensors {
    /// Sensors with the given encoders and velocity source.
    pub fn new(encoders: Vec<Option<Encoder>>, velocity: VelocitySource) -> JointSensors {
        let n = encoders.len();
        JointSensors { encoders, velocity, counts: vec![0; n], q: vec![0.0; n], qd: vec![0.0; n], primed: false }
    }

    /// Exact joint variables and engine velocities for n joints.
    pub fn exact(n: usize) -> JointSensors {
        JointSensors::new(vec![None; n], VelocitySource::Engine)
    }

    /// Reads the true state (q, q̇) at the end of a control period `dt` \[s\].
    pub fn read(&mut self, q_true: &[f64], qd_true: &[f64], dt: f64) {
        for i in 0..self.encoders.len() {
            let (c, q) = match self.encoders[i] {
                Some(e) => e.read(q_true[i]),
                None => (0, q_true[i]),
            };
            self.qd[i] = match self.velocity {
                VelocitySource::Engine => qd_true[i],
                VelocitySource::Difference if self.primed && dt > 0.0 => (q - self.q[i]) / dt,
                VelocitySource::Difference => 0.0,
            };
            self.counts[i] = c;
            self.q[i] = q;
        }
        self.primed = true;
    }

    /// Measured joint variables [rad or m].
    pub fn q(&self) -> &[f64] {
        &self.q
    }

    /// Measured joint velocities [rad/s or m/s].
    pub fn qd(&self) -> &[f64] {
        &self.qd
    }

    /// Pulse-counter values (0 for joints without an encoder).
    pub fn counts(&self) -> &[i64] {
        &self.counts
    }
}

/// A small seeded PRNG (SplitMix64) with Gaussian samples by `rand_distr`'s
/// ziggurat sampler, so that sensor noise is reproducible bit for bit.
#[derive(Debug, Clone, PartialEq)]
pub struct Rng {
    state: u64,
}

impl Rng {
    /// A generator from a seed.
    pub fn new(seed: u64) -> Rng {
        Rng { state: seed }
    }

    /// Next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in (0, 1].
    pub fn uniform(&mut self) -> f64 {
        ((self.next_u64() >> 11) as f64 + 1.0) / (1u64 << 53) as f64
    }

    /// Standard normal sample (`rand_distr::StandardNormal`, the ziggurat
    /// method: one 64-bit draw and no transcendental function for ≈ 99 % of
    /// the samples; Box–Muller took a logarithm, a square root and a sine and
    /// cosine per pair).
    pub fn gaussian(&mut self) -> f64 {
        use rand_distr::Distribution;
        rand_distr::StandardNormal.sample(self)
    }
}

/// The bit source `rand_distr`'s samplers draw from: the same SplitMix64
/// stream as [`Rng::next_u64`] (a 32-bit draw is its upper half); infallible.
impl rand_core::TryRng for Rng {
    type Error = std::convert::Infallible;

    fn try_next_u32(&mut self) -> Result<u32, Self::Error> {
        Ok((self.next_u64() >> 32) as u32)
    }

    fn try_next_u64(&mut self) -> Result<u64, Self::Error> {
        Ok(self.next_u64())
    }

    fn try_fill_bytes(&mut self, dst: &mut [u8]) -> Result<(), Self::Error> {
        rand_core::utils::fill_bytes_via_next_word(dst, || Ok(self.next_u64()))
    }
}

/// §1 A/D converter of one analogue channel: Gaussian noise of standard
/// deviation `noise_std` is added, the value saturates at ±`range` and is
/// rounded to `bits`-bit two's-complement codes (LSB = range / 2^(bits−1)).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Adc {
    /// Resolution \[bits\], 1…32.
    pub bits: u32,
    /// Full-scale range ± [channel units].
    pub range: f64,
    /// Noise standard deviation before conversion [channel units] (0 = none).
    pub noise_std: f64,
}

impl Adc {
    /// Checks bits ∈ 1…32, range > 0, noise ≥ 0.
    pub fn new(bits: u32, range: f64, noise_std: f64) -> Result<Adc, SimError> {
        if !(1..=32).contains(&bits) {
            return Err(SimError::InvalidOption { name: "adc.bits", value: bits as f64, rule: "must be in 1..=32" });
        }
        if !(range.is_finite() && range > 0.0) {
            return Err(SimError::InvalidOption { name: "adc.range", value: range, rule: "must be > 0" });
        }
        if !(noise_std.is_finite() && noise_std >= 0.0) {
            return Err(SimError::InvalidOption { name: "adc.noise_std", value: noise_std, rule: "must be ≥ 0" });
        }
        Ok(Adc { bits, range, noise_std })
    }

    /// One code step [channel units].
    pub fn lsb(&self) -> f64 {
        self.range / (1u64 << (self.bits - 1)) as f64
    }

    /// Converts one sample (noise drawn from `rng`).
    pub fn convert(&self, x: f64, rng: &mut Rng) -> f64 {
        let v = if self.noise_std > 0.0 { x + self.noise_std * rng.gaussian() } else { x };
        let half = (1u64 << (self.bits - 1)) as f64;
        (v / self.lsb()).round().clamp(-half, half - 1.0) * self.lsb()
    }
}

/// §1/§5 six-axis hand force sensor at the hand frame Σe: reads the wrench
/// (f \[N\], m [N·m]) the hand exerts on the environment, about Σe's origin, in
/// Σe's axes ([`crate::ArmWorld::hand_contact_wrench`]), through optional A/D
/// converters for the force and the moment channels.
#[derive(Debug, Clone, PartialEq)]
pub struct ForceSensor {
    /// A/D of the three force channels, if any.
    pub force_adc: Option<Adc>,
    /// A/D of the three moment channels, if any.
    pub moment_adc: Option<Adc>,
    rng: Rng,
    reading: Vector6<f64>,
}

impl ForceSensor {
    /// A sensor with the given A/D stages and noise seed.
    pub fn new(force_adc: Option<Adc>, moment_adc: Option<Adc>, seed: u64) -> ForceSensor {
        ForceSensor { force_adc, moment_adc, rng: Rng::new(seed), reading: Vector6::zeros() }
    }

    /// An ideal sensor (no A/D, no noise).
    pub fn ideal() -> ForceSensor {
        ForceSensor::new(None, None, 0)
    }

    /// Converts the true wrench and stores the reading.
    pub fn read(&mut self, wrench: &Vector6<f64>) -> &Vector6<f64> {
        for k in 0..6 {
            let adc = if k < 3 { self.force_adc } else { self.moment_adc };
            self.reading[k] = match adc {
                Some(a) => a.convert(wrench[k], &mut self.rng),
                None => wrench[k],
            };
        }
        &self.reading
    }

    /// The last reading [f; m] in Σe.
    pub fn reading(&self) -> &Vector6<f64> {
        &self.reading
    }
}
