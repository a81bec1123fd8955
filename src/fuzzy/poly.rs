//! Quadratic polynomials about a local origin: the pieces of the piecewise
//! membership functions (trimf, trapmf, zmf, smf, pimf) that the exact
//! continuous defuzzifier integrates in closed form.

/// `p(x) = c0 + c1 t + c2 t^2` with `t = x - x0`. Keeping the origin near the
/// interval in use avoids the cancellation a global monomial basis would suffer.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Poly {
    pub x0: f64,
    pub c0: f64,
    pub c1: f64,
    pub c2: f64,
}

impl Poly {
    pub fn constant(c: f64) -> Self {
        Poly {
            x0: 0.0,
            c0: c,
            c1: 0.0,
            c2: 0.0,
        }
    }

    /// `c0 + c1 (x - x0) + c2 (x - x0)^2`.
    pub fn new(x0: f64, c0: f64, c1: f64, c2: f64) -> Self {
        Poly { x0, c0, c1, c2 }
    }

    #[inline]
    pub fn is_constant(&self) -> bool {
        self.c1 == 0.0 && self.c2 == 0.0
    }

    #[inline]
    pub fn eval(&self, x: f64) -> f64 {
        let t = x - self.x0;
        self.c0 + t * (self.c1 + t * self.c2)
    }

    /// The same polynomial about another origin.
    #[inline]
    pub fn shifted(&self, x1: f64) -> Self {
        let d = x1 - self.x0;
        Poly {
            x0: x1,
            c0: self.c0 + d * (self.c1 + d * self.c2),
            c1: self.c1 + 2.0 * self.c2 * d,
            c2: self.c2,
        }
    }

    #[inline]
    pub fn scaled(&self, k: f64) -> Self {
        Poly {
            x0: self.x0,
            c0: k * self.c0,
            c1: k * self.c1,
            c2: k * self.c2,
        }
    }

    /// `1 - p` (a NOT in a rule).
    #[inline]
    pub fn complement(&self) -> Self {
        Poly {
            x0: self.x0,
            c0: 1.0 - self.c0,
            c1: -self.c1,
            c2: -self.c2,
        }
    }

    /// `p * q`, if it stays a quadratic (one of them constant).
    pub fn product(&self, q: &Poly) -> Option<Self> {
        if q.is_constant() {
            Some(self.scaled(q.c0))
        } else if self.is_constant() {
            Some(q.scaled(self.c0))
        } else {
            None
        }
    }

    /// `p + q` about the origin of `p`.
    #[inline]
    pub fn plus(&self, q: &Poly) -> Self {
        let q = q.shifted(self.x0);
        Poly {
            x0: self.x0,
            c0: self.c0 + q.c0,
            c1: self.c1 + q.c1,
            c2: self.c2 + q.c2,
        }
    }

    /// `(integral of p, integral of x p)` over `[u, v]`, in closed form.
    #[inline]
    pub fn moments(&self, u: f64, v: f64) -> (f64, f64) {
        // About the origin u, with h = v - u: integral of p = c0 h + c1 h^2/2 + c2 h^3/3,
        // integral of t p = c0 h^2/2 + c1 h^3/3 + c2 h^4/4, and x = u + t.
        let p = self.shifted(u);
        let h = v - u;
        let h2 = h * h;
        let h3 = h2 * h;
        let area = p.c0 * h + p.c1 * h2 / 2.0 + p.c2 * h3 / 3.0;
        let first = p.c0 * h2 / 2.0 + p.c1 * h3 / 3.0 + p.c2 * h3 * h / 4.0;
        (area, first + u * area)
    }

    /// Integral of `p` over `[u, x]`.
    #[inline]
    pub fn area(&self, u: f64, x: f64) -> f64 {
        let p = self.shifted(u);
        let h = x - u;
        h * (p.c0 + h * (p.c1 / 2.0 + h * p.c2 / 3.0))
    }

