//! Bit-blasting a [`Model`] into a symbolic [`Game`]: variable order, bit-vector arithmetic,
//! range obligations. Documented in `docs/encoding.md`.
//!
//! Every integer expression becomes an exact two's-complement bit-vector whose width is chosen
//! from its static interval, so intermediate results never wrap. Every expression also gets a
//! *definedness* BDD (false where a table look-up leaves its table, or where the exact value
//! leaves the `i64` range that `Model::eval` computes in).

mod bv;
mod order;
mod print;
#[cfg(test)]
mod tests;

pub use order::VarOrder;

use crate::bdd::{Budget, Engine, Exhausted, Var};
use crate::error::{Error, Result, Source};
use crate::game::{Bit, BitRole, Control, Game, Goal, Guard, Latch, Objective, Signal};
use crate::model::{Domain, Expr, ExprId, Model, Role, Rounding, Span, Ty, VarId};
use bv::{code_bits, Bv, Ckt};

/// Options of the bit-blaster.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct EncodeOptions {
    /// The static BDD variable order.
    pub order: VarOrder,
}

/// Largest number of bits one variable may need.
const MAX_VAR_BITS: u32 = 62;

/// Bit-blast a model into a game on engine `E` with the default options.
pub fn encode<E: Engine>(model: &Model, budget: Budget) -> Result<Game<E>> {
    encode_with(model, &EncodeOptions::default(), budget)
}

/// Where one model variable's bits live.
#[derive(Clone, Debug)]
struct VarBits {
    /// Current-state (or input) variables, least significant first.
    cur: Vec<Var>,
    /// Next-state variables (state variables only), least significant first.
    next: Vec<Var>,
    /// Raw value of code 0.
    lo: i64,
    /// Largest raw value.
    hi: i64,
    /// Boolean domain.
    boolean: bool,
}

/// The bit layout of a model: BDD variables, names, and per-variable bits.
#[derive(Clone, Debug)]
struct Layout {
    bits: Vec<Bit>,
    vars: Vec<VarBits>,
}

fn src(model: &Model) -> Source {
    if model.source.file.is_empty() {
        Source::new(model.name.clone(), "")
    } else {
        Source::new(model.source.file.clone(), model.source.text.clone())
    }
}

fn bit_role(r: Role) -> BitRole {
    match r {
        Role::State => BitRole::State,
        Role::Input => BitRole::Input,
        Role::Controllable => BitRole::Control,
    }
}

/// Compute widths, the order, and the BDD variable of every model bit.
fn layout(model: &Model, opts: &EncodeOptions) -> Result<Layout> {
    let mut widths = Vec::with_capacity(model.vars.len());
    let mut vars = Vec::with_capacity(model.vars.len());
    for v in &model.vars {
        let (w, lo, hi, boolean) = match v.domain {
            Domain::Bool => (1, 0, 1, true),
            Domain::Int { lo, hi } => {
                if lo > hi {
                    return Err(src(model).error(
                        v.span,
                        format!("variable `{}` has an empty range int[{lo}..{hi}]", v.name),
                        "empty range",
                    ));
                }
                let size = (hi as i128 - lo as i128 + 1) as u128;
                let w = code_bits(size);
                if w > MAX_VAR_BITS {
                    return Err(src(model).error(
                        v.span,
                        format!(
                            "variable `{}` needs {w} bits; at most {MAX_VAR_BITS} are supported",
                            v.name
                        ),
                        "range too large",
                    ));
                }
                (w, lo, hi, false)
            }
        };
        widths.push(w);
        vars.push(VarBits {
            cur: vec![Var(0); w as usize],
            next: Vec::new(),
            lo,
            hi,
            boolean,
        });
    }
    let slots = order::order(model, &widths, opts.order);
    let mut bits: Vec<Bit> = Vec::new();
    for (v, k) in slots {
        let (Some(decl), Some(vb)) = (model.vars.get(v.0 as usize), vars.get_mut(v.0 as usize))
        else {
            continue;
        };
        let name = if vb.boolean {
            decl.name.clone()
        } else {
            format!("{}#{k}", decl.name)
        };
        let cur = Var(bits.len() as u32);
        bits.push(Bit {
            name: name.clone(),
            role: bit_role(decl.role),
        });
        if let Some(slot) = vb.cur.get_mut(k as usize) {
            *slot = cur;
        }
        if decl.role == Role::State {
            let next = Var(bits.len() as u32);
            bits.push(Bit {
                name: format!("{name}'"),
                role: BitRole::Next,
            });
            if vb.next.len() < vb.cur.len() {
                vb.next.resize(vb.cur.len(), Var(0));
            }
            if let Some(slot) = vb.next.get_mut(k as usize) {
                *slot = next;
            }
        }
    }
    Ok(Layout { bits, vars })
}

