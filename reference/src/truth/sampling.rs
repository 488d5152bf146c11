//! Random numbers and sampling for the path tracer. Every sample's random stream is seeded from
//! (seed, pixel, sample index) alone, so an image is the same for any thread count.

use glam::Vec3;

use conetrace_shared::settings::Named;

/// How a sample draws its numbers.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Sampler {
    /// Independent PCG32 streams, one per sample.
    #[default]
    Independent,
    /// Owen-scrambled Sobol points (Burley 2020, `sobol_burley`), scrambled per pixel: the
    /// `k`-th number a sample draws is dimension `k` of its sample index's point, so the
    /// samples of a pixel stratify every dimension; past 256 dimensions, or sample 2^16, the
    /// stream goes on with PCG32.
    Sobol,
}

impl Named for Sampler {
    const WHAT: &'static str = "sampler";
    const ALL: &'static [Self] = &[Sampler::Independent, Sampler::Sobol];
    fn name(self) -> &'static str {
        match self {
            Sampler::Independent => "independent",
            Sampler::Sobol => "sobol",
        }
    }
}

impl std::str::FromStr for Sampler {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        Self::from_name(s)
    }
}

/// A sample's stream of numbers: PCG32 (O'Neill), small, fast and good enough for Monte
/// Carlo, or Sobol points while they last (see [`Sampler`]).
#[derive(Clone, Debug)]
pub struct Rng {
    state: u64,
    /// The Sobol sample index, scramble seed and next dimension, for [`Sampler::Sobol`].
    sobol: Option<(u32, u32, u32)>,
}

const MULTIPLIER: u64 = 6_364_136_223_846_793_005;
const INCREMENT: u64 = 1_442_695_040_888_963_407;

/// SplitMix64, to spread structured seeds over the state space.
fn mix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

impl Rng {
    /// The stream of sample `sample` of pixel `pixel` for image seed `seed`.
    pub fn for_sample(seed: u64, pixel: u64, sample: u64) -> Rng {
        Rng {
            state: mix(mix(seed ^ mix(pixel)) ^ sample.wrapping_mul(0xd1b5_4a32_d192_ed03)),
            sobol: None,
        }
    }

    /// The stream of that sample by `sampler`.
    pub fn with_sampler(sampler: Sampler, seed: u64, pixel: u64, sample: u64) -> Rng {
        let mut rng = Rng::for_sample(seed, pixel, sample);
        if sampler == Sampler::Sobol && sample < 1 << 16 {
            let scramble = mix(seed ^ mix(pixel)) as u32;
            rng.sobol = Some((sample as u32, scramble, 0));
        }
        rng
    }

    pub fn next_u32(&mut self) -> u32 {
        let old = self.state;
        self.state = old.wrapping_mul(MULTIPLIER).wrapping_add(INCREMENT);
        let xorshifted = (((old >> 18) ^ old) >> 27) as u32;
        xorshifted.rotate_right((old >> 59) as u32)
    }

    /// Uniform in `[0, 1)`.
    pub fn next_f32(&mut self) -> f32 {
        if let Some((index, scramble, dimension)) = &mut self.sobol {
            if *dimension < sobol_burley::NUM_DIMENSIONS {
                let x = sobol_burley::sample(*index, *dimension, *scramble);
                *dimension += 1;
                return x;
            }
        }
        (self.next_u32() >> 8) as f32 * (1.0 / (1u32 << 24) as f32)
    }
}

/// An orthonormal basis `(t, b)` around the unit vector `n` (Duff et al. 2017).
pub fn basis(n: Vec3) -> (Vec3, Vec3) {
    let sign = 1.0f32.copysign(n.z);
    let a = -1.0 / (sign + n.z);
    let b = n.x * n.y * a;
    (
        Vec3::new(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x),
        Vec3::new(b, sign + n.y * n.y * a, -n.y),
    )
}

/// A direction around `axis` with density `(e + 1)/(2π) · cos^e θ` (`e = 1`: cosine-weighted).
pub fn sample_cos_power(axis: Vec3, e: f32, u1: f32, u2: f32) -> Vec3 {
    // The cosine lobe, the common case, without a `powf`.
    let cos_t = if e == 1.0 {
        u1.sqrt()
    } else {
        u1.powf(1.0 / (e + 1.0))
    };
    let sin_t = (1.0 - cos_t * cos_t).max(0.0).sqrt();
    let phi = std::f32::consts::TAU * u2;
    let (t, b) = basis(axis);
    (t * (sin_t * phi.cos()) + b * (sin_t * phi.sin()) + axis * cos_t).normalize()
}

/// Density of [`sample_cos_power`] for a direction at `cos θ` from the axis.
pub fn cos_power_pdf(cos_t: f32, e: f32) -> f32 {
    if cos_t <= 0.0 {
        0.0
    } else {
        (e + 1.0) / std::f32::consts::TAU * cos_t.powf(e)
    }
}

