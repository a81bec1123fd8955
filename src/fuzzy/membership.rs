//! Membership functions with MATLAB's definitions (Fuzzy Logic Toolbox).
//!
//! Every formula, including what happens at the break points and with
//! degenerate (equal) parameters, follows the MathWorks documentation pages
//! (`https://www.mathworks.com/help/fuzzy/<name>.html`) and, where those are
//! silent, the toolbox's own implementation (`trimf.m`, `trapmf.m`, `zmf.m`,
//! `gauss2mf.m`, `gbellmf.m`, `dsigmf.m` and the evaluator `fis.c`,
//! Copyright 1994-2002 The MathWorks). docs/fuzzy.md lists each choice.

use super::poly::Poly;

/// A membership-function shape of an input or a Mamdani output: one of
/// MATLAB's eleven built-in types, with its parameters in MATLAB's order.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Shape {
    /// `trimf [a b c]`: `max(min((x-a)/(b-a), (c-x)/(c-b)), 0)`, 1 at `x = b`;
    /// requires `a <= b <= c` (as `trimf.m`); an equal pair makes a vertical side.
    Trimf { a: f64, b: f64, c: f64 },
    /// `trapmf [a b c d]`: `min(y1, y2)` with `y1` rising from 0 at `a` to 1 at
    /// `b` and `y2` falling from 1 at `c` to 0 at `d`; requires `a <= b`,
    /// `c <= d`; `b > c` gives a triangle lower than 1 (as `trapmf.m`).
    Trapmf { a: f64, b: f64, c: f64, d: f64 },
    /// `gaussmf [sigma c]`: `exp(-(x-c)^2 / (2 sigma^2))`, `sigma != 0`.
    Gaussmf { sigma: f64, c: f64 },
    /// `gauss2mf [sig1 c1 sig2 c2]`: a left Gaussian flank below `c1` times a
    /// right flank above `c2` (1 on the plateau `[c1, c2]`; below 1 everywhere
    /// when `c1 > c2`), `sig1, sig2 != 0`.
    Gauss2mf {
        sigma1: f64,
        c1: f64,
        sigma2: f64,
        c2: f64,
    },
    /// `gbellmf [a b c]`: `1 / (1 + |(x-c)/a|^(2b))`, `a != 0`.
    Gbellmf { a: f64, b: f64, c: f64 },
    /// `sigmf [a c]`: `1 / (1 + exp(-a (x-c)))`.
    Sigmf { a: f64, c: f64 },
    /// `dsigmf [a1 c1 a2 c2]`: `|sigmf(x,[a1 c1]) - sigmf(x,[a2 c2])|`; the
    /// documentation says "difference", `dsigmf.m` and `fis.c` take its absolute value.
    Dsigmf { a1: f64, c1: f64, a2: f64, c2: f64 },
    /// `psigmf [a1 c1 a2 c2]`: `sigmf(x,[a1 c1]) * sigmf(x,[a2 c2])`.
    Psigmf { a1: f64, c1: f64, a2: f64, c2: f64 },
    /// `zmf [a b]`: 1 up to `a`, `1 - 2((x-a)/(b-a))^2` up to the midpoint
    /// `(a+b)/2`, `2((x-b)/(b-a))^2` up to `b`, then 0; with `a >= b` a step
    /// down at `(a+b)/2` (`x <= (a+b)/2` is 1).
    Zmf { a: f64, b: f64 },
    /// `smf [a b]`: the mirror of `zmf`: 0 up to `a`, `2((x-a)/(b-a))^2` up to
    /// `(a+b)/2`, `1 - 2((x-b)/(b-a))^2` up to `b`, then 1; with `a >= b` a step
    /// up at `(a+b)/2` (`x >= (a+b)/2` is 1).
    Smf { a: f64, b: f64 },
    /// `pimf [a b c d]`: `smf(x,[a b]) * zmf(x,[c d])`.
    Pimf { a: f64, b: f64, c: f64, d: f64 },
}

/// The MATLAB names of the shapes, in the toolbox's order.
pub const SHAPE_NAMES: [&str; 11] = [
    "trimf", "trapmf", "gaussmf", "gauss2mf", "gbellmf", "sigmf", "dsigmf", "psigmf", "zmf", "smf",
    "pimf",
];

#[inline]
fn sig(a: f64, c: f64, x: f64) -> f64 {
    1.0 / (1.0 + (-a * (x - c)).exp())
}

#[inline]
fn zmf(a: f64, b: f64, x: f64) -> f64 {
    if a >= b {
        return if x <= (a + b) / 2.0 { 1.0 } else { 0.0 };
    }
    if x <= a {
        1.0
    } else if x <= (a + b) / 2.0 {
        let t = (x - a) / (b - a);
        1.0 - 2.0 * t * t
    } else if x <= b {
        let t = (b - x) / (b - a);
        2.0 * t * t
    } else {
        0.0
    }
}

