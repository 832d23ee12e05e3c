//! Timing samples and their percentiles: the one convention for every latency figure the
//! project reports (policy_runner's inference time and latency, the transport benchmark).

/// Percentile `p` (0..100) of `v` (sorted copy; NaN when empty).
pub fn percentile(v: &[f64], p: f64) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    let k = ((p / 100.0) * (s.len() - 1) as f64).round() as usize;
    s[k]
}

/// Appends a timing sample, keeping at most the newest 100,000 (a node runs for hours; its
/// percentiles describe the recent past).
pub fn push_sample(samples: &mut Vec<f64>, value: f64) {
    samples.push(value);
    if samples.len() > 100_000 {
        samples.drain(..50_000);
    }
}