impl Layout {
    fn signals(&self, model: &Model) -> Vec<Signal> {
        model
            .vars
            .iter()
            .zip(&self.vars)
            .map(|(v, b)| Signal {
                name: v.name.clone(),
                role: bit_role(v.role),
                bits: b.cur.clone(),
                offset: b.lo,
                max: b.hi,
                view: v.view.clone(),
            })
            .collect()
    }
}

/// The kind of an encoded value.
#[derive(Clone, Debug)]
enum Kind<B> {
    Bool(B),
    Int(Bv<B>),
}

/// An encoded expression: its value and where it is defined.
#[derive(Clone, Debug)]
struct Val<B> {
    kind: Kind<B>,
    def: B,
}

/// Encodes expressions of one model, memoized per node.
struct Encoder<'m, 'e, E: Engine> {
    model: &'m Model,
    ckt: Ckt<'e, E>,
    layout: &'m Layout,
    memo: Vec<Option<Val<E::Bdd>>>,
    var_memo: Vec<Option<Val<E::Bdd>>>,
}

impl<'m, 'e, E: Engine> Encoder<'m, 'e, E> {
    fn new(model: &'m Model, eng: &'e E, layout: &'m Layout) -> Self {
        Encoder {
            model,
            ckt: Ckt { eng },
            layout,
            memo: vec![None; model.exprs.len()],
            var_memo: vec![None; model.vars.len()],
        }
    }

    fn bad(&self, span: Span, msg: &str) -> Error {
        src(self.model).error(span, msg.to_string(), "here")
    }

    /// The unsigned code of a variable's bits as a non-negative vector.
    fn code(&self, bits: &[Var], max: i128) -> Bv<E::Bdd> {
        let mut b: Vec<E::Bdd> = bits.iter().map(|v| self.ckt.eng.var(*v)).collect();
        b.push(self.ckt.ff());
        let top = if bits.len() >= 127 {
            max
        } else {
            (1i128 << bits.len()) - 1
        };
        self.ckt.make(b, 0, top.max(0))
    }

    fn var_val(&mut self, v: VarId, span: Span) -> Result<Val<E::Bdd>> {
        if let Some(Some(val)) = self.var_memo.get(v.0 as usize) {
            return Ok(val.clone());
        }
        let Some(vb) = self.layout.vars.get(v.0 as usize) else {
            return Err(self.bad(span, "reference to an undeclared variable"));
        };
        let kind = if vb.boolean {
            match vb.cur.first() {
                Some(x) => Kind::Bool(self.ckt.eng.var(*x)),
                None => Kind::Bool(self.ckt.ff()),
            }
        } else {
            // value = lo + code; the interval assumes a valid code (invalid codes are
            // excluded by init, assume and the control-validity guard)
            let size = vb.hi as i128 - vb.lo as i128;
            let code = self.code(&vb.cur, size);
            let code = Bv {
                lo: 0,
                hi: code.hi.min(size),
                bits: code.bits,
            };
            let val = self.ckt.add(&code, &self.ckt.constant(vb.lo as i128))?;
            Kind::Int(self.ckt.clamp(&val, vb.lo as i128, vb.hi as i128))
        };
        let val = Val {
            kind,
            def: self.ckt.tt(),
        };
        if let Some(slot) = self.var_memo.get_mut(v.0 as usize) {
            *slot = Some(val.clone());
        }
        Ok(val)
    }

