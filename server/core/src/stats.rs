//! Latency statistics of samples: the solver reports each tick's time, and the offline runs,
//! the evaluation and the benchmarks summarise them the same way.

/// The `p`-quantile (0..=1, nearest rank on `(len − 1) · p`) of sorted values; 0 for none.
pub fn quantile(sorted: &[f64], p: f64) -> f64 {
    if sorted.is_empty() {
        return 0.0;
    }
    sorted[((sorted.len() - 1) as f64 * p).round() as usize]
}

/// Sorts `values` (NaN last) and returns their `p`-quantiles, in the order of `ps`.
pub fn quantiles<const N: usize>(values: &mut [f64], ps: [f64; N]) -> [f64; N] {
    values.sort_by(f64::total_cmp);
    ps.map(|p| quantile(values, p))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nearest_rank_quantiles() {
        let mut v: Vec<f64> = (0..=100).rev().map(f64::from).collect();
        assert_eq!(
            quantiles(&mut v, [0.0, 0.5, 0.99, 1.0]),
            [0.0, 50.0, 99.0, 100.0]
        );
        assert_eq!(quantile(&[], 0.5), 0.0);
        assert_eq!(quantile(&[3.0], 0.99), 3.0);
    }
}
