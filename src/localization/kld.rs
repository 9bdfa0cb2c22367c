//! KLD-sampling's particle count (Fox 2003, eq. 7): with the samples spread over `k` bins of
//! a histogram, `n = (k − 1)/(2ε) · (1 − 2/(9(k − 1)) + √(2/(9(k − 1))) · z)³` samples keep the
//! Kullback–Leibler distance between the sample-based and the true distribution below `ε` with
//! probability `1 − δ`, `z` being the upper `1 − δ` quantile of the standard normal.

/// The particles a set over `bins` occupied bins needs, for error `epsilon` and quantile `z`.
pub fn kld_particle_count(bins: usize, epsilon: f64, z: f64) -> usize {
    if bins <= 1 {
        return 1;
    }
    let k = (bins - 1) as f64;
    let a = 2.0 / (9.0 * k);
    let n = k / (2.0 * epsilon) * (1.0 - a + a.sqrt() * z).powi(3);
    n.ceil() as usize
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_count_follows_fox_2003() {
        // By hand: k = 2 (bins = 3), ε = 0.05, z = 2.326: a = 1/9,
        // n = 2 / 0.1 · (1 − 0.1111 + 0.3333 · 2.326)³ = 20 · 1.6642³ = 92.2 → 93.
        assert_eq!(kld_particle_count(3, 0.05, 2.326), 93);
        assert_eq!(kld_particle_count(1, 0.05, 2.326), 1);
        // k = 99: 990 · (1 − 0.00224 + 0.04738 · 2.326)³ = 990 · 1.3606 = 1347;
        // k = 999: 9990 · (1 − 0.000222 + 0.014915 · 2.326)³ = 9990 · 1.1071 = 11060.
        assert_eq!(kld_particle_count(100, 0.05, 2.326), 1347);
        assert_eq!(kld_particle_count(1000, 0.05, 2.326), 11060);
    }
}