    /// Encode `root` (and, iteratively, everything below it).
    fn expr(&mut self, root: ExprId) -> Result<Val<E::Bdd>> {
        let n = self.model.exprs.len();
        if root.0 as usize >= n {
            return Err(self.bad(Span::default(), "reference to a missing expression"));
        }
        let mut busy = vec![false; n];
        let mut stack = vec![(root.0 as usize, false)];
        while let Some((e, ready)) = stack.pop() {
            if self.memo.get(e).is_some_and(|m| m.is_some()) {
                continue;
            }
            let span = self.model.exprs.get(e).map(|n| n.span).unwrap_or_default();
            if !ready {
                match busy.get_mut(e) {
                    Some(b) if *b => return Err(self.bad(span, "cyclic expression")),
                    Some(b) => *b = true,
                    None => return Err(self.bad(span, "reference to a missing expression")),
                }
                stack.push((e, true));
                for k in order::children(self.model, ExprId(e as u32)) {
                    if k >= n {
                        return Err(self.bad(span, "reference to a missing expression"));
                    }
                    if self.memo.get(k).is_some_and(|m| m.is_none()) {
                        stack.push((k, false));
                    }
                }
                continue;
            }
            let v = self.node(ExprId(e as u32))?;
            if let Some(slot) = self.memo.get_mut(e) {
                *slot = Some(v);
            }
            if let Some(b) = busy.get_mut(e) {
                *b = false;
            }
        }
        self.get(root)
    }

    fn get(&self, e: ExprId) -> Result<Val<E::Bdd>> {
        match self.memo.get(e.0 as usize) {
            Some(Some(v)) => Ok(v.clone()),
            _ => Err(self.bad(Span::default(), "expression not encoded")),
        }
    }

    /// Value and definedness as a Boolean (`Model::eval`'s `as_bool`: integers are false).
    fn boolean(&self, e: ExprId) -> Result<(E::Bdd, E::Bdd)> {
        let v = self.get(e)?;
        Ok(match v.kind {
            Kind::Bool(b) => (b, v.def),
            Kind::Int(_) => (self.ckt.ff(), v.def),
        })
    }

    /// Value and definedness as an integer (Booleans as 0/1).
    fn int(&self, e: ExprId) -> Result<(Bv<E::Bdd>, E::Bdd)> {
        let v = self.get(e)?;
        Ok(match v.kind {
            Kind::Int(b) => (b, v.def),
            Kind::Bool(b) => (self.ckt.make(vec![b, self.ckt.ff()], 0, 1), v.def),
        })
    }

    /// The value where it is defined, false elsewhere.
    fn holds(&mut self, e: ExprId) -> Result<E::Bdd> {
        self.expr(e)?;
        let (v, d) = self.boolean(e)?;
        Ok(self.ckt.and(&v, &d)?)
    }

    /// Cut a result of checked `i64` arithmetic back to the `i64` range, undefined outside.
    fn checked(&self, v: Bv<E::Bdd>, def: E::Bdd) -> Result<Val<E::Bdd>, Exhausted> {
        let (min, max) = (i64::MIN as i128, i64::MAX as i128);
        if v.lo >= min && v.hi <= max {
            return Ok(Val {
                kind: Kind::Int(v),
                def,
            });
        }
        let ok = self.ckt.in_range(&v, min, max)?;
        let def = self.ckt.and(&def, &ok)?;
        Ok(Val {
            kind: Kind::Int(self.ckt.clamp(&v, min, max)),
            def,
        })
    }