#[inline]
fn smf(a: f64, b: f64, x: f64) -> f64 {
    if a >= b {
        return if x >= (a + b) / 2.0 { 1.0 } else { 0.0 };
    }
    if x <= a {
        0.0
    } else if x <= (a + b) / 2.0 {
        let t = (x - a) / (b - a);
        2.0 * t * t
    } else if x < b {
        let t = (x - b) / (b - a);
        1.0 - 2.0 * t * t
    } else {
        1.0
    }
}

/// The derivative of `smf [a b]` (`a < b`).
fn smf_slope(a: f64, b: f64, x: f64) -> f64 {
    let k = 4.0 / ((b - a) * (b - a));
    if x <= a || x >= b {
        0.0
    } else if x <= (a + b) / 2.0 {
        k * (x - a)
    } else {
        k * (b - x)
    }
}

/// The derivative of `zmf [a b]` (`a < b`).
fn zmf_slope(a: f64, b: f64, x: f64) -> f64 {
    -smf_slope(a, b, x)
}

/// Sign changes of `d` on `(lo, hi)`, by a 256-step scan refined by
/// bisection, written into `out` (at most its length).
fn roots_on(d: impl Fn(f64) -> f64, lo: f64, hi: f64, out: &mut [f64]) {
    const STEPS: usize = 256;
    let mut found = 0;
    let mut x0 = lo;
    let mut d0 = d(lo);
    for i in 1..=STEPS {
        let x1 = lo + (hi - lo) * (i as f64) / (STEPS as f64);
        let d1 = d(x1);
        if d0 != 0.0 && d1 != 0.0 && (d0 < 0.0) != (d1 < 0.0) && found < out.len() {
            let (mut u, mut v) = (x0, x1);
            for _ in 0..200 {
                let m = 0.5 * (u + v);
                if m <= u || m >= v {
                    break;
                }
                if (d(m) < 0.0) == (d0 < 0.0) {
                    u = m;
                } else {
                    v = m;
                }
            }
            out[found] = 0.5 * (u + v);
            found += 1;
        } else if d1 == 0.0 && x1 < hi && found < out.len() {
            out[found] = x1;
            found += 1;
        }
        x0 = x1;
        d0 = d1;
    }
}

/// The polynomial piece of `zmf [a b]` around `m` (not at a break point).
fn zmf_piece(a: f64, b: f64, m: f64) -> Poly {
    if a >= b {
        return Poly::constant(if m <= (a + b) / 2.0 { 1.0 } else { 0.0 });
    }
    let k = 2.0 / ((b - a) * (b - a));
    if m <= a {
        Poly::constant(1.0)
    } else if m <= (a + b) / 2.0 {
        Poly::new(a, 1.0, 0.0, -k)
    } else if m <= b {
        Poly::new(b, 0.0, 0.0, k)
    } else {
        Poly::constant(0.0)
    }
}

fn smf_piece(a: f64, b: f64, m: f64) -> Poly {
    if a >= b {
        return Poly::constant(if m >= (a + b) / 2.0 { 1.0 } else { 0.0 });
    }
    let k = 2.0 / ((b - a) * (b - a));
    if m <= a {
        Poly::constant(0.0)
    } else if m <= (a + b) / 2.0 {
        Poly::new(a, 0.0, 0.0, k)
    } else if m < b {
        Poly::new(b, 1.0, 0.0, -k)
    } else {
        Poly::constant(1.0)
    }
}

/// What a membership function is between two consecutive break points.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Piece {
    /// A quadratic (or lower) polynomial: integrated in closed form.
    Poly(Poly),
    /// A smooth, monotone transcendental piece: integrated adaptively.
    Smooth,
}

/// Up to eight sorted break points of a shape.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct Breaks {
    pub n: usize,
    pub x: [f64; 8],
}

impl Breaks {
    fn from_slice(points: &[f64]) -> Self {
        let mut b = Breaks::default();
        for &p in points {
            if p.is_finite() && b.n < 8 {
                b.x[b.n] = p;
                b.n += 1;
            }
        }
        b.x[..b.n].sort_by(f64::total_cmp);
        b
    }

    pub fn as_slice(&self) -> &[f64] {
        &self.x[..self.n]
    }
}

