//! Forward-mode dual numbers on 3-vectors: the exact derivative of a margin formula with respect
//! to one scalar, without writing the chain rule by hand (Algorithm 2's exact gradient).

/// `v + d·ε` with `ε² = 0`: a value and its derivative.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Dual {
    pub v: f64,
    pub d: f64,
}

impl Dual {
    pub fn new(v: f64, d: f64) -> Self {
        Self { v, d }
    }
    pub fn add(self, o: Dual) -> Dual {
        Dual::new(self.v + o.v, self.d + o.d)
    }
    pub fn sub(self, o: Dual) -> Dual {
        Dual::new(self.v - o.v, self.d - o.d)
    }
    pub fn mul(self, o: Dual) -> Dual {
        Dual::new(self.v * o.v, self.d * o.v + self.v * o.d)
    }
    pub fn scale(self, k: f64) -> Dual {
        Dual::new(self.v * k, self.d * k)
    }
    pub fn div(self, o: Dual) -> Dual {
        Dual::new(self.v / o.v, (self.d * o.v - self.v * o.d) / (o.v * o.v))
    }
    pub fn sqrt(self) -> Dual {
        let r = self.v.sqrt();
        Dual::new(r, self.d / (2.0 * r))
    }
    pub fn asin(self) -> Dual {
        Dual::new(self.v.asin(), self.d / (1.0 - self.v * self.v).sqrt())
    }
    /// `atan2(self, x)`.
    pub fn atan2(self, x: Dual) -> Dual {
        let r2 = self.v * self.v + x.v * x.v;
        Dual::new(self.v.atan2(x.v), (x.v * self.d - self.v * x.d) / r2)
    }
}

/// A 3-vector of duals.
pub(crate) type D3 = [Dual; 3];

pub(crate) fn d3(v: [f64; 3], d: [f64; 3]) -> D3 {
    [
        Dual::new(v[0], d[0]),
        Dual::new(v[1], d[1]),
        Dual::new(v[2], d[2]),
    ]
}

pub(crate) fn dot(a: &D3, b: &D3) -> Dual {
    a[0].mul(b[0]).add(a[1].mul(b[1])).add(a[2].mul(b[2]))
}

pub(crate) fn cross(a: &D3, b: &D3) -> D3 {
    [
        a[1].mul(b[2]).sub(a[2].mul(b[1])),
        a[2].mul(b[0]).sub(a[0].mul(b[2])),
        a[0].mul(b[1]).sub(a[1].mul(b[0])),
    ]
}

pub(crate) fn norm(a: &D3) -> Dual {
    dot(a, a).sqrt()
}

pub(crate) fn unit(a: &D3) -> D3 {
    let n = norm(a);
    [a[0].div(n), a[1].div(n), a[2].div(n)]
}

pub(crate) fn neg(a: &D3) -> D3 {
    [a[0].scale(-1.0), a[1].scale(-1.0), a[2].scale(-1.0)]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn derivatives_match_finite_differences() {
        // f(t) = atan2(|a(t) × b|, a(t)·b) with a(t) = unit((1, t, 0.3)), b fixed.
        let f = |t: f64| {
            let a = d3([1.0, t, 0.3], [0.0, 1.0, 0.0]);
            let b = d3([0.2, 0.5, 1.0], [0.0; 3]);
            let ua = unit(&a);
            norm(&cross(&ua, &b)).atan2(dot(&ua, &b))
        };
        let t = 0.7;
        let h = 1e-6;
        let fd = (f(t + h).v - f(t - h).v) / (2.0 * h);
        assert!((f(t).d - fd).abs() < 1e-8, "{} vs {fd}", f(t).d);
        let g = |t: f64| Dual::new(t, 1.0).scale(0.5).asin();
        let fd = (g(0.3 + h).v - g(0.3 - h).v) / (2.0 * h);
        assert!((g(0.3).d - fd).abs() < 1e-8);
    }
}