    /// The roots of `p(x) = level` strictly inside `(u, v)`, in increasing order.
    pub fn roots_of_level(&self, level: f64, u: f64, v: f64) -> Roots {
        if self.c2 == 0.0 {
            // A line (the common case: trimf, trapmf sides): no square root needed.
            let mut r = Roots::default();
            if self.c1 != 0.0 {
                let x = self.x0 + (level - self.c0) / self.c1;
                if x > u && x < v {
                    r.push(x);
                }
            }
            return r;
        }
        if self.c1 == 0.0 {
            // Vertex form (the pieces of smf, zmf and pimf): solved about the
            // vertex, (x - x0)^2 = (level - c0) / c2. Shifted to u first, a
            // level of 1.7e-18 was lost against the value at u, and the
            // crossing moved 4e-10 onto the vertex (lom 2.6e-11 of the
            // range off, 10,000-system runs).
            let mut r = Roots::default();
            let s = (level - self.c0) / self.c2;
            if s >= 0.0 {
                let d = s.sqrt();
                for x in [self.x0 - d, self.x0 + d] {
                    if x > u && x < v && (r.n == 0 || x != r.x[0]) {
                        r.push(x);
                    }
                }
            }
            return r;
        }
        let mut p = self.shifted(u);
        p.c0 -= level;
        quadratic_roots(p.c2, p.c1, p.c0, v - u).offset(u)
    }

    /// The points strictly inside `(u, v)` where `p` and `q` cross, in increasing order.
    #[inline]
    pub fn crossings(&self, q: &Poly, u: f64, v: f64) -> Roots {
        if self.c2 == q.c2 {
            // Their difference is a line: it crosses zero inside iff its end values
            // have opposite signs.
            let mut r = Roots::default();
            let du = self.eval(u) - q.eval(u);
            let dv = self.eval(v) - q.eval(v);
            if (du < 0.0 && dv > 0.0) || (du > 0.0 && dv < 0.0) {
                let x = u + du * (v - u) / (du - dv);
                if x > u && x < v {
                    r.push(x);
                }
            }
            return r;
        }
        let p = self.shifted(u);
        let q = q.shifted(u);
        quadratic_roots(p.c2 - q.c2, p.c1 - q.c1, p.c0 - q.c0, v - u).offset(u)
    }

    /// The lowest and highest values of `p` on `[u, v]`.
    #[inline]
    pub fn range_on(&self, u: f64, v: f64) -> (f64, f64) {
        let (a, b) = (self.eval(u), self.eval(v));
        let (mut lo, mut hi) = if a < b { (a, b) } else { (b, a) };
        if self.c2 != 0.0 {
            let xv = if self.c1 == 0.0 {
                self.x0
            } else {
                self.x0 - self.c1 / (2.0 * self.c2)
            };
            if xv > u && xv < v {
                let y = self.eval(xv);
                lo = lo.min(y);
                hi = hi.max(y);
            }
        }
        (lo, hi)
    }

    /// Whether `p` has no turning point strictly inside `(u, v)`.
    #[inline]
    pub fn is_monotone_on(&self, u: f64, v: f64) -> bool {
        if self.c2 == 0.0 {
            return true;
        }
        let xv = self.x0 - self.c1 / (2.0 * self.c2);
        !(xv > u && xv < v)
    }

    /// The largest value of `p` on `[u, v]` and where it is reached (the leftmost such point).
    pub fn max_on(&self, u: f64, v: f64) -> (f64, f64) {
        let mut best = (self.eval(u), u);
        let pv = self.eval(v);
        if pv > best.0 {
            best = (pv, v);
        }
        if self.c2 < 0.0 {
            let xv = self.x0 - self.c1 / (2.0 * self.c2);
            if xv > u && xv < v {
                let pxv = self.eval(xv);
                if pxv > best.0 {
                    best = (pxv, xv);
                }
            }
        }
        best
    }
}