impl Shape {
    /// A shape from its MATLAB name and parameter vector, checked as MATLAB
    /// checks it (parameter count, order conditions, zero widths).
    pub fn from_matlab(name: &str, p: &[f64]) -> Result<Shape, String> {
        let name_lc = name.to_ascii_lowercase();
        let (count, labels) = match name_lc.as_str() {
            "trimf" => (3, "[a b c]"),
            "trapmf" => (4, "[a b c d]"),
            "gaussmf" => (2, "[sigma c]"),
            "gauss2mf" => (4, "[sig1 c1 sig2 c2]"),
            "gbellmf" => (3, "[a b c]"),
            "sigmf" => (2, "[a c]"),
            "dsigmf" | "psigmf" => (4, "[a1 c1 a2 c2]"),
            "zmf" | "smf" => (2, "[a b]"),
            "pimf" => (4, "[a b c d]"),
            _ => {
                return Err(format!(
                    "unknown membership function type '{name}' (known: {}, and constant, linear for Sugeno outputs)",
                    SHAPE_NAMES.join(", ")
                ));
            }
        };
        if p.len() != count {
            return Err(format!(
                "{name_lc} needs {count} parameters {labels}, got {}",
                p.len()
            ));
        }
        if let Some(i) = p.iter().position(|v| !v.is_finite()) {
            return Err(format!(
                "{name_lc} parameter {} is not a finite number",
                i + 1
            ));
        }
        let s = match name_lc.as_str() {
            "trimf" => Shape::Trimf {
                a: p[0],
                b: p[1],
                c: p[2],
            },
            "trapmf" => Shape::Trapmf {
                a: p[0],
                b: p[1],
                c: p[2],
                d: p[3],
            },
            "gaussmf" => Shape::Gaussmf {
                sigma: p[0],
                c: p[1],
            },
            "gauss2mf" => Shape::Gauss2mf {
                sigma1: p[0],
                c1: p[1],
                sigma2: p[2],
                c2: p[3],
            },
            "gbellmf" => Shape::Gbellmf {
                a: p[0],
                b: p[1],
                c: p[2],
            },
            "sigmf" => Shape::Sigmf { a: p[0], c: p[1] },
            "dsigmf" => Shape::Dsigmf {
                a1: p[0],
                c1: p[1],
                a2: p[2],
                c2: p[3],
            },
            "psigmf" => Shape::Psigmf {
                a1: p[0],
                c1: p[1],
                a2: p[2],
                c2: p[3],
            },
            "zmf" => Shape::Zmf { a: p[0], b: p[1] },
            "smf" => Shape::Smf { a: p[0], b: p[1] },
            _ => Shape::Pimf {
                a: p[0],
                b: p[1],
                c: p[2],
                d: p[3],
            },
        };
        s.check()?;
        Ok(s)
    }

    /// MATLAB's conditions on the parameters (`trimf.m`, `trapmf.m`, `fis.c`).
    pub fn check(&self) -> Result<(), String> {
        let params = self.params();
        if let Some(i) = params.iter().position(|v| !v.is_finite()) {
            return Err(format!(
                "{} parameter {} is not a finite number",
                self.name(),
                i + 1
            ));
        }
        match *self {
            Shape::Trimf { a, b, c } => {
                if a > b {
                    return Err(format!("trimf [{a} {b} {c}]: illegal parameters, a > b"));
                }
                if b > c {
                    return Err(format!("trimf [{a} {b} {c}]: illegal parameters, b > c"));
                }
            }
            Shape::Trapmf { a, b, c, d } => {
                if a > b {
                    return Err(format!(
                        "trapmf [{a} {b} {c} {d}]: illegal parameters, a > b"
                    ));
                }
                if c > d {
                    return Err(format!(
                        "trapmf [{a} {b} {c} {d}]: illegal parameters, c > d"
                    ));
                }
            }
            Shape::Gaussmf { sigma: 0.0, .. } => {
                return Err("gaussmf: sigma must be non-zero".into());
            }
            Shape::Gauss2mf { sigma1, sigma2, .. } if sigma1 == 0.0 || sigma2 == 0.0 => {
                return Err("gauss2mf: sig1 and sig2 must be non-zero".into());
            }
            Shape::Gbellmf { a: 0.0, .. } => {
                return Err("gbellmf: a must be non-zero".into());
            }
            _ => {}
        }
        Ok(())
    }

