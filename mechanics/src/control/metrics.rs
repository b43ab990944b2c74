//! §9 figures of merit of a controlled run, as pure functions over logged
//! series (one sample per control tick, times `t` strictly increasing \[s\]),
//! and the contact-task figures accumulated tick by tick in constant memory
//! ([`ContactMetricsAccumulator`]).
//! Nothing here knows where the series came from: a simulation log, an
//! analytic replay or a hand-written test vector.
//!
//! Integrals over time use the trapezoidal rule; "duration" counts use the
//! left-point rule (sample k stands for [t_k, t_{k+1})). A contact is a
//! normal-force sample ≥ a threshold (the force the hand exerts on the
//! surface, N, positive when pressing).

/// Root mean square √(Σ xₖ² / N); 0 for an empty series.
pub fn rms(x: &[f64]) -> f64 {
    if x.is_empty() {
        return 0.0;
    }
    (x.iter().map(|v| v * v).sum::<f64>() / x.len() as f64).sqrt()
}

/// Largest |xₖ|; 0 for an empty series.
pub fn max_abs(x: &[f64]) -> f64 {
    x.iter().fold(0.0, |m, v| m.max(v.abs()))
}

/// RMS of yₖ − y_refₖ over the samples from index `from` on (lengths must match).
pub fn rms_error(y: &[f64], y_ref: &[f64], from: usize) -> f64 {
    assert_eq!(y.len(), y_ref.len(), "rms_error: length mismatch");
    let from = from.min(y.len());
    let n = y.len() - from;
    if n == 0 {
        return 0.0;
    }
    let s: f64 = y[from..].iter().zip(&y_ref[from..]).map(|(a, b)| (a - b) * (a - b)).sum();
    (s / n as f64).sqrt()
}

/// Index of the first sample with yₖ ≥ `threshold` (e.g. first contact), if any.
pub fn first_at_or_above(y: &[f64], threshold: f64) -> Option<usize> {
    y.iter().position(|&v| v >= threshold)
}

/// Peak overshoot of a step response toward `target` (≠ 0): the largest
/// excursion beyond the target, (max yₖ − target) for a positive target
/// (min for a negative one), as an absolute value [unit of y] and as a
/// fraction of |target|; (0, 0) when y never passes the target.
pub fn peak_overshoot(y: &[f64], target: f64) -> (f64, f64) {
    let over = if target >= 0.0 {
        y.iter().fold(f64::NEG_INFINITY, |m, &v| m.max(v)) - target
    } else {
        target - y.iter().fold(f64::INFINITY, |m, &v| m.min(v))
    };
    let over = if over.is_finite() { over.max(0.0) } else { 0.0 };
    (over, if target != 0.0 { over / target.abs() } else { 0.0 })
}

/// Settling time: the earliest time tₖ − t₀ after which every remaining
/// sample stays within ±`band` · |target| of `target` (band = 0.02 for the 2 %
/// criterion) \[s\]; `None` if the last sample is still outside the band.
pub fn settling_time(t: &[f64], y: &[f64], target: f64, band: f64) -> Option<f64> {
    assert_eq!(t.len(), y.len(), "settling_time: length mismatch");
    let tol = band * target.abs();
    let mut k = y.len();
    while k > 0 && (y[k - 1] - target).abs() <= tol {
        k -= 1;
    }
    if k == y.len() {
        None
    } else {
        Some(t[k] - t[0])
    }
}

/// Impact peak: the largest force in the window [t_c, t_c + `window`] after
/// the first contact t_c (first sample ≥ `threshold`) \[N\]; `None` without contact.
pub fn impact_peak(t: &[f64], f: &[f64], threshold: f64, window: f64) -> Option<f64> {
    assert_eq!(t.len(), f.len(), "impact_peak: length mismatch");
    let k0 = first_at_or_above(f, threshold)?;
    let t_end = t[k0] + window;
    Some(f[k0..].iter().zip(&t[k0..]).take_while(|(_, &tk)| tk <= t_end).fold(f64::NEG_INFINITY, |m, (&v, _)| m.max(v)))
}

/// Time out of contact after the first contact: Σ (t_{k+1} − t_k) over the
/// samples k after the first contact with fₖ < `threshold` (lost contact,
/// e.g. bouncing) \[s\]; 0 without contact.
pub fn time_out_of_contact(t: &[f64], f: &[f64], threshold: f64) -> f64 {
    assert_eq!(t.len(), f.len(), "time_out_of_contact: length mismatch");
    let Some(k0) = first_at_or_above(f, threshold) else { return 0.0 };
    (k0..t.len().saturating_sub(1)).filter(|&k| f[k] < threshold).map(|k| t[k + 1] - t[k]).sum()
}

