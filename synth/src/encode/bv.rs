//! Exact bit-vector arithmetic over BDDs.
//!
//! A [`Bv`] is a two's-complement vector (least significant bit first) together with a static
//! interval `[lo, hi]` that contains every value it can take (where it is defined). Its width
//! is always the smallest signed width that holds the interval, so an operation whose result
//! interval is computed first can work modulo `2^width` and still never wrap.
//!
//! Intervals are `i128` so that the interval of a sum or product of two `i64` values is exact;
//! results that may leave the `i64` range are cut back by the caller (see
//! `Encoder::checked`), mirroring the checked arithmetic of `Model::eval`.

use crate::bdd::{Engine, Exhausted, Op};

type R<T> = Result<T, Exhausted>;

/// A bit-vector with its static interval.
#[derive(Clone, Debug)]
pub(crate) struct Bv<B> {
    /// Two's-complement bits, least significant first; `len() == width_for(lo, hi)`.
    pub bits: Vec<B>,
    /// Smallest possible value.
    pub lo: i128,
    /// Largest possible value.
    pub hi: i128,
}

/// The smallest two's-complement width (at least 1) that holds every value of `[lo, hi]`.
pub(crate) fn width_for(lo: i128, hi: i128) -> usize {
    let mut w = 1usize;
    while w < 128 {
        let half = 1i128 << (w - 1);
        if lo >= -half && hi < half {
            return w;
        }
        w += 1;
    }
    128
}

/// Number of bits of the unsigned code of a domain of `size` values (`0` for one value).
pub(crate) fn code_bits(size: u128) -> u32 {
    let mut b = 0u32;
    while b < 127 && (1u128 << b) < size {
        b += 1;
    }
    b
}

/// Bit-level and vector-level circuits over one engine, folding constants.
pub(crate) struct Ckt<'a, E: Engine> {
    /// The engine.
    pub eng: &'a E,
}

impl<'a, E: Engine> Ckt<'a, E> {
    pub fn tt(&self) -> E::Bdd {
        self.eng.constant(true)
    }
    pub fn ff(&self) -> E::Bdd {
        self.eng.constant(false)
    }
    pub fn cst(&self, b: bool) -> E::Bdd {
        self.eng.constant(b)
    }
    pub fn is_t(&self, a: &E::Bdd) -> bool {
        self.eng.is_const(a, true)
    }
    pub fn is_f(&self, a: &E::Bdd) -> bool {
        self.eng.is_const(a, false)
    }
    pub fn not(&self, a: &E::Bdd) -> E::Bdd {
        self.eng.not(a)
    }
    pub fn and(&self, a: &E::Bdd, b: &E::Bdd) -> R<E::Bdd> {
        if self.is_f(a) || self.is_t(b) {
            return Ok(a.clone());
        }
        if self.is_f(b) || self.is_t(a) {
            return Ok(b.clone());
        }
        self.eng.apply(Op::And, a, b)
    }
    pub fn or(&self, a: &E::Bdd, b: &E::Bdd) -> R<E::Bdd> {
        if self.is_t(a) || self.is_f(b) {
            return Ok(a.clone());
        }
        if self.is_t(b) || self.is_f(a) {
            return Ok(b.clone());
        }
        self.eng.apply(Op::Or, a, b)
    }
    pub fn xor(&self, a: &E::Bdd, b: &E::Bdd) -> R<E::Bdd> {
        if self.is_f(a) {
            return Ok(b.clone());
        }
        if self.is_f(b) {
            return Ok(a.clone());
        }
        if self.is_t(a) {
            return Ok(self.not(b));
        }
        if self.is_t(b) {
            return Ok(self.not(a));
        }
        self.eng.apply(Op::Xor, a, b)
    }
    pub fn iff(&self, a: &E::Bdd, b: &E::Bdd) -> R<E::Bdd> {
        Ok(self.not(&self.xor(a, b)?))
    }
    pub fn imp(&self, a: &E::Bdd, b: &E::Bdd) -> R<E::Bdd> {
        self.or(&self.not(a), b)
    }
    pub fn ite(&self, c: &E::Bdd, t: &E::Bdd, e: &E::Bdd) -> R<E::Bdd> {
        if self.is_t(c) || t == e {
            return Ok(t.clone());
        }
        if self.is_f(c) {
            return Ok(e.clone());
        }
        self.eng.ite(c, t, e)
    }
    pub fn and_all(&self, items: &[E::Bdd]) -> R<E::Bdd> {
        let mut acc = self.tt();
        for x in items {
            acc = self.and(&acc, x)?;
        }
        Ok(acc)
    }
    pub fn or_all(&self, items: &[E::Bdd]) -> R<E::Bdd> {
        let mut acc = self.ff();
        for x in items {
            acc = self.or(&acc, x)?;
        }
        Ok(acc)
    }