    /// The MATLAB type name.
    pub fn name(&self) -> &'static str {
        match self {
            Shape::Trimf { .. } => "trimf",
            Shape::Trapmf { .. } => "trapmf",
            Shape::Gaussmf { .. } => "gaussmf",
            Shape::Gauss2mf { .. } => "gauss2mf",
            Shape::Gbellmf { .. } => "gbellmf",
            Shape::Sigmf { .. } => "sigmf",
            Shape::Dsigmf { .. } => "dsigmf",
            Shape::Psigmf { .. } => "psigmf",
            Shape::Zmf { .. } => "zmf",
            Shape::Smf { .. } => "smf",
            Shape::Pimf { .. } => "pimf",
        }
    }

    /// The parameters in MATLAB's order.
    pub fn params(&self) -> Vec<f64> {
        match *self {
            Shape::Trimf { a, b, c } => vec![a, b, c],
            Shape::Trapmf { a, b, c, d } => vec![a, b, c, d],
            Shape::Gaussmf { sigma, c } => vec![sigma, c],
            Shape::Gauss2mf {
                sigma1,
                c1,
                sigma2,
                c2,
            } => vec![sigma1, c1, sigma2, c2],
            Shape::Gbellmf { a, b, c } => vec![a, b, c],
            Shape::Sigmf { a, c } => vec![a, c],
            Shape::Dsigmf { a1, c1, a2, c2 } | Shape::Psigmf { a1, c1, a2, c2 } => {
                vec![a1, c1, a2, c2]
            }
            Shape::Zmf { a, b } | Shape::Smf { a, b } => vec![a, b],
            Shape::Pimf { a, b, c, d } => vec![a, b, c, d],
        }
    }

    /// The derivative of [`Shape::eval`] at `x` where the shape is smooth
    /// (at a break point, one side's; 0 at a gbellmf's centre). Exact mode
    /// places a smooth maximum of a sum or probor of outputs by its sign,
    /// to rounding (the sign of a difference of values places it only to
    /// about `eps / h` of the scale).
    pub(crate) fn slope(&self, x: f64) -> f64 {
        // (value, slope) of a Gaussian flank and of a sigmoid.
        let gauss = |sigma: f64, c: f64| {
            let y = (-(x - c) * (x - c) / (2.0 * sigma * sigma)).exp();
            (y, -y * (x - c) / (sigma * sigma))
        };
        let sigmoid = |a: f64, c: f64| {
            let s = sig(a, c, x);
            (s, a * s * (1.0 - s))
        };
        let s_z = |a: f64, b: f64, rising: bool| {
            let (y, d) = if rising {
                (smf(a, b, x), smf_slope(a, b, x))
            } else {
                (zmf(a, b, x), zmf_slope(a, b, x))
            };
            // a >= b is a step: flat on either side.
            (y, if a < b { d } else { 0.0 })
        };
        match *self {
            Shape::Trimf { a, b, c } => {
                if a < x && x < b {
                    1.0 / (b - a)
                } else if b < x && x < c {
                    -1.0 / (c - b)
                } else {
                    0.0
                }
            }
            Shape::Trapmf { a, b, c, d } => {
                let (y1, d1) = if x >= b {
                    (1.0, 0.0)
                } else if x < a {
                    (0.0, 0.0)
                } else {
                    ((x - a) / (b - a), 1.0 / (b - a))
                };
                let (y2, d2) = if x <= c {
                    (1.0, 0.0)
                } else if x > d {
                    (0.0, 0.0)
                } else {
                    ((d - x) / (d - c), -1.0 / (d - c))
                };
                if y1 <= y2 { d1 } else { d2 }
            }
            Shape::Gaussmf { sigma, c } => gauss(sigma, c).1,
            Shape::Gauss2mf {
                sigma1,
                c1,
                sigma2,
                c2,
            } => {
                let (y1, d1) = if x <= c1 {
                    gauss(sigma1, c1)
                } else {
                    (1.0, 0.0)
                };
                let (y2, d2) = if x >= c2 {
                    gauss(sigma2, c2)
                } else {
                    (1.0, 0.0)
                };
                d1 * y2 + y1 * d2
            }
            Shape::Gbellmf { a, b, c } => {
                // y = 1 / (1 + t^b), t = ((x - c) / a)^2: dy/dx = -y^2 b t^(b-1) 2 (x - c) / a^2.
                let u = (x - c) / a;
                let t = u * u;
                if t == 0.0 {
                    return 0.0;
                }
                let y = 1.0 / (1.0 + t.powf(b));
                -y * y * b * t.powf(b - 1.0) * 2.0 * u / a
            }
            Shape::Sigmf { a, c } => sigmoid(a, c).1,
            Shape::Dsigmf { a1, c1, a2, c2 } => {
                let ((s1, d1), (s2, d2)) = (sigmoid(a1, c1), sigmoid(a2, c2));
                if s1 >= s2 { d1 - d2 } else { d2 - d1 }
            }
            Shape::Psigmf { a1, c1, a2, c2 } => {
                let ((s1, d1), (s2, d2)) = (sigmoid(a1, c1), sigmoid(a2, c2));
                d1 * s2 + s1 * d2
            }
            Shape::Zmf { a, b } => s_z(a, b, false).1,
            Shape::Smf { a, b } => s_z(a, b, true).1,
            Shape::Pimf { a, b, c, d } => {
                let ((s, ds), (z, dz)) = (s_z(a, b, true), s_z(c, d, false));
                ds * z + s * dz
            }
        }
    }

    /// The degree of membership of `x`, exactly as MATLAB computes it
    /// (no clipping of `x` to any range).
    #[inline]
    pub fn eval(&self, x: f64) -> f64 {
        match *self {
            Shape::Trimf { a, b, c } => {
                // trimf.m: the centre is set last, so x == b is 1 even when a == b or b == c.
                if x == b {
                    1.0
                } else if a < x && x < b {
                    (x - a) / (b - a)
                } else if b < x && x < c {
                    (c - x) / (c - b)
                } else {
                    0.0
                }
            }
            Shape::Trapmf { a, b, c, d } => {
                let y1 = if x >= b {
                    1.0
                } else if x < a {
                    0.0
                } else {
                    (x - a) / (b - a)
                };
                let y2 = if x <= c {
                    1.0
                } else if x > d {
                    0.0
                } else {
                    (d - x) / (d - c)
                };
                y1.min(y2)
            }
            Shape::Gaussmf { sigma, c } => (-(x - c) * (x - c) / (2.0 * sigma * sigma)).exp(),
            Shape::Gauss2mf {
                sigma1,
                c1,
                sigma2,
                c2,
            } => {
                let y1 = if x <= c1 {
                    (-(x - c1) * (x - c1) / (2.0 * sigma1 * sigma1)).exp()
                } else {
                    1.0
                };
                let y2 = if x >= c2 {
                    (-(x - c2) * (x - c2) / (2.0 * sigma2 * sigma2)).exp()
                } else {
                    1.0
                };
                y1 * y2
            }
            Shape::Gbellmf { a, b, c } => {
                let t = (x - c) / a;
                let t = t * t;
                if t == 0.0 && b == 0.0 {
                    0.5
                } else if t == 0.0 && b < 0.0 {
                    0.0
                } else {
                    1.0 / (1.0 + t.powf(b))
                }
            }
            Shape::Sigmf { a, c } => sig(a, c, x),
            Shape::Dsigmf { a1, c1, a2, c2 } => (sig(a1, c1, x) - sig(a2, c2, x)).abs(),
            Shape::Psigmf { a1, c1, a2, c2 } => sig(a1, c1, x) * sig(a2, c2, x),
            Shape::Zmf { a, b } => zmf(a, b, x),
            Shape::Smf { a, b } => smf(a, b, x),
            Shape::Pimf { a, b, c, d } => smf(a, b, x) * zmf(c, d, x),
        }
    }

    /// The points where the formula changes or the function turns, sorted:
    /// between two of them a shape is one polynomial or one smooth monotone piece.
    pub(crate) fn breaks(&self) -> Breaks {
        match *self {
            Shape::Trimf { a, b, c } => Breaks::from_slice(&[a, b, c]),
            Shape::Trapmf { a, b, c, d } => {
                if b > c && a < b && c < d {
                    // The sloped sides overlap: they meet where (x-a)/(b-a) = (d-x)/(d-c).
                    let x = (a * (d - c) + d * (b - a)) / ((d - c) + (b - a));
                    Breaks::from_slice(&[a, b, c, d, x])
                } else {
                    Breaks::from_slice(&[a, b, c, d])
                }
            }
            Shape::Gaussmf { c, .. } => Breaks::from_slice(&[c]),
            Shape::Gauss2mf {
                sigma1,
                c1,
                sigma2,
                c2,
            } => {
                if c1 > c2 {
                    // Both flanks act on [c2, c1]: the peak of their product.
                    let (s1, s2) = (sigma1 * sigma1, sigma2 * sigma2);
                    Breaks::from_slice(&[c2, c1, (c1 * s2 + c2 * s1) / (s1 + s2)])
                } else {
                    Breaks::from_slice(&[c1, c2])
                }
            }
            Shape::Gbellmf { c, .. } | Shape::Sigmf { c, .. } => Breaks::from_slice(&[c]),
            Shape::Dsigmf { a1, c1, a2, c2 } => {
                let mut pts = [f64::NAN; 8];
                pts[0] = c1;
                pts[1] = c2;
                if a1 != a2 {
                    // |s1 - s2| has its kink where the two sigmoid arguments agree.
                    pts[2] = (a1 * c1 - a2 * c2) / (a1 - a2);
                }
                let d = |x: f64| {
                    let s1 = sig(a1, c1, x);
                    let s2 = sig(a2, c2, x);
                    a1 * s1 * (1.0 - s1) - a2 * s2 * (1.0 - s2)
                };
                sign_changes(d, &[a1, a2], &[c1, c2], &mut pts[3..]);
                Breaks::from_slice(&pts)
            }
            Shape::Psigmf { a1, c1, a2, c2 } => {
                let mut pts = [f64::NAN; 8];
                pts[0] = c1;
                pts[1] = c2;
                // The derivative of log(s1 s2), which vanishes at the peak.
                let d = |x: f64| a1 * (1.0 - sig(a1, c1, x)) + a2 * (1.0 - sig(a2, c2, x));
                sign_changes(d, &[a1, a2], &[c1, c2], &mut pts[2..]);
                Breaks::from_slice(&pts)
            }
            Shape::Zmf { a, b } | Shape::Smf { a, b } => {
                if a < b {
                    Breaks::from_slice(&[a, (a + b) / 2.0, b])
                } else {
                    Breaks::from_slice(&[(a + b) / 2.0])
                }
            }
            Shape::Pimf { a, b, c, d } => {
                let mut pts = [f64::NAN; 6];
                pts[0] = (a + b) / 2.0;
                pts[3] = (c + d) / 2.0;
                if a < b {
                    pts[1] = a;
                    pts[2] = b;
                }
                if c < d {
                    pts[4] = c;
                    pts[5] = d;
                }
                let mut all = [f64::NAN; 8];
                all[..6].copy_from_slice(&pts);
                let (lo, hi) = (a.max(c), b.min(d));
                if a < b && c < d && lo < hi {
                    // Where the rising and the falling shoulder overlap their
                    // product can turn: locate its extrema so that every
                    // piece stays monotone.
                    let slope = |x: f64| {
                        smf(a, b, x) * zmf_slope(c, d, x) + smf_slope(a, b, x) * zmf(c, d, x)
                    };
                    roots_on(slope, lo, hi, &mut all[6..]);
                }
                Breaks::from_slice(&all)
            }
        }
    }

    /// The piece on the open interval between the break points around `m`.
    pub(crate) fn piece_at(&self, m: f64) -> Piece {
        match *self {
            Shape::Trimf { a, b, c } => {
                if a < m && m < b {
                    Piece::Poly(Poly::new(a, 0.0, 1.0 / (b - a), 0.0))
                } else if b < m && m < c {
                    Piece::Poly(Poly::new(c, 0.0, -1.0 / (c - b), 0.0))
                } else {
                    Piece::Poly(Poly::constant(0.0))
                }
            }
            Shape::Trapmf { a, b, c, d } => {
                let y1 = if m >= b {
                    Poly::constant(1.0)
                } else if m < a {
                    Poly::constant(0.0)
                } else {
                    Poly::new(a, 0.0, 1.0 / (b - a), 0.0)
                };
                let y2 = if m <= c {
                    Poly::constant(1.0)
                } else if m > d {
                    Poly::constant(0.0)
                } else {
                    Poly::new(d, 0.0, -1.0 / (d - c), 0.0)
                };
                Piece::Poly(if y1.eval(m) <= y2.eval(m) { y1 } else { y2 })
            }
            Shape::Gauss2mf { c1, c2, .. } if c1 < m && m < c2 => Piece::Poly(Poly::constant(1.0)),
            Shape::Gbellmf { b: 0.0, .. } => Piece::Poly(Poly::constant(0.5)),
            Shape::Sigmf { a: 0.0, .. } => Piece::Poly(Poly::constant(0.5)),
            Shape::Zmf { a, b } => Piece::Poly(zmf_piece(a, b, m)),
            Shape::Smf { a, b } => Piece::Poly(smf_piece(a, b, m)),
            Shape::Pimf { a, b, c, d } => match smf_piece(a, b, m).product(&zmf_piece(c, d, m)) {
                Some(p) => Piece::Poly(p),
                None => Piece::Smooth,
            },
            _ => Piece::Smooth,
        }
    }
}