    fn node(&mut self, e: ExprId) -> Result<Val<E::Bdd>> {
        let model = self.model;
        let Some(node) = model.exprs.get(e.0 as usize) else {
            return Err(self.bad(Span::default(), "reference to a missing expression"));
        };
        if let Expr::Var(v) = &node.expr {
            return self.var_val(*v, node.span);
        }
        let c = &self.ckt;
        let boolv = |kind: E::Bdd, def: E::Bdd| Val {
            kind: Kind::Bool(kind),
            def,
        };
        let intv = |kind: Bv<E::Bdd>, def: E::Bdd| Val {
            kind: Kind::Int(kind),
            def,
        };
        Ok(match &node.expr {
            Expr::Bool(b) => boolv(c.cst(*b), c.tt()),
            Expr::Int(i) => intv(c.constant(*i as i128), c.tt()),
            Expr::Var(_) => return Err(self.bad(node.span, "unreachable variable case")),
            Expr::Not(a) => {
                let (v, d) = self.boolean(*a)?;
                boolv(c.not(&v), d)
            }
            Expr::And(xs) | Expr::Or(xs) => {
                let is_and = matches!(node.expr, Expr::And(_));
                let mut acc = c.cst(is_and);
                let mut def = c.tt();
                for x in xs {
                    let (v, d) = self.boolean(*x)?;
                    acc = if is_and {
                        c.and(&acc, &v)?
                    } else {
                        c.or(&acc, &v)?
                    };
                    def = c.and(&def, &d)?;
                }
                boolv(acc, def)
            }
            Expr::Xor(a, b) | Expr::Implies(a, b) | Expr::Iff(a, b) => {
                let (va, da) = self.boolean(*a)?;
                let (vb, db) = self.boolean(*b)?;
                let (v, def) = match node.expr {
                    Expr::Xor(..) => (c.xor(&va, &vb)?, c.and(&da, &db)?),
                    // `Model::eval` short-circuits `a -> b`: `b` is only evaluated when `a`
                    // holds, so it only needs to be defined there
                    Expr::Implies(..) => (c.imp(&va, &vb)?, c.and(&da, &c.imp(&va, &db)?)?),
                    _ => (c.iff(&va, &vb)?, c.and(&da, &db)?),
                };
                boolv(v, def)
            }
            Expr::Cmp(op, a, b) => {
                use crate::model::Cmp;
                let (va, da) = self.int(*a)?;
                let (vb, db) = self.int(*b)?;
                let v = match op {
                    Cmp::Eq => c.eq(&va, &vb)?,
                    Cmp::Ne => c.not(&c.eq(&va, &vb)?),
                    Cmp::Lt => c.lt(&va, &vb)?,
                    Cmp::Ge => c.not(&c.lt(&va, &vb)?),
                    Cmp::Gt => c.lt(&vb, &va)?,
                    Cmp::Le => c.not(&c.lt(&vb, &va)?),
                };
                boolv(v, c.and(&da, &db)?)
            }
            Expr::Add(a, b) | Expr::Sub(a, b) | Expr::Mul(a, b) => {
                let (va, da) = self.int(*a)?;
                let (vb, db) = self.int(*b)?;
                let v = match node.expr {
                    Expr::Add(..) => c.add(&va, &vb)?,
                    Expr::Sub(..) => c.sub(&va, &vb)?,
                    _ => c.mul(&va, &vb)?,
                };
                self.checked(v, c.and(&da, &db)?)?
            }
            Expr::Min(a, b) | Expr::Max(a, b) => {
                let (va, da) = self.int(*a)?;
                let (vb, db) = self.int(*b)?;
                let v = if matches!(node.expr, Expr::Min(..)) {
                    c.min(&va, &vb)?
                } else {
                    c.max(&va, &vb)?
                };
                intv(v, c.and(&da, &db)?)
            }
            Expr::Neg(a) => {
                let (va, da) = self.int(*a)?;
                self.checked(c.neg(&va)?, da)?
            }
            Expr::Abs(a) => {
                let (va, da) = self.int(*a)?;
                self.checked(c.abs(&va)?, da)?
            }
            Expr::Div(a, d, r) => {
                if *d <= 0 {
                    return Err(src(model).error(
                        node.span,
                        format!("division by {d}: the divisor must be a positive constant"),
                        "non-positive divisor",
                    ));
                }
                let (va, da) = self.int(*a)?;
                let d = *d as i128;
                let q = match r {
                    Rounding::Floor => c.div_floor(&va, d)?,
                    Rounding::Nearest => {
                        let two_a = c.add(&va, &va)?;
                        let t = c.add(&two_a, &c.constant(d))?;
                        c.div_floor(&t, 2 * d)?
                    }
                };
                intv(q, da)
            }
            Expr::Ite(cond, a, b) => {
                let (vc, dc) = self.boolean(*cond)?;
                let ga = self.get(*a)?;
                let gb = self.get(*b)?;
                let def = c.and(&dc, &c.ite(&vc, &ga.def, &gb.def)?)?;
                if node.ty == Ty::Bool {
                    let (va, _) = self.boolean(*a)?;
                    let (vb, _) = self.boolean(*b)?;
                    boolv(c.ite(&vc, &va, &vb)?, def)
                } else {
                    let (va, _) = self.int(*a)?;
                    let (vb, _) = self.int(*b)?;
                    intv(c.mux(&vc, &va, &vb)?, def)
                }
            }
            Expr::In(a, set) => {
                let (va, da) = self.int(*a)?;
                let mut vals: Vec<i64> = set
                    .iter()
                    .copied()
                    .filter(|x| (*x as i128) >= va.lo && (*x as i128) <= va.hi)
                    .collect();
                vals.sort_unstable();
                vals.dedup();
                let mut acc = c.ff();
                for x in vals {
                    let eq = c.eq(&va, &c.constant(x as i128))?;
                    acc = c.or(&acc, &eq)?;
                }
                boolv(acc, da)
            }
            Expr::Table(t, i) => {
                let Some(table) = model.tables.get(t.0 as usize) else {
                    return Err(self.bad(node.span, "reference to an undeclared table"));
                };
                let (vi, di) = self.int(*i)?;
                let tlo = table.lo as i128;
                let thi = tlo + table.values.len() as i128 - 1;
                let (klo, khi) = (vi.lo.max(tlo), vi.hi.min(thi));
                if klo > khi {
                    // never inside the table
                    return Ok(intv(c.constant(0), c.ff()));
                }
                let mut entries: Vec<(E::Bdd, i128)> = Vec::new();
                let mut k = klo;
                while k <= khi {
                    let idx = usize::try_from(k - tlo).ok();
                    let value = idx.and_then(|j| table.values.get(j)).copied().unwrap_or(0);
                    let eq = c.eq(&vi, &c.constant(k))?;
                    entries.push((eq, value as i128));
                    k += 1;
                }
                let lo = entries.iter().map(|(_, v)| *v).min().unwrap_or(0);
                let hi = entries.iter().map(|(_, v)| *v).max().unwrap_or(0);
                let w = bv::width_for(lo, hi);
                let mut bits = Vec::with_capacity(w);
                for j in 0..w {
                    let mut acc = c.ff();
                    for (eq, v) in &entries {
                        if (v >> j) & 1 == 1 {
                            acc = c.or(&acc, eq)?;
                        }
                    }
                    bits.push(acc);
                }
                let inside = if vi.lo >= tlo && vi.hi <= thi {
                    c.tt()
                } else {
                    let eqs: Vec<E::Bdd> = entries.iter().map(|(e, _)| e.clone()).collect();
                    c.or_all(&eqs)?
                };
                intv(c.make(bits, lo, hi), c.and(&di, &inside)?)
            }
        })
    }
}