/// Control effort ∫ τᵀτ dt [N²·m²·s] by the trapezoidal rule, `tau` the
/// torques of the n joints, row-major: sample k is `tau[k*n .. (k+1)*n]`.
pub fn effort(t: &[f64], tau: &[f64], n: usize) -> f64 {
    assert!(n > 0 && tau.len() == t.len() * n, "effort: tau must hold n values per sample");
    let sq = |k: usize| tau[k * n..(k + 1) * n].iter().map(|v| v * v).sum::<f64>();
    (1..t.len()).map(|k| 0.5 * (sq(k - 1) + sq(k)) * (t[k] - t[k - 1])).sum()
}

/// Number of events: rising edges false → true of a flag series (e.g.
/// "drivers cut by the maintenance function"); a series starting true counts one.
pub fn count_events(flags: &[bool]) -> usize {
    let mut prev = false;
    let mut n = 0;
    for &f in flags {
        if f && !prev {
            n += 1;
        }
        prev = f;
    }
    n
}

/// The logged series of one contact-task run ([`contact_metrics`]), all of
/// the same length (one per control tick) except `tau` (n per tick).
#[derive(Debug, Clone, Copy)]
pub struct ContactSeries<'a> {
    /// Sample times \[s\].
    pub t: &'a [f64],
    /// Normal force the hand exerts on the surface \[N\] (positive pressing).
    pub normal_force: &'a [f64],
    /// Desired normal force \[N\].
    pub normal_force_ref: &'a [f64],
    /// Tangential tracking error (e.g. distance to the reference along the
    /// surface) \[m\].
    pub tangential_error: &'a [f64],
    /// Joint torques, n per sample, row-major [N·m].
    pub tau: &'a [f64],
    /// Number of joints n.
    pub n: usize,
    /// Abnormal-stop flag per sample (drivers cut).
    pub stopped: &'a [bool],
}

/// Thresholds of [`contact_metrics`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactThresholds {
    /// Normal force that counts as contact \[N\] (e.g. 0.5).
    pub contact: f64,
    /// Window after first contact for the impact peak \[s\] (e.g. 0.1).
    pub impact_window: f64,
    /// Settling band as a fraction of the force target (0.02 = 2 %).
    pub settling_band: f64,
}

impl Default for ContactThresholds {
    /// Contact at 0.5 N, impact window 0.1 s, 2 % settling band.
    fn default() -> Self {
        ContactThresholds { contact: 0.5, impact_window: 0.1, settling_band: 0.02 }
    }
}

/// §9 metrics of one contact-task run (issue 7 item 5).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactMetrics {
    /// RMS normal-force error from first contact on \[N\] (whole run without contact).
    pub force_rms_error: f64,
    /// Peak overshoot of the normal force over the final force target \[N\].
    pub force_overshoot: f64,
    /// The same as a fraction of the final target.
    pub force_overshoot_fraction: f64,
    /// 2 % settling time of the normal force toward the final target,
    /// measured from the first contact \[s\] (`None`: never settled).
    pub settling_time: Option<f64>,
    /// RMS tangential tracking error over the run \[m\].
    pub tangential_rms: f64,
    /// Max tangential tracking error over the run \[m\].
    pub tangential_max: f64,
    /// Largest normal force within the impact window after first contact \[N\].
    pub impact_peak: Option<f64>,
    /// Time of first contact \[s\].
    pub first_contact: Option<f64>,
    /// Time out of contact after the first contact \[s\].
    pub time_out_of_contact: f64,
    /// ∫ τᵀτ dt [N²·m²·s].
    pub effort: f64,
    /// Abnormal-stop events.
    pub abnormal_stops: usize,
}

/// Computes every [`ContactMetrics`] figure from the series toward the final
/// force target (the last `normal_force_ref` sample), by feeding a
/// [`ContactMetricsAccumulator`] (panics on mismatched lengths).
pub fn contact_metrics(s: &ContactSeries, th: &ContactThresholds) -> ContactMetrics {
    let len = s.t.len();
    assert!(
        s.normal_force.len() == len && s.normal_force_ref.len() == len && s.tangential_error.len() == len && s.stopped.len() == len,
        "contact_metrics: series lengths differ"
    );
    assert!(s.n > 0 && s.tau.len() == len * s.n, "contact_metrics: tau must hold n values per sample");
    let target = s.normal_force_ref.last().copied().unwrap_or(0.0);
    let mut acc = ContactMetricsAccumulator::new(target, *th);
    for k in 0..len {
        acc.push(s.t[k], s.normal_force[k], s.normal_force_ref[k], s.tangential_error[k], &s.tau[k * s.n..(k + 1) * s.n], s.stopped[k]);
    }
    acc.finish()
}

