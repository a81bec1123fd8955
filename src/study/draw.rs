//! Monte Carlo draws of scenario parameters.
//!
//! Draw `d` of a study with seed `s` uses the random stream
//! `ChaCha8Rng::seed_from_u64(draw_seed(s, d))`, and nothing else: the values
//! of a draw depend only on the study seed and the draw's index, never on
//! the thread that computes it or on the order in which draws are made, so
//! any run can be re-run alone. The variations of a study are drawn from that
//! stream in file order, element by element.

use crate::error::{Result, bail, ensure};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution as _, LogNormal, Normal};
use serde::{Deserialize, Serialize};
use toml::Value;

/// Attempts before truncation by rejection gives up on a draw.
const MAX_REJECTIONS: usize = 100_000;

/// How far (in standard deviations of the underlying normal) the bounds of a
/// truncated normal or log-normal may lie from its centre and still be
/// accepted: beyond, the bounds keep too little of the distribution to sample.
const MAX_BOUND_SIGMAS: f64 = 6.0;

/// The seed of draw `draw` of a study seeded with `study_seed`: output number
/// `draw + 1` of Steele, Lea and Flood's SplitMix64 generator started at
/// `study_seed` (its state advances by a fixed odd constant, so the `n`-th
/// output is computed directly).
pub fn draw_seed(study_seed: u64, draw: u64) -> u64 {
    let mut z =
        study_seed.wrapping_add(0x9E37_79B9_7F4A_7C15u64.wrapping_mul(draw.wrapping_add(1)));
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The distribution a quantity is drawn from.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "distribution", rename_all = "snake_case")]
pub enum Distribution {
    /// Uniform on `[min, max)`.
    Uniform { min: f64, max: f64 },
    /// Normal with mean and standard deviation.
    Normal { mean: f64, std: f64 },
    /// `exp(N(mu, sigma))`: median `exp(mu)`.
    LogNormal { mu: f64, sigma: f64 },
}

/// What is done with a normal or log-normal draw outside its bounds.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Truncation {
    /// Draw again until inside (the truncated distribution).
    #[default]
    Reject,
    /// Move it to the nearest bound (a point mass at each bound).
    Clamp,
}

/// Whether the drawn quantity is the parameter's value or a factor on a base value.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Scale {
    /// The draw is the value.
    #[default]
    Absolute,
    /// The draw multiplies the base value (element by element for arrays).
    Relative,
}

/// For an array parameter: one draw per element, or one for all.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Elements {
    #[default]
    Independent,
    Same,
}

/// One varied parameter of a study (a `[[vary]]` entry), validated.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Variation {
    /// Dotted scenario path.
    pub path: String,
    #[serde(flatten)]
    pub distribution: Distribution,
    /// Bounds on the drawn quantity (normal and log-normal only).
    pub lower: Option<f64>,
    pub upper: Option<f64>,
    pub truncate: Truncation,
    pub scale: Scale,
    /// With a relative scale: the path whose value is multiplied (default
    /// the parameter itself).
    pub relative_to: Option<String>,
    pub elements: Elements,
    /// Elements of the parameter: 1 for a number, the length of an array.
    pub len: usize,
    /// The parameter is an array (even of one element).
    pub is_array: bool,
}

impl Distribution {
    /// Checks the distribution's own parameters; `what` names the entry.
    pub fn validate(&self, what: &str) -> Result<()> {
        let finite = |name: &str, v: f64| -> Result<()> {
            ensure!(
                v.is_finite(),
                "{what}: `{name}` = {v} must be a finite number"
            );
            Ok(())
        };
        match *self {
            Distribution::Uniform { min, max } => {
                finite("min", min)?;
                finite("max", max)?;
                ensure!(
                    min < max,
                    "{what}: uniform needs min < max, got min = {min}, max = {max}"
                );
            }
            Distribution::Normal { mean, std } => {
                finite("mean", mean)?;
                finite("std", std)?;
                ensure!(std > 0.0, "{what}: normal needs std > 0, got std = {std}");
            }
            Distribution::LogNormal { mu, sigma } => {
                finite("mu", mu)?;
                finite("sigma", sigma)?;
                ensure!(
                    sigma > 0.0,
                    "{what}: lognormal needs sigma > 0, got sigma = {sigma}"
                );
            }
        }
        Ok(())
    }