/// Roots of a derivative-like function `d`, found by a scan over the region
/// where the sigmoids `(a_k, c_k)` are not saturated and refined by bisection;
/// written into `out` (at most its length). Returns how many were found.
fn sign_changes(d: impl Fn(f64) -> f64, a: &[f64], c: &[f64], out: &mut [f64]) -> usize {
    let slope = a
        .iter()
        .map(|v| v.abs())
        .filter(|v| *v > 0.0)
        .fold(f64::INFINITY, f64::min);
    if !slope.is_finite() {
        return 0;
    }
    // Beyond 40 / |a| from its centre a sigmoid is within e^-40 of 0 or 1.
    let lo = c.iter().copied().fold(f64::INFINITY, f64::min) - 40.0 / slope;
    let hi = c.iter().copied().fold(f64::NEG_INFINITY, f64::max) + 40.0 / slope;
    const STEPS: usize = 4000;
    let mut found = 0;
    let mut x0 = lo;
    let mut d0 = d(x0);
    for i in 1..=STEPS {
        let x1 = lo + (hi - lo) * (i as f64) / (STEPS as f64);
        let d1 = d(x1);
        if d0 != 0.0 && d1 != 0.0 && (d0 < 0.0) != (d1 < 0.0) && found < out.len() {
            let (mut u, mut v, du) = (x0, x1, d0);
            for _ in 0..200 {
                let m = 0.5 * (u + v);
                if m <= u || m >= v {
                    break;
                }
                let dm = d(m);
                if (dm < 0.0) == (du < 0.0) {
                    u = m;
                } else {
                    v = m;
                }
            }
            out[found] = 0.5 * (u + v);
            found += 1;
        }
        x0 = x1;
        d0 = d1;
    }
    found
}