/// Up to two real numbers, increasing.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Roots {
    pub n: usize,
    pub x: [f64; 2],
}

impl Roots {
    fn push(&mut self, t: f64) {
        self.x[self.n] = t;
        self.n += 1;
    }

    fn offset(mut self, u: f64) -> Self {
        for t in &mut self.x[..self.n] {
            *t += u;
        }
        self
    }

    pub fn as_slice(&self) -> &[f64] {
        &self.x[..self.n]
    }
}

/// Roots of `a t^2 + b t + c = 0` with `0 < t < h`, increasing; none when the
/// polynomial vanishes identically (no isolated crossing).
fn quadratic_roots(a: f64, b: f64, c: f64, h: f64) -> Roots {
    let mut r = Roots::default();
    let keep = |t: f64, r: &mut Roots| {
        if t > 0.0 && t < h && t.is_finite() {
            r.push(t);
        }
    };
    // A quadratic term that is rounding noise against the others over the
    // interval is treated as zero, so near-linear differences solve as lines.
    let scale = (b.abs() * h).max(c.abs());
    if a == 0.0 || a.abs() * h * h <= 1e-14 * scale {
        if b != 0.0 {
            keep(-c / b, &mut r);
        }
        return r;
    }
    let disc = b * b - 4.0 * a * c;
    if disc < 0.0 {
        return r;
    }
    // The stable pair of formulas: no subtraction of nearly equal numbers.
    let q = -0.5 * (b + b.signum() * disc.sqrt());
    let (t1, t2) = if q == 0.0 { (0.0, 0.0) } else { (q / a, c / q) };
    let (lo, hi) = if t1 <= t2 { (t1, t2) } else { (t2, t1) };
    keep(lo, &mut r);
    if hi != lo {
        keep(hi, &mut r);
    }
    r
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn moments_of_a_quadratic() {
        // p(x) = x^2 on [1, 2]: area 7/3, first moment 15/4.
        let p = Poly::new(0.0, 0.0, 0.0, 1.0);
        let (a, m) = p.moments(1.0, 2.0);
        assert!((a - 7.0 / 3.0).abs() < 1e-15);
        assert!((m - 15.0 / 4.0).abs() < 1e-15);
        assert!((p.area(1.0, 2.0) - 7.0 / 3.0).abs() < 1e-15);
    }

    #[test]
    fn roots_and_crossings() {
        // (x - 1)(x - 3) = x^2 - 4x + 3 = 0 inside (0, 4): 1 and 3.
        let p = Poly::new(0.0, 3.0, -4.0, 1.0);
        let r = p.roots_of_level(0.0, 0.0, 4.0);
        assert_eq!(r.n, 2);
        assert!((r.x[0] - 1.0).abs() < 1e-15 && (r.x[1] - 3.0).abs() < 1e-15);
        // Only 3 lies inside (2, 4).
        assert_eq!(p.roots_of_level(0.0, 2.0, 4.0).as_slice(), &[3.0]);
        // A line x/2 crosses the constant 0.25 at 0.5.
        let line = Poly::new(0.0, 0.0, 0.5, 0.0);
        let c = line.crossings(&Poly::constant(0.25), 0.0, 1.0);
        assert_eq!(c.as_slice(), &[0.5]);
        // Identical polynomials do not cross.
        assert_eq!(line.crossings(&line, 0.0, 1.0).n, 0);
    }

    #[test]
    fn shift_keeps_values() {
        let p = Poly::new(0.3, 0.7, -1.1, 2.5);
        let q = p.shifted(-1.7);
        for x in [-2.0, -0.5, 0.0, 0.3, 1.9] {
            assert!((p.eval(x) - q.eval(x)).abs() < 1e-13);
        }
        let (m, at) = Poly::new(1.0, 1.0, 0.0, -1.0).max_on(0.0, 3.0);
        assert_eq!((m, at), (1.0, 1.0));
    }
}