/// Bit-blast a model into a game on engine `E`.
///
/// Fails with an input error for variables with an empty range or needing more than 62 bits,
/// a transition of a non-state variable or a second transition of one variable, a division
/// by a non-positive constant, or a malformed expression arena; with
/// [`Error::Exhausted`] when the budget runs out.
pub fn encode_with<E: Engine>(
    model: &Model,
    opts: &EncodeOptions,
    budget: Budget,
) -> Result<Game<E>> {
    let lay = layout(model, opts)?;
    let total = lay.bits.len();
    let eng = E::new(u32::try_from(total).unwrap_or(u32::MAX), budget);
    if (eng.num_vars() as usize) < total {
        let span = model.vars.last().map(|v| v.span).unwrap_or_default();
        return Err(src(model).error(
            span,
            format!(
                "the model needs {total} BDD variables; the engine supports {}",
                eng.num_vars()
            ),
            "too many bits",
        ));
    }
    let signals = lay.signals(model);
    let mut enc = Encoder::new(model, &eng, &lay);

    // code validity per variable: code <= hi - lo
    let mut valid: Vec<E::Bdd> = Vec::with_capacity(model.vars.len());
    for vb in &lay.vars {
        let size = vb.hi as i128 - vb.lo as i128 + 1;
        let bits: Vec<E::Bdd> = vb.cur.iter().map(|v| eng.var(*v)).collect();
        let ok = if vb.boolean || size == 1i128 << vb.cur.len() {
            eng.constant(true)
        } else {
            eng.not(&enc.ckt.uge_const(&bits, size)?)
        };
        valid.push(ok);
    }
    let valid_of = |role: Role| -> Vec<E::Bdd> {
        model
            .vars
            .iter()
            .zip(&valid)
            .filter(|(v, _)| v.role == role)
            .map(|(_, b)| b.clone())
            .collect()
    };

    let mut init_parts = valid_of(Role::State);
    for cl in &model.initial {
        init_parts.push(enc.holds(cl.expr)?);
    }
    let init = enc.ckt.and_all(&init_parts)?;

    let mut assume_parts = valid_of(Role::Input);
    for cl in &model.assertions {
        assume_parts.push(enc.holds(cl.expr)?);
    }
    let assume = enc.ckt.and_all(&assume_parts)?;

    let mut safe: Vec<Guard<E>> = Vec::new();
    for cl in &model.invariants {
        safe.push(Guard {
            label: cl.label.clone(),
            span: Some(cl.span),
            bdd: enc.holds(cl.expr)?,
        });
    }

    // transitions: next-state functions and range obligations
    let mut funcs: Vec<Option<Vec<E::Bdd>>> = vec![None; model.vars.len()];
    for (x, e) in &model.transitions {
        let espan = model
            .exprs
            .get(e.0 as usize)
            .map(|n| n.span)
            .unwrap_or_default();
        let (Some(decl), Some(vb)) = (model.vars.get(x.0 as usize), lay.vars.get(x.0 as usize))
        else {
            return Err(src(model).error(espan, "transition of an undeclared variable", "here"));
        };
        if decl.role != Role::State {
            return Err(src(model).error(
                espan,
                format!(
                    "`{}` is not a state variable and cannot have a transition",
                    decl.name
                ),
                "transition of a non-state variable",
            ));
        }
        if funcs.get(x.0 as usize).is_some_and(|f| f.is_some()) {
            return Err(src(model).error(
                espan,
                format!("second transition for `{}`", decl.name),
                "duplicate transition",
            ));
        }
        enc.expr(*e)?;
        let text = print::show(model, *e);
        let c = &enc.ckt;
        let (bits, obligation) = if vb.boolean {
            let (v, d) = enc.boolean(*e)?;
            let ob = if c.is_t(&d) {
                None
            } else {
                Some((format!("range: {} := {text} is defined", decl.name), d))
            };
            (vec![v], ob)
        } else {
            let (v, d) = enc.int(*e)?;
            let (lo, hi) = (vb.lo as i128, vb.hi as i128);
            let code = c.sub(&v, &c.constant(lo))?;
            let bits = c.ext(&code, vb.cur.len());
            let proved = v.lo >= lo && v.hi <= hi && c.is_t(&d);
            let ob = if proved {
                None
            } else {
                let inr = c.in_range(&v, lo, hi)?;
                Some((
                    format!(
                        "range: {} := {text} stays in int[{}..{}]",
                        decl.name, vb.lo, vb.hi
                    ),
                    c.and(&d, &inr)?,
                ))
            };
            (bits, ob)
        };
        if let Some((label, bdd)) = obligation {
            safe.push(Guard {
                label,
                span: Some(espan),
                bdd,
            });
        }
        if let Some(slot) = funcs.get_mut(x.0 as usize) {
            *slot = Some(bits);
        }
    }

    // control codes must be valid
    for ((v, vb), ok) in model.vars.iter().zip(&lay.vars).zip(&valid) {
        if v.role == Role::Controllable && !enc.ckt.is_t(ok) {
            safe.push(Guard {
                label: format!(
                    "controllable {} has a valid code (int[{}..{}])",
                    v.name, vb.lo, vb.hi
                ),
                span: Some(v.span),
                bdd: ok.clone(),
            });
        }
    }

    let mut latches = Vec::new();
    let mut inputs = Vec::new();
    let mut controls = Vec::new();
    for ((v, vb), f) in model.vars.iter().zip(&lay.vars).zip(&funcs) {
        match v.role {
            Role::State => {
                for (k, (cur, next)) in vb.cur.iter().zip(&vb.next).enumerate() {
                    let func = match f.as_ref().and_then(|bits| bits.get(k)) {
                        Some(b) => b.clone(),
                        None => eng.var(*cur),
                    };
                    latches.push(Latch {
                        cur: *cur,
                        next: *next,
                        func,
                    });
                }
            }
            Role::Input => inputs.extend(vb.cur.iter().copied()),
            Role::Controllable => {
                let code = v
                    .preferred
                    .filter(|p| *p >= vb.lo && *p <= vb.hi)
                    .map(|p| p as i128 - vb.lo as i128);
                for (k, var) in vb.cur.iter().enumerate().rev() {
                    controls.push(Control {
                        var: *var,
                        prefer: code.is_some_and(|u| (u >> k) & 1 == 1),
                    });
                }
            }
        }
    }

    let mut objectives = Vec::new();
    for (goal, clauses) in [
        (Goal::Reachable, &model.reachable),
        (Goal::Attractive, &model.attractive),
        (Goal::Recurrent, &model.recurrent),
    ] {
        if clauses.is_empty() {
            continue;
        }
        let mut parts = Vec::new();
        for cl in clauses.iter() {
            parts.push(enc.holds(cl.expr)?);
        }
        let labels: Vec<&str> = clauses.iter().map(|c| c.label.as_str()).collect();
        let span = clauses
            .iter()
            .map(|c| c.span)
            .reduce(Span::join)
            .unwrap_or_default();
        objectives.push(Objective {
            goal,
            target: Guard {
                label: labels.join(" and "),
                span: Some(span),
                bdd: enc.ckt.and_all(&parts)?,
            },
        });
    }
    drop(enc);

    Ok(Game {
        engine: eng,
        name: model.name.clone(),
        bits: lay.bits,
        latches,
        inputs,
        controls,
        signals,
        init,
        assume,
        safe,
        objectives,
    })
}