/// A membership function of a fuzzy system: a shape (inputs, Mamdani
/// outputs) or a Sugeno output function.
#[derive(Clone, Debug, PartialEq)]
pub enum MembershipFunction {
    /// One of MATLAB's eleven shapes.
    Shape(Shape),
    /// Sugeno `constant [c]`: the rule output is `c`.
    Constant(f64),
    /// Sugeno `linear [c1 ... cn c0]`: the rule output is
    /// `c1 x1 + ... + cn xn + c0` (MATLAB's order: the constant term last).
    Linear(Vec<f64>),
}

impl MembershipFunction {
    /// A membership function from its MATLAB type name and parameters. The
    /// parameter count of `linear` (number of inputs + 1) is checked by the system.
    pub fn from_matlab(name: &str, params: &[f64]) -> Result<Self, String> {
        match name.to_ascii_lowercase().as_str() {
            "constant" => {
                if params.len() != 1 {
                    return Err(format!(
                        "constant needs 1 parameter [c], got {}",
                        params.len()
                    ));
                }
                if !params[0].is_finite() {
                    return Err("constant parameter 1 is not a finite number".into());
                }
                Ok(MembershipFunction::Constant(params[0]))
            }
            "linear" => {
                if params.is_empty() {
                    return Err(
                        "linear needs NumInputs + 1 parameters [c1 ... cn c0], got 0".into(),
                    );
                }
                if let Some(i) = params.iter().position(|v| !v.is_finite()) {
                    return Err(format!("linear parameter {} is not a finite number", i + 1));
                }
                Ok(MembershipFunction::Linear(params.to_vec()))
            }
            _ => Shape::from_matlab(name, params).map(MembershipFunction::Shape),
        }
    }