    // ----- vectors ------------------------------------------------------------------------

    /// A constant vector.
    pub fn constant(&self, c: i128) -> Bv<E::Bdd> {
        let w = width_for(c, c);
        Bv {
            bits: (0..w).map(|i| self.cst((c >> i) & 1 == 1)).collect(),
            lo: c,
            hi: c,
        }
    }

    /// The bits of `a` sign-extended (or truncated) to `w`.
    pub fn ext(&self, a: &Bv<E::Bdd>, w: usize) -> Vec<E::Bdd> {
        let mut bits: Vec<E::Bdd> = a.bits.iter().take(w).cloned().collect();
        let sign = a.bits.last().cloned().unwrap_or_else(|| self.ff());
        while bits.len() < w {
            bits.push(sign.clone());
        }
        bits
    }

    /// A vector with the given interval from bits that are exact modulo `2^bits.len()`
    /// (truncated or extended to the interval's width). A singleton interval folds to the
    /// constant.
    pub fn make(&self, bits: Vec<E::Bdd>, lo: i128, hi: i128) -> Bv<E::Bdd> {
        if lo == hi {
            return self.constant(lo);
        }
        let w = width_for(lo, hi);
        let tmp = Bv { bits, lo, hi };
        Bv {
            bits: self.ext(&tmp, w),
            lo,
            hi,
        }
    }

    /// `a + b + cin` modulo `2^w` (operands sign-extended to `w`).
    fn add_mod(&self, a: &[E::Bdd], b: &[E::Bdd], cin: E::Bdd, w: usize) -> R<Vec<E::Bdd>> {
        let mut out = Vec::with_capacity(w);
        let mut c = cin;
        for i in 0..w {
            let (x, y) = match (a.get(i), b.get(i)) {
                (Some(x), Some(y)) => (x, y),
                _ => break,
            };
            let xy = self.xor(x, y)?;
            out.push(self.xor(&xy, &c)?);
            if i + 1 < w {
                // carry = x y + c (x xor y)
                let g = self.and(x, y)?;
                let p = self.and(&c, &xy)?;
                c = self.or(&g, &p)?;
            }
        }
        Ok(out)
    }

    /// Exact `a + b`.
    pub fn add(&self, a: &Bv<E::Bdd>, b: &Bv<E::Bdd>) -> R<Bv<E::Bdd>> {
        let (lo, hi) = (a.lo + b.lo, a.hi + b.hi);
        if lo == hi {
            return Ok(self.constant(lo));
        }
        let w = width_for(lo, hi);
        let bits = self.add_mod(&self.ext(a, w), &self.ext(b, w), self.ff(), w)?;
        Ok(self.make(bits, lo, hi))
    }

    /// Exact `a - b`.
    pub fn sub(&self, a: &Bv<E::Bdd>, b: &Bv<E::Bdd>) -> R<Bv<E::Bdd>> {
        let (lo, hi) = (a.lo - b.hi, a.hi - b.lo);
        if lo == hi {
            return Ok(self.constant(lo));
        }
        let w = width_for(lo, hi);
        let nb: Vec<E::Bdd> = self.ext(b, w).iter().map(|x| self.not(x)).collect();
        let bits = self.add_mod(&self.ext(a, w), &nb, self.tt(), w)?;
        Ok(self.make(bits, lo, hi))
    }

    /// Exact `-a`.
    pub fn neg(&self, a: &Bv<E::Bdd>) -> R<Bv<E::Bdd>> {
        self.sub(&self.constant(0), a)
    }

    /// Number of non-constant bits.
    fn free_bits(&self, a: &Bv<E::Bdd>) -> usize {
        a.bits
            .iter()
            .filter(|b| !self.is_t(b) && !self.is_f(b))
            .count()
    }