/// [`ContactMetrics`] of a run fed one control tick at a time, in constant
/// memory (a run of any duration; the same figures, bit for bit, as the
/// series functions above: sums run in sample order). The force target of
/// the overshoot and settling figures is given up front (a contact task's
/// force target F_d \[N\]).
#[derive(Debug, Clone)]
pub struct ContactMetricsAccumulator {
    target: f64,
    th: ContactThresholds,
    samples: usize,
    /// Time of the first contact \[s\].
    first_contact: Option<f64>,
    /// Previous sample (t, f, τᵀτ).
    prev: Option<(f64, f64, f64)>,
    /// Σ (f − f_ref)² and count from the first contact on (whole run while no contact yet).
    err_sum2_all: f64,
    err_sum2_contact: f64,
    err_count_contact: usize,
    /// Extremes of f over the whole run and from the first contact on.
    extremes_all: (f64, f64),
    extremes_contact: (f64, f64),
    /// Start of the current in-band stretch after contact \[s\].
    in_band_since: Option<f64>,
    tangential_sum2: f64,
    tangential_max: f64,
    impact_peak: f64,
    time_out_of_contact: f64,
    effort: f64,
    stops: usize,
    was_stopped: bool,
}

impl ContactMetricsAccumulator {
    /// An accumulator toward force target `target` \[N\] with thresholds `th`.
    pub fn new(target: f64, th: ContactThresholds) -> ContactMetricsAccumulator {
        ContactMetricsAccumulator {
            target,
            th,
            samples: 0,
            first_contact: None,
            prev: None,
            err_sum2_all: 0.0,
            err_sum2_contact: 0.0,
            err_count_contact: 0,
            extremes_all: (f64::INFINITY, f64::NEG_INFINITY),
            extremes_contact: (f64::INFINITY, f64::NEG_INFINITY),
            in_band_since: None,
            tangential_sum2: 0.0,
            tangential_max: 0.0,
            impact_peak: f64::NEG_INFINITY,
            time_out_of_contact: 0.0,
            effort: 0.0,
            stops: 0,
            was_stopped: false,
        }
    }

    /// Adds the sample of one tick: time `t` \[s\] (increasing), normal
    /// force `f` and its reference `f_ref` \[N\], tangential error
    /// `tangential` \[m\], joint torques `tau` [N·m], drivers-cut flag `stopped`.
    pub fn push(&mut self, t: f64, f: f64, f_ref: f64, tangential: f64, tau: &[f64], stopped: bool) {
        let sq = tau.iter().map(|v| v * v).sum::<f64>();
        if let Some((t_prev, f_prev, sq_prev)) = self.prev {
            self.effort += 0.5 * (sq_prev + sq) * (t - t_prev);
            if self.first_contact.is_some() && f_prev < self.th.contact {
                self.time_out_of_contact += t - t_prev;
            }
        }
        if self.first_contact.is_none() && f >= self.th.contact {
            self.first_contact = Some(t);
        }
        let e = (f - f_ref) * (f - f_ref);
        self.err_sum2_all += e;
        self.extremes_all = (self.extremes_all.0.min(f), self.extremes_all.1.max(f));
        if let Some(tc) = self.first_contact {
            self.err_sum2_contact += e;
            self.err_count_contact += 1;
            self.extremes_contact = (self.extremes_contact.0.min(f), self.extremes_contact.1.max(f));
            if (f - self.target).abs() <= self.th.settling_band * self.target.abs() {
                self.in_band_since.get_or_insert(t);
            } else {
                self.in_band_since = None;
            }
            if t <= tc + self.th.impact_window {
                self.impact_peak = self.impact_peak.max(f);
            }
        }
        self.tangential_sum2 += tangential * tangential;
        self.tangential_max = self.tangential_max.max(tangential.abs());
        if stopped && !self.was_stopped {
            self.stops += 1;
        }
        self.was_stopped = stopped;
        self.prev = Some((t, f, sq));
        self.samples += 1;
    }

    /// The figures of the samples pushed so far.
    pub fn finish(&self) -> ContactMetrics {
        let contact = self.first_contact.is_some();
        let (err_sum2, err_count) =
            if contact { (self.err_sum2_contact, self.err_count_contact) } else { (self.err_sum2_all, self.samples) };
        let (lo, hi) = if contact { self.extremes_contact } else { self.extremes_all };
        let over = if self.target >= 0.0 { hi - self.target } else { self.target - lo };
        let over = if over.is_finite() { over.max(0.0) } else { 0.0 };
        let mean_sqrt = |sum: f64, count: usize| if count == 0 { 0.0 } else { (sum / count as f64).sqrt() };
        ContactMetrics {
            force_rms_error: mean_sqrt(err_sum2, err_count),
            force_overshoot: over,
            force_overshoot_fraction: if self.target != 0.0 { over / self.target.abs() } else { 0.0 },
            settling_time: self.first_contact.and_then(|tc| self.in_band_since.map(|ts| ts - tc)),
            tangential_rms: mean_sqrt(self.tangential_sum2, self.samples),
            tangential_max: self.tangential_max,
            impact_peak: self.first_contact.map(|_| self.impact_peak),
            first_contact: self.first_contact,
            time_out_of_contact: self.time_out_of_contact,
            effort: self.effort,
            abnormal_stops: self.stops,
        }
    }
}
