//! Exact rationals with 64-bit numerator and denominator; every operation is checked and
//! returns `None` on overflow (the caller reports it).

use std::fmt;

/// A reduced fraction `n / d` with `d > 0`.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash)]
pub(crate) struct Rat {
    pub n: i64,
    pub d: i64,
}

fn gcd128(mut a: i128, mut b: i128) -> i128 {
    a = a.abs();
    b = b.abs();
    while b != 0 {
        let t = a % b;
        a = b;
        b = t;
    }
    a
}

impl Rat {
    pub const ZERO: Rat = Rat { n: 0, d: 1 };
    pub const ONE: Rat = Rat { n: 1, d: 1 };

    /// The integer `n`.
    pub fn int(n: i64) -> Rat {
        Rat { n, d: 1 }
    }

    /// `n / d`, reduced; `None` when `d == 0` or on overflow.
    pub fn new(n: i64, d: i64) -> Option<Rat> {
        Rat::from128(n as i128, d as i128)
    }

    fn from128(n: i128, d: i128) -> Option<Rat> {
        if d == 0 {
            return None;
        }
        let g = gcd128(n, d).max(1);
        let (mut n, mut d) = (n / g, d / g);
        if d < 0 {
            n = -n;
            d = -d;
        }
        Some(Rat {
            n: i64::try_from(n).ok()?,
            d: i64::try_from(d).ok()?,
        })
    }

    pub fn is_int(self) -> bool {
        self.d == 1
    }

    pub fn add(self, o: Rat) -> Option<Rat> {
        let (a, b, c, d) = (self.n as i128, self.d as i128, o.n as i128, o.d as i128);
        Rat::from128(a.checked_mul(d)?.checked_add(c.checked_mul(b)?)?, b * d)
    }

    pub fn neg(self) -> Option<Rat> {
        Some(Rat {
            n: self.n.checked_neg()?,
            d: self.d,
        })
    }

    pub fn sub(self, o: Rat) -> Option<Rat> {
        self.add(o.neg()?)
    }

    pub fn mul(self, o: Rat) -> Option<Rat> {
        Rat::from128(self.n as i128 * o.n as i128, self.d as i128 * o.d as i128)
    }

    pub fn div(self, o: Rat) -> Option<Rat> {
        Rat::from128(self.n as i128 * o.d as i128, self.d as i128 * o.n as i128)
    }

    pub fn abs(self) -> Option<Rat> {
        if self.n < 0 {
            self.neg()
        } else {
            Some(self)
        }
    }

    /// The greatest rational dividing both (both positive): `gcd(a/b, c/d) = gcd(ad, cb) / bd`.
    pub fn gcd(self, o: Rat) -> Option<Rat> {
        let (a, b, c, d) = (self.n as i128, self.d as i128, o.n as i128, o.d as i128);
        let num = gcd128(a.checked_mul(d)?, c.checked_mul(b)?);
        Rat::from128(num, b.checked_mul(d)?)
    }

    /// The scale a constant naturally has: `1 / denominator`.
    pub fn natural_scale(self) -> Rat {
        Rat { n: 1, d: self.d }
    }

    /// `floor(self)`.
    pub fn floor(self) -> i64 {
        self.n.div_euclid(self.d)
    }

    /// `ceil(self)`.
    pub fn ceil(self) -> i64 {
        -((-(self.n as i128)).div_euclid(self.d as i128)) as i64
    }

    /// Nearest integer, ties upward: `floor((2n + d) / 2d)` (matches `Rounding::Nearest`).
    pub fn round_nearest(self) -> Option<i64> {
        let n = 2 * self.n as i128 + self.d as i128;
        i64::try_from(n.div_euclid(2 * self.d as i128)).ok()
    }

    pub fn cmp_rat(self, o: Rat) -> std::cmp::Ordering {
        (self.n as i128 * o.d as i128).cmp(&(o.n as i128 * self.d as i128))
    }
}

impl fmt::Display for Rat {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.d == 1 {
            return write!(f, "{}", self.n);
        }
        // Show terminating decimals as decimals, others as fractions.
        let mut d = self.d;
        let (mut e2, mut e5) = (0u32, 0u32);
        while d % 2 == 0 {
            d /= 2;
            e2 += 1;
        }
        while d % 5 == 0 {
            d /= 5;
            e5 += 1;
        }
        let digits = e2.max(e5);
        if d == 1 && digits <= 18 {
            let p = 10i128.pow(digits);
            let scaled = self.n as i128 * (p / self.d as i128);
            let sign = if scaled < 0 { "-" } else { "" };
            let a = scaled.abs();
            return write!(
                f,
                "{sign}{}.{:0width$}",
                a / p,
                a % p,
                width = digits as usize
            );
        }
        write!(f, "{}/{}", self.n, self.d)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn arithmetic_and_display() {
        let h = Rat::new(1, 2).unwrap();
        let q = Rat::new(1, 4).unwrap();
        assert_eq!(h.gcd(q), Some(q));
        assert_eq!(
            Rat::new(2, 3).unwrap().gcd(Rat::new(1, 2).unwrap()),
            Rat::new(1, 6)
        );
        assert_eq!(h.add(q).unwrap().to_string(), "0.75");
        assert_eq!(Rat::new(-5, 4).unwrap().to_string(), "-1.25");
        assert_eq!(Rat::new(1, 3).unwrap().to_string(), "1/3");
        assert_eq!(Rat::new(-7, 2).unwrap().ceil(), -3);
        assert_eq!(Rat::new(-7, 2).unwrap().floor(), -4);
        assert_eq!(Rat::new(-7, 2).unwrap().round_nearest(), Some(-3));
        assert_eq!(Rat::new(5, 2).unwrap().round_nearest(), Some(3));
        assert_eq!(Rat::int(i64::MAX).add(Rat::ONE), None);
        assert_eq!(Rat::new(1, 0), None);
    }
}
