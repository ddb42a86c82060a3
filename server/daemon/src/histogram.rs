//! The session workers' latency histogram: fixed buckets, no allocation per sample.

/// Latency histogram: 1 µs buckets below 100 µs, 10 µs below 1 ms, 100 µs below 10 ms, then one.
pub struct Histogram {
    buckets: [u64; 281],
    /// Samples recorded.
    pub count: u64,
    /// The largest sample (ns).
    pub max_ns: u64,
}

impl Histogram {
    /// An empty histogram.
    pub fn new() -> Self {
        Self {
            buckets: [0; 281],
            count: 0,
            max_ns: 0,
        }
    }

    fn bucket(ns: u64) -> usize {
        let us = ns / 1000;
        match us {
            0..=99 => us as usize,
            100..=999 => 100 + ((us - 100) / 10) as usize,
            1000..=9999 => 190 + ((us - 1000) / 100) as usize,
            _ => 280,
        }
    }

    fn upper_edge_ns(b: usize) -> u64 {
        let us = match b {
            0..=99 => b as u64 + 1,
            100..=189 => 100 + (b as u64 - 99) * 10,
            190..=279 => 1000 + (b as u64 - 189) * 100,
            _ => u64::MAX / 1000,
        };
        us * 1000
    }

    /// Records one sample (ns).
    pub fn record(&mut self, ns: u64) {
        self.buckets[Self::bucket(ns)] += 1;
        self.count += 1;
        self.max_ns = self.max_ns.max(ns);
    }

    /// The `p` quantile (0..=1) in ns: the upper edge of its bucket, at most the largest sample.
    pub fn percentile(&self, p: f64) -> u64 {
        if self.count == 0 {
            return 0;
        }
        let target = ((self.count as f64) * p).ceil().max(1.0) as u64;
        let mut seen = 0;
        for (b, &n) in self.buckets.iter().enumerate() {
            seen += n;
            if seen >= target {
                return Self::upper_edge_ns(b).min(self.max_ns.max(1));
            }
        }
        self.max_ns
    }
}

impl Default for Histogram {
    fn default() -> Self {
        Self::new()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentiles_are_bucket_edges_capped_by_the_largest_sample() {
        let mut h = Histogram::new();
        assert_eq!(h.percentile(0.5), 0);
        for us in 1..=100u64 {
            h.record(us * 1000 - 500);
        }
        // 1 µs buckets below 100 µs: the median sample 49.5 µs lies in [49, 50).
        assert_eq!(h.percentile(0.5), 50_000);
        // The 99th sample, 98.5 µs, lies in [98, 99).
        assert_eq!(h.percentile(0.99), 99_000);
        assert_eq!(h.percentile(1.0), 99_500);
        h.record(5_432_100);
        assert_eq!(h.max_ns, 5_432_100);
        assert_eq!(h.percentile(1.0), 5_432_100);
        assert_eq!(h.count, 101);
    }
}