    /// The MATLAB type name.
    pub fn type_name(&self) -> &'static str {
        match self {
            MembershipFunction::Shape(s) => s.name(),
            MembershipFunction::Constant(_) => "constant",
            MembershipFunction::Linear(_) => "linear",
        }
    }

    /// The parameters in MATLAB's order.
    pub fn params(&self) -> Vec<f64> {
        match self {
            MembershipFunction::Shape(s) => s.params(),
            MembershipFunction::Constant(c) => vec![*c],
            MembershipFunction::Linear(p) => p.clone(),
        }
    }

    /// The shape, if this is not a Sugeno output function.
    pub fn shape(&self) -> Option<&Shape> {
        match self {
            MembershipFunction::Shape(s) => Some(s),
            _ => None,
        }
    }

    /// `trimf [a b c]`.
    pub fn trimf(a: f64, b: f64, c: f64) -> Self {
        MembershipFunction::Shape(Shape::Trimf { a, b, c })
    }

    /// `zmf [a b]`.
    pub fn zmf(a: f64, b: f64) -> Self {
        MembershipFunction::Shape(Shape::Zmf { a, b })
    }

    /// `smf [a b]`.
    pub fn smf(a: f64, b: f64) -> Self {
        MembershipFunction::Shape(Shape::Smf { a, b })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn s(name: &str, p: &[f64]) -> Shape {
        Shape::from_matlab(name, p).unwrap()
    }

    #[test]
    fn slope_is_the_derivative_of_the_formula() {
        // Central differences (h = 1e-6: error about 1e-10 here) between
        // the break points, where every shape is smooth; with the breaks'
        // own neighbourhoods left out.
        let shapes = [
            s("trimf", &[-1.0, 0.5, 2.0]),
            s("trapmf", &[-2.0, -1.0, 1.0, 3.0]),
            s("trapmf", &[-2.0, 1.0, -1.0, 3.0]),
            s("gaussmf", &[0.8, 0.3]),
            s("gauss2mf", &[0.5, -1.0, 0.7, 1.0]),
            s("gauss2mf", &[0.5, 1.0, 0.7, -1.0]),
            s("gbellmf", &[1.5, 2.1, 0.4]),
            s("gbellmf", &[-0.7, 0.6, -0.2]),
            s("sigmf", &[3.0, 0.5]),
            s("sigmf", &[-2.0, -1.0]),
            s("dsigmf", &[5.0, -1.0, 2.0, 1.5]),
            s("psigmf", &[4.0, -1.0, -3.0, 2.0]),
            s("zmf", &[-1.0, 2.0]),
            s("smf", &[-1.0, 2.0]),
            s("smf", &[1.0, -1.0]),
            s("pimf", &[-3.0, -1.0, 1.0, 3.0]),
            s("pimf", &[-3.0, 1.0, -1.0, 3.0]),
        ];
        let h = 1e-6;
        for sh in shapes {
            let mut breaks: Vec<f64> = sh.breaks().as_slice().to_vec();
            if let Shape::Dsigmf { a1, c1, a2, c2 } = sh {
                breaks.push((a1 * c1 - a2 * c2) / (a1 - a2)); // |s1 - s2|'s kink
            }
            for i in 0..=2000 {
                let x = -5.0 + 10.0 * i as f64 / 2000.0 + 1e-3;
                if breaks.iter().any(|b| (x - b).abs() < 1e-4) {
                    continue;
                }
                let fd = (sh.eval(x + h) - sh.eval(x - h)) / (2.0 * h);
                let d = sh.slope(x);
                assert!(
                    (fd - d).abs() <= 1e-7 * (1.0 + d.abs()),
                    "{sh:?} at {x}: slope {d}, central difference {fd}"
                );
            }
        }
    }

    #[test]
    fn pieces_agree_with_the_formula() {
        // On every interval between break points the reported piece must
        // reproduce the MATLAB formula (polynomial pieces exactly up to rounding).
        let shapes = [
            s("trimf", &[-1.0, 0.5, 2.0]),
            s("trimf", &[0.0, 0.0, 1.0]),
            s("trapmf", &[-2.0, -1.0, 1.0, 3.0]),
            s("trapmf", &[-2.0, 1.0, -1.0, 3.0]),
            s("zmf", &[-1.0, 2.0]),
            s("smf", &[-1.0, 2.0]),
            s("zmf", &[1.0, 1.0]),
            s("pimf", &[-3.0, -1.0, 1.0, 3.0]),
            s("gauss2mf", &[0.5, -1.0, 0.7, 1.0]),
        ];
        for sh in shapes {
            let b = sh.breaks();
            let mut edges = vec![-10.0];
            edges.extend_from_slice(b.as_slice());
            edges.push(10.0);
            for w in edges.windows(2) {
                let (u, v) = (w[0], w[1]);
                if v - u < 1e-9 {
                    continue;
                }
                let piece = sh.piece_at(0.5 * (u + v));
                for k in 1..20 {
                    let x = u + (v - u) * k as f64 / 20.0;
                    if let Piece::Poly(p) = piece {
                        assert!(
                            (p.eval(x) - sh.eval(x)).abs() < 1e-12,
                            "{sh:?} at {x}: {} vs {}",
                            p.eval(x),
                            sh.eval(x)
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn smooth_pieces_are_monotone() {
        let shapes = [
            s("gaussmf", &[0.7, 0.3]),
            s("gauss2mf", &[0.5, 1.0, 0.7, -1.0]),
            s("gbellmf", &[1.0, 2.5, 0.3]),
            s("sigmf", &[-3.0, 0.2]),
            s("dsigmf", &[5.0, -1.0, 2.0, 1.5]),
            s("dsigmf", &[5.0, -1.0, -2.0, 1.5]),
            s("psigmf", &[2.0, -1.0, -5.0, 1.5]),
            s("pimf", &[-3.0, 1.0, -1.0, 3.0]),
            s("pimf", &[-3.0, 2.5, -2.0, 0.5]),
        ];
        for sh in shapes {
            let b = sh.breaks();
            let mut edges = vec![-10.0];
            edges.extend(b.as_slice().iter().copied().filter(|x| x.abs() < 10.0));
            edges.push(10.0);
            for w in edges.windows(2) {
                let (u, v) = (w[0], w[1]);
                let mut prev = sh.eval(u);
                let mut dir = 0.0_f64;
                for k in 1..=400 {
                    let x = u + (v - u) * k as f64 / 400.0;
                    let y = sh.eval(x);
                    let step = y - prev;
                    if step.abs() > 1e-13 {
                        if dir == 0.0 {
                            dir = step.signum();
                        }
                        assert!(step * dir > 0.0, "{sh:?} not monotone on [{u}, {v}] at {x}");
                    }
                    prev = y;
                }
            }
        }
    }
}