    fn sample(&self, rng: &mut ChaCha8Rng) -> f64 {
        match *self {
            Distribution::Uniform { min, max } => rng.random_range(min..max),
            Distribution::Normal { mean, std } => Normal::new(mean, std)
                .expect("validated: std > 0")
                .sample(rng),
            Distribution::LogNormal { mu, sigma } => LogNormal::new(mu, sigma)
                .expect("validated: sigma > 0")
                .sample(rng),
        }
    }
}

impl Variation {
    /// Checks the bounds against the distribution; `what` names the entry.
    pub fn validate(&self, what: &str) -> Result<()> {
        self.distribution.validate(what)?;
        let (lower, upper) = (self.lower, self.upper);
        if let Distribution::Uniform { .. } = self.distribution
            && (lower.is_some() || upper.is_some())
        {
            bail!(
                "{what}: a uniform distribution is bounded by its min and max; `lower` and `upper` apply to normal and lognormal"
            );
        }
        for (name, b) in [("lower", lower), ("upper", upper)] {
            if let Some(b) = b {
                ensure!(
                    b.is_finite(),
                    "{what}: `{name}` = {b} must be a finite number"
                );
            }
        }
        if let (Some(lo), Some(hi)) = (lower, upper) {
            ensure!(
                lo < hi,
                "{what}: bounds must satisfy lower < upper, got lower = {lo}, upper = {hi}"
            );
        }
        // The bounds must keep a sensible share of the distribution.
        let (centre, spread, to_axis): (f64, f64, fn(f64) -> Option<f64>) = match self.distribution
        {
            Distribution::Uniform { .. } => return Ok(()),
            Distribution::Normal { mean, std } => (mean, std, Some),
            Distribution::LogNormal { mu, sigma } => (mu, sigma, |b| (b > 0.0).then(|| b.ln())),
        };
        let reach = MAX_BOUND_SIGMAS * spread;
        if let Some(hi) = upper {
            match to_axis(hi) {
                Some(h) if h >= centre - reach => {}
                _ => bail!(
                    "{what}: upper bound {hi} lies beyond {MAX_BOUND_SIGMAS} standard deviations below the distribution's centre: almost no draw would fall inside"
                ),
            }
        }
        if let Some(lo) = lower
            && let Some(l) = to_axis(lo)
            && l > centre + reach
        {
            bail!(
                "{what}: lower bound {lo} lies beyond {MAX_BOUND_SIGMAS} standard deviations above the distribution's centre: almost no draw would fall inside"
            );
        }
        Ok(())
    }

    /// One value of the drawn quantity, within the bounds.
    fn sample_one(&self, rng: &mut ChaCha8Rng) -> Result<f64> {
        let inside =
            |x: f64| self.lower.is_none_or(|lo| x >= lo) && self.upper.is_none_or(|hi| x <= hi);
        match self.truncate {
            Truncation::Clamp => {
                let mut x = self.distribution.sample(rng);
                if let Some(lo) = self.lower {
                    x = x.max(lo);
                }
                if let Some(hi) = self.upper {
                    x = x.min(hi);
                }
                Ok(x)
            }
            Truncation::Reject => {
                for _ in 0..MAX_REJECTIONS {
                    let x = self.distribution.sample(rng);
                    if inside(x) {
                        return Ok(x);
                    }
                }
                bail!(
                    "[[vary]] `{}`: no draw out of {MAX_REJECTIONS} fell within the bounds [{}, {}]",
                    self.path,
                    self.lower.map_or("-inf".into(), |v| v.to_string()),
                    self.upper.map_or("inf".into(), |v| v.to_string())
                )
            }
        }
    }

    /// The drawn quantities of this variation: `len` of them.
    fn sample(&self, rng: &mut ChaCha8Rng) -> Result<Vec<f64>> {
        match self.elements {
            Elements::Same => Ok(vec![self.sample_one(rng)?; self.len]),
            Elements::Independent => (0..self.len).map(|_| self.sample_one(rng)).collect(),
        }
    }

    /// The parameter's value from the drawn quantities and the base value
    /// they scale (`reference`: the value at `relative_to` or the parameter's
    /// own, as numbers; one number scales every element).
    pub fn value(&self, drawn: &[f64], reference: &[f64]) -> Result<Vec<f64>> {
        match self.scale {
            Scale::Absolute => Ok(drawn.to_vec()),
            Scale::Relative => {
                let base = |i: usize| -> Result<f64> {
                    match reference.len() {
                        1 => Ok(reference[0]),
                        n if n == drawn.len() => Ok(reference[i]),
                        n => bail!(
                            "[[vary]] `{}`: relative to a value of {n} elements, but the parameter has {}",
                            self.path,
                            drawn.len()
                        ),
                    }
                };
                drawn
                    .iter()
                    .enumerate()
                    .map(|(i, f)| Ok(f * base(i)?))
                    .collect()
            }
        }
    }