    /// Exact `a * b` by shift-and-add (the operand with fewer free bits is the multiplier).
    pub fn mul(&self, a: &Bv<E::Bdd>, b: &Bv<E::Bdd>) -> R<Bv<E::Bdd>> {
        let ps = [a.lo * b.lo, a.lo * b.hi, a.hi * b.lo, a.hi * b.hi];
        let lo = ps.iter().copied().min().unwrap_or(0);
        let hi = ps.iter().copied().max().unwrap_or(0);
        if lo == hi {
            return Ok(self.constant(lo));
        }
        let (x, m) = if self.free_bits(a) < self.free_bits(b) {
            (b, a)
        } else {
            (a, b)
        };
        let w = width_for(lo, hi);
        let xs = self.ext(x, w);
        let wm = m.bits.len();
        let mut acc: Vec<E::Bdd> = (0..w).map(|_| self.ff()).collect();
        for (i, mi) in m.bits.iter().enumerate() {
            if i >= w || self.is_f(mi) {
                continue;
            }
            // partial = (x << i) masked by m_i
            let mut part = Vec::with_capacity(w);
            for j in 0..w {
                if j < i {
                    part.push(self.ff());
                } else {
                    part.push(self.and(&xs[j - i], mi)?);
                }
            }
            if i + 1 == wm {
                // sign bit of the multiplier has weight -2^i
                let np: Vec<E::Bdd> = part.iter().map(|p| self.not(p)).collect();
                acc = self.add_mod(&acc, &np, self.tt(), w)?;
            } else {
                acc = self.add_mod(&acc, &part, self.ff(), w)?;
            }
        }
        Ok(self.make(acc, lo, hi))
    }

    /// Unsigned `a >= c` for a constant `c >= 0` (bits of `a` read as unsigned).
    pub fn uge_const(&self, a: &[E::Bdd], c: i128) -> R<E::Bdd> {
        // a >= c  <=>  not (a < c); compute lt from LSB up.
        if c <= 0 {
            return Ok(self.tt());
        }
        if a.len() < 127 && c >= (1i128 << a.len()) {
            return Ok(self.ff());
        }
        let mut lt = self.ff();
        for (i, ai) in a.iter().enumerate() {
            let ci = (c >> i) & 1 == 1;
            // lt_i = if a_i != c_i then c_i else lt_{i-1}
            lt = if ci {
                // a_i = 0 -> true; a_i = 1 -> lt
                self.or(&self.not(ai), &lt)?
            } else {
                // a_i = 1 -> false; a_i = 0 -> lt
                self.and(&self.not(ai), &lt)?
            };
        }
        Ok(self.not(&lt))
    }

    /// Exact `floor(a / d)` for a constant `d > 0`.
    pub fn div_floor(&self, a: &Bv<E::Bdd>, d: i128) -> R<Bv<E::Bdd>> {
        let lo = a.lo.div_euclid(d);
        let hi = a.hi.div_euclid(d);
        if lo == hi {
            return Ok(self.constant(lo));
        }
        if d & (d - 1) == 0 {
            // power of two: arithmetic shift right
            let k = d.trailing_zeros() as usize;
            let w = a.bits.len();
            let bits = self.ext(a, w + k)[k..].to_vec();
            return Ok(self.make(bits, lo, hi));
        }
        // shift the numerator to be non-negative: n = a + K d >= 0, floor(a/d) = floor(n/d) - K
        let k = if a.lo < 0 { (-a.lo + d - 1) / d } else { 0 };
        let n = self.add(a, &self.constant(k * d))?;
        // n >= 0, so its top bit is zero: restoring division on the unsigned bits
        let nw = n.bits.len();
        let rw = width_for(0, 2 * d - 1); // signed width; unsigned uses rw - 1 bits
        let rw = rw.saturating_sub(1).max(1);
        let mut r: Vec<E::Bdd> = (0..rw).map(|_| self.ff()).collect();
        let mut q: Vec<E::Bdd> = (0..nw).map(|_| self.ff()).collect();
        for i in (0..nw).rev() {
            // r = (r << 1) | n_i  (r < d before, so r < 2d fits in rw bits)
            let mut nr = Vec::with_capacity(rw);
            nr.push(n.bits[i].clone());
            nr.extend(r.iter().take(rw - 1).cloned());
            let ge = self.uge_const(&nr, d)?;
            // r - d modulo 2^rw
            let dc: Vec<E::Bdd> = (0..rw).map(|j| self.cst((!d >> j) & 1 == 1)).collect();
            let diff = self.add_mod(&nr, &dc, self.tt(), rw)?;
            let mut next = Vec::with_capacity(rw);
            for j in 0..rw {
                next.push(self.ite(&ge, &diff[j], &nr[j])?);
            }
            r = next;
            q[i] = ge;
        }
        // q is unsigned (nw bits); append a zero sign bit
        q.push(self.ff());
        let qlo = n.lo.div_euclid(d);
        let qhi = n.hi.div_euclid(d);
        let qv = self.make(q, qlo, qhi);
        let res = self.sub(&qv, &self.constant(k))?;
        Ok(self.make(res.bits, lo, hi))
    }