/// A uniform point on a triangle, from two uniform numbers.
pub fn sample_triangle(v: [Vec3; 3], u1: f32, u2: f32) -> Vec3 {
    let s = u1.sqrt();
    v[0] * (1.0 - s) + v[1] * (s * (1.0 - u2)) + v[2] * (s * u2)
}

/// Walker's alias table (Vose's construction): draws index `i` with probability
/// `weights[i] / Σ weights` from one uniform number in constant time, where a search of the
/// cumulative distribution costs a logarithm of branches per draw. (Not `rand_distr`'s
/// `WeightedAliasIndex`: that one draws from an `Rng` of its own choosing, where a Sobol
/// sample must spend exactly one of its dimensions per pick.)
#[derive(Clone, Debug)]
pub struct AliasTable {
    /// Per bucket: the chance of keeping its own index, and the index it otherwise gives.
    buckets: Vec<(f32, u32)>,
}

impl AliasTable {
    /// A table of positive, finite weights (at least one).
    pub fn new(weights: &[f32]) -> AliasTable {
        let n = weights.len();
        let total: f64 = weights.iter().map(|&w| w as f64).sum();
        // Each weight in units of the mean: buckets below 1 are topped up by ones above.
        let mut scaled: Vec<f64> = weights
            .iter()
            .map(|&w| w as f64 * n as f64 / total)
            .collect();
        let mut buckets: Vec<(f32, u32)> = (0..n as u32).map(|i| (1.0, i)).collect();
        let (mut small, mut large): (Vec<usize>, Vec<usize>) =
            (0..n).partition(|&i| scaled[i] < 1.0);
        while let (Some(&s), Some(&l)) = (small.last(), large.last()) {
            small.pop();
            buckets[s] = (scaled[s] as f32, l as u32);
            scaled[l] -= 1.0 - scaled[s];
            if scaled[l] < 1.0 {
                large.pop();
                small.push(l);
            }
        }
        // What is left is 1 up to rounding: those buckets keep their own index.
        AliasTable { buckets }
    }

    /// The index that `u` in `[0, 1)` draws.
    pub fn sample(&self, u: f32) -> usize {
        let n = self.buckets.len();
        let x = u * n as f32;
        let i = (x as usize).min(n - 1);
        let (keep, alias) = self.buckets[i];
        if x - (i as f32) < keep {
            i
        } else {
            alias as usize
        }
    }
}

/// The power heuristic (β = 2) weight of a strategy with density `a` against one with `b`.
pub fn power_heuristic(a: f32, b: f32) -> f32 {
    let (a2, b2) = (a * a, b * b);
    if a2 + b2 == 0.0 {
        0.0
    } else {
        a2 / (a2 + b2)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uniform_numbers_have_the_right_mean() {
        let mut rng = Rng::for_sample(1, 2, 3);
        let mean: f32 = (0..100_000).map(|_| rng.next_f32()).sum::<f32>() / 100_000.0;
        assert!((mean - 0.5).abs() < 0.01);
    }

    #[test]
    fn the_alias_table_draws_in_proportion_to_the_weights() {
        let weights = [0.5, 3.0, 0.0001, 1.5, 5.0];
        let table = AliasTable::new(&weights);
        let n = 400_000;
        let mut counts = [0u32; 5];
        let mut rng = Rng::for_sample(3, 1, 4);
        for _ in 0..n {
            counts[table.sample(rng.next_f32())] += 1;
        }
        let total: f32 = weights.iter().sum();
        for (w, c) in weights.iter().zip(counts) {
            let expected = w / total;
            let got = c as f32 / n as f32;
            assert!((got - expected).abs() < 0.003, "{got} vs {expected}");
        }
        assert_eq!(AliasTable::new(&[2.0]).sample(0.99), 0);
    }

    #[test]
    fn cosine_power_sampling_matches_its_density() {
        // E[1/pdf] over the hemisphere is its solid angle, 2π.
        let mut rng = Rng::for_sample(7, 0, 0);
        for e in [1.0, 10.0] {
            let n = 200_000;
            let axis = Vec3::new(0.3, 0.4, 0.866).normalize();
            let sum: f32 = (0..n)
                .map(|_| {
                    let d = sample_cos_power(axis, e, rng.next_f32(), rng.next_f32());
                    let c = d.dot(axis);
                    // Estimate ∫ cos^e dω = 2π / (e + 1).
                    c.powf(e) / cos_power_pdf(c, e)
                })
                .sum();
            let exact = std::f32::consts::TAU / (e + 1.0);
            assert!((sum / n as f32 - exact).abs() < 0.02 * exact, "e {e}");
        }
    }
}
