//! `stats`: samples and their percentiles, the one convention for every percentile and median
//! the project reports or uses — latency figures (policy_runner, the transport benchmark),
//! benchmark repeats (`sim_bench`) and measures over a motion's frames (retarget's limb
//! lengths). A leaf crate without dependencies, so that crates without DDS (digit_sim,
//! retarget) and the node runtime can all use it.

/// Percentile `p` (0..100) of `v`: the sample at rank `round(p / 100 · (n − 1))` of a sorted
/// copy (NaN when empty).
pub fn percentile(v: &[f64], p: f64) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    let k = ((p / 100.0) * (s.len() - 1) as f64).round() as usize;
    s[k]
}

/// The median of `v`: its 50th [`percentile`], the sample at index `n / 2` once sorted (the
/// upper of the two middle ones for an even count; NaN when empty).
pub fn median(v: &[f64]) -> f64 {
    percentile(v, 50.0)
}

/// Appends a timing sample, keeping at most the newest 100,000 (a node runs for hours; its
/// percentiles describe the recent past).
pub fn push_sample(samples: &mut Vec<f64>, value: f64) {
    samples.push(value);
    if samples.len() > 100_000 {
        samples.drain(..50_000);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentiles_take_the_nearest_rank_of_a_sorted_copy() {
        let v = [5.0, 1.0, 4.0, 2.0, 3.0];
        assert_eq!(percentile(&v, 0.0), 1.0);
        assert_eq!(percentile(&v, 100.0), 5.0);
        assert_eq!(percentile(&v, 99.0), 5.0);
        assert_eq!(percentile(&v, 25.0), 2.0);
        assert!(percentile(&[], 50.0).is_nan());
    }

    #[test]
    fn the_median_is_the_sample_at_half_the_count_once_sorted() {
        for n in 1..40usize {
            // Descending, so sorting matters.
            let v: Vec<f64> = (0..n).rev().map(|i| i as f64).collect();
            assert_eq!(median(&v), (n / 2) as f64, "n = {n}");
        }
        assert_eq!(median(&[2.0, f64::INFINITY, -1.0]), 2.0);
    }

    #[test]
    fn timing_samples_keep_the_newest() {
        let mut s = Vec::new();
        for i in 0..100_001 {
            push_sample(&mut s, i as f64);
        }
        assert_eq!(s.len(), 50_001);
        assert_eq!(s[0], 50_000.0);
        assert_eq!(*s.last().unwrap(), 100_000.0);
    }
}
