//! Per-channel statistics for `imgtool info`, counted as OpenImageIO's
//! `computePixelStats` does: min, max and mean over the finite values, NaN
//! and infinities counted apart.

use serde::Serialize;

/// Statistics of one channel.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ChannelStats {
    /// Smallest finite value (0 if there is none).
    pub min: f64,
    /// Largest finite value (0 if there is none).
    pub max: f64,
    /// Mean of the finite values (0 if there is none).
    pub mean: f64,
    /// Number of NaN values.
    pub nan: usize,
    /// Number of +inf or -inf values.
    pub inf: usize,
}

/// Statistics of a slice of values.
pub fn channel_stats(values: &[f32]) -> ChannelStats {
    let mut stats = ChannelStats { min: f64::INFINITY, max: f64::NEG_INFINITY, mean: 0.0, nan: 0, inf: 0 };
    let mut sum = 0.0f64;
    let mut finite = 0usize;
    for &v in values {
        if v.is_nan() {
            stats.nan += 1;
        } else if v.is_infinite() {
            stats.inf += 1;
        } else {
            let v = f64::from(v);
            finite += 1;
            sum += v;
            stats.min = stats.min.min(v);
            stats.max = stats.max.max(v);
        }
    }
    if finite == 0 {
        stats.min = 0.0;
        stats.max = 0.0;
    } else {
        stats.mean = sum / finite as f64;
    }
    stats
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_non_finite_apart() {
        let s = channel_stats(&[1.0, f32::NAN, -2.0, f32::INFINITY, 4.0, f32::NEG_INFINITY]);
        assert_eq!((s.min, s.max, s.mean, s.nan, s.inf), (-2.0, 4.0, 1.0, 1, 2));
    }

    #[test]
    fn all_non_finite_gives_zeros() {
        let s = channel_stats(&[f32::NAN]);
        assert_eq!((s.min, s.max, s.mean, s.nan), (0.0, 0.0, 0.0, 1));
        assert_eq!(channel_stats(&[]).max, 0.0);
    }
}