/// An integer model expression bit-blasted over an existing game's variables (for the
/// `!minimize` cost of optimal control): two's-complement bits (least significant first),
/// the static interval, and where the expression is defined.
pub(crate) struct IntBits<B> {
    /// Two's-complement bits, least significant first.
    pub bits: Vec<B>,
    /// Smallest possible value.
    pub lo: i128,
    /// Largest possible value.
    pub hi: i128,
    /// Where the expression is defined.
    pub defined: B,
}

/// Encode the integer expression `expr` of `model` over the variables of `game`, which must
/// have been encoded from `model` (the variable layout is read back from its signals).
pub(crate) fn encode_int_expr<E: Engine>(
    model: &Model,
    game: &Game<E>,
    expr: ExprId,
) -> Result<IntBits<E::Bdd>> {
    let mut vars = Vec::with_capacity(model.vars.len());
    for (v, s) in model.vars.iter().zip(&game.signals) {
        if v.name != s.name {
            return Err(src(model).error(
                v.span,
                "the game was not encoded from this model",
                "here",
            ));
        }
        let next = s
            .bits
            .iter()
            .filter_map(|b| game.latches.iter().find(|l| l.cur == *b).map(|l| l.next))
            .collect();
        vars.push(VarBits {
            cur: s.bits.clone(),
            next,
            lo: s.offset,
            hi: s.max,
            boolean: v.domain == Domain::Bool,
        });
    }
    if vars.len() != model.vars.len() || game.signals.len() != model.vars.len() {
        return Err(src(model).error(
            Span::default(),
            "the game was not encoded from this model",
            "here",
        ));
    }
    let lay = Layout {
        bits: game.bits.clone(),
        vars,
    };
    let mut enc = Encoder::new(model, &game.engine, &lay);
    enc.expr(expr)?;
    let (v, d) = enc.int(expr)?;
    Ok(IntBits {
        bits: v.bits,
        lo: v.lo,
        hi: v.hi,
        defined: d,
    })
}