    /// The value as TOML, shaped like the parameter.
    pub fn to_toml(&self, values: &[f64]) -> Value {
        if self.is_array {
            Value::Array(values.iter().map(|&v| Value::Float(v)).collect())
        } else {
            Value::Float(values[0])
        }
    }

    /// Column names in `runs.csv`: the path, or `path[i]` per element.
    pub fn columns(&self) -> Vec<String> {
        if self.is_array {
            (0..self.len)
                .map(|i| format!("{}[{i}]", self.path))
                .collect()
        } else {
            vec![self.path.clone()]
        }
    }
}

/// The drawn quantities of every variation for one draw (outer: variations in
/// file order, inner: elements).
pub fn sample_draw(variations: &[Variation], seed: u64) -> Result<Vec<Vec<f64>>> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    variations.iter().map(|v| v.sample(&mut rng)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn variation(distribution: Distribution) -> Variation {
        Variation {
            path: "plant.platform_mass".into(),
            distribution,
            lower: None,
            upper: None,
            truncate: Truncation::Reject,
            scale: Scale::Absolute,
            relative_to: None,
            elements: Elements::Independent,
            len: 1,
            is_array: false,
        }
    }

    #[test]
    fn splitmix_matches_the_reference_outputs() {
        // The first outputs of SplitMix64 seeded with 1234567 (Vigna's reference
        // implementation, splitmix64.c).
        assert_eq!(draw_seed(1234567, 0), 6457827717110365317);
        assert_eq!(draw_seed(1234567, 1), 3203168211198807973);
        assert_eq!(draw_seed(1234567, 2), 9817491932198370423);
    }

    #[test]
    fn truncation_keeps_every_draw_within_its_bounds() {
        let mut v = variation(Distribution::Normal {
            mean: 1.0,
            std: 0.5,
        });
        v.lower = Some(0.8);
        v.upper = Some(1.1);
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let reject: Vec<f64> = (0..2000).map(|_| v.sample_one(&mut rng).unwrap()).collect();
        assert!(reject.iter().all(|x| (0.8..=1.1).contains(x)));
        // Rejection leaves no mass on the bounds; clamping puts about
        // P(x < 0.8) = 34 % there.
        assert!(reject.iter().all(|&x| x != 0.8 && x != 1.1));
        v.truncate = Truncation::Clamp;
        let clamped: Vec<f64> = (0..2000).map(|_| v.sample_one(&mut rng).unwrap()).collect();
        let at_lower = clamped.iter().filter(|&&x| x == 0.8).count() as f64 / 2000.0;
        assert!((at_lower - 0.3446).abs() < 0.04, "{at_lower}");
    }

    #[test]
    fn bounds_that_keep_nothing_are_rejected() {
        let mut v = variation(Distribution::Normal {
            mean: 1.0,
            std: 0.01,
        });
        v.lower = Some(2.0);
        let e = v.validate("[[vary]] 1").unwrap_err().to_string();
        assert!(e.contains("lower bound 2"), "{e}");
        let mut v = variation(Distribution::LogNormal {
            mu: 0.0,
            sigma: 0.1,
        });
        v.upper = Some(-1.0);
        assert!(v.validate("x").is_err());
        let mut v = variation(Distribution::Uniform { min: 0.0, max: 1.0 });
        v.upper = Some(0.5);
        assert!(v.validate("x").unwrap_err().to_string().contains("uniform"));
        let v = variation(Distribution::Uniform { min: 1.0, max: 1.0 });
        assert!(
            v.validate("x")
                .unwrap_err()
                .to_string()
                .contains("min < max")
        );
    }

    #[test]
    fn a_relative_draw_scales_each_element() {
        let mut v = variation(Distribution::Uniform { min: 0.9, max: 1.1 });
        v.scale = Scale::Relative;
        v.len = 3;
        v.is_array = true;
        assert_eq!(
            v.value(&[1.0, 0.5, 2.0], &[0.02, -0.02, 0.04]).unwrap(),
            vec![0.02, -0.01, 0.08]
        );
        assert_eq!(
            v.value(&[2.0, 3.0, 4.0], &[0.5]).unwrap(),
            vec![1.0, 1.5, 2.0]
        );
        assert!(v.value(&[1.0, 1.0, 1.0], &[1.0, 2.0]).is_err());
    }
}