    /// Signed `a < b`.
    pub fn lt(&self, a: &Bv<E::Bdd>, b: &Bv<E::Bdd>) -> R<E::Bdd> {
        if a.hi < b.lo {
            return Ok(self.tt());
        }
        if a.lo >= b.hi {
            return Ok(self.ff());
        }
        let w = a.bits.len().max(b.bits.len());
        let (xa, xb) = (self.ext(a, w), self.ext(b, w));
        let mut lt = self.ff();
        for i in 0..w {
            let d = self.xor(&xa[i], &xb[i])?;
            // differing bit decides: at the sign position a is smaller when a_i = 1
            let dec = if i + 1 == w { &xa[i] } else { &xb[i] };
            lt = self.ite(&d, dec, &lt)?;
        }
        Ok(lt)
    }

    /// `a = b`.
    pub fn eq(&self, a: &Bv<E::Bdd>, b: &Bv<E::Bdd>) -> R<E::Bdd> {
        if a.hi < b.lo || b.hi < a.lo {
            return Ok(self.ff());
        }
        if a.lo == a.hi && b.lo == b.hi {
            return Ok(self.cst(a.lo == b.lo));
        }
        let w = a.bits.len().max(b.bits.len());
        let (xa, xb) = (self.ext(a, w), self.ext(b, w));
        // conjoin from the most significant bit down (keeps intermediates in order)
        let mut acc = self.tt();
        for i in (0..w).rev() {
            let e = self.iff(&xa[i], &xb[i])?;
            acc = self.and(&acc, &e)?;
        }
        Ok(acc)
    }

    /// `if c then a else b`, interval the union.
    pub fn mux(&self, c: &E::Bdd, a: &Bv<E::Bdd>, b: &Bv<E::Bdd>) -> R<Bv<E::Bdd>> {
        if self.is_t(c) {
            return Ok(a.clone());
        }
        if self.is_f(c) {
            return Ok(b.clone());
        }
        let (lo, hi) = (a.lo.min(b.lo), a.hi.max(b.hi));
        let w = width_for(lo, hi);
        let (xa, xb) = (self.ext(a, w), self.ext(b, w));
        let mut bits = Vec::with_capacity(w);
        for i in 0..w {
            bits.push(self.ite(c, &xa[i], &xb[i])?);
        }
        Ok(Bv { bits, lo, hi })
    }

    /// `min(a, b)`.
    pub fn min(&self, a: &Bv<E::Bdd>, b: &Bv<E::Bdd>) -> R<Bv<E::Bdd>> {
        let c = self.lt(a, b)?;
        let m = self.mux(&c, a, b)?;
        Ok(self.make(m.bits, a.lo.min(b.lo), a.hi.min(b.hi)))
    }

    /// `max(a, b)`.
    pub fn max(&self, a: &Bv<E::Bdd>, b: &Bv<E::Bdd>) -> R<Bv<E::Bdd>> {
        let c = self.lt(a, b)?;
        let m = self.mux(&c, b, a)?;
        Ok(self.make(m.bits, a.lo.max(b.lo), a.hi.max(b.hi)))
    }

    /// `|a|` (exact; the caller checks the `i64` range).
    pub fn abs(&self, a: &Bv<E::Bdd>) -> R<Bv<E::Bdd>> {
        if a.lo >= 0 {
            return Ok(a.clone());
        }
        let n = self.neg(a)?;
        if a.hi <= 0 {
            return Ok(n);
        }
        let sign = a.bits.last().cloned().unwrap_or_else(|| self.ff());
        let m = self.mux(&sign, &n, a)?;
        Ok(self.make(m.bits, 0, (-a.lo).max(a.hi)))
    }

    /// `lo <= a <= hi` for constants.
    pub fn in_range(&self, a: &Bv<E::Bdd>, lo: i128, hi: i128) -> R<E::Bdd> {
        let ge = if a.lo >= lo {
            self.tt()
        } else {
            self.not(&self.lt(a, &self.constant(lo))?)
        };
        let le = if a.hi <= hi {
            self.tt()
        } else {
            self.not(&self.lt(&self.constant(hi), a)?)
        };
        self.and(&ge, &le)
    }

    /// Cut the interval to `[lo, hi]` (values outside must be excluded by the caller).
    pub fn clamp(&self, a: &Bv<E::Bdd>, lo: i128, hi: i128) -> Bv<E::Bdd> {
        let (nl, nh) = (a.lo.max(lo), a.hi.min(hi));
        if nl > nh {
            return self.constant(lo.max(a.lo.min(hi)));
        }
        self.make(a.bits.clone(), nl, nh)
    }
}
