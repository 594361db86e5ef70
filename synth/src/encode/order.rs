//! The static variable order: which model bit sits at which BDD level.

use crate::model::{Domain, Expr, ExprId, Model, VarId};

/// How model bits are laid out in the BDD variable order.
///
/// Every state bit occupies two adjacent levels (current, then next). See `docs/encoding.md`
/// for the measurements behind the default.
#[derive(Copy, Clone, Debug, Default, PartialEq, Eq, Hash)]
pub enum VarOrder {
    /// Variables in declaration order, each one's bits most significant first.
    Declaration,
    /// Variables that are combined arithmetically (in one comparison, sum, product,
    /// `min`/`max`, or a transition `x := e`) form a group; within a group, bits of the same
    /// significance sit together, most significant first. Groups are placed in the order of
    /// their first declared member.
    #[default]
    Interleaved,
    /// Like [`VarOrder::Interleaved`] but least significant bits first (for comparison).
    InterleavedLsbFirst,
}

/// Union-find over variables.
struct Groups {
    parent: Vec<usize>,
}

impl Groups {
    fn find(&mut self, mut x: usize) -> usize {
        while let Some(&p) = self.parent.get(x) {
            if p == x {
                break;
            }
            let gp = self.parent.get(p).copied().unwrap_or(p);
            if let Some(slot) = self.parent.get_mut(x) {
                *slot = gp;
            }
            x = p;
        }
        x
    }
    fn union(&mut self, a: usize, b: usize) {
        let (ra, rb) = (self.find(a), self.find(b));
        if ra != rb {
            let (lo, hi) = (ra.min(rb), ra.max(rb));
            if let Some(slot) = self.parent.get_mut(hi) {
                *slot = lo;
            }
        }
    }
}

/// Integer variables mentioned by each expression (memoized, iterative).
fn int_vars(model: &Model) -> Vec<Vec<u32>> {
    let n = model.exprs.len();
    let mut out: Vec<Option<Vec<u32>>> = vec![None; n];
    for start in 0..n {
        let mut stack = vec![(start, false)];
        while let Some((e, ready)) = stack.pop() {
            if out.get(e).is_none_or(|o| o.is_some()) {
                continue;
            }
            let kids = children(model, ExprId(e as u32));
            if !ready {
                stack.push((e, true));
                for k in &kids {
                    if out.get(*k).is_some_and(|o| o.is_none()) && *k != e {
                        stack.push((*k, false));
                    }
                }
                continue;
            }
            let mut vs: Vec<u32> = Vec::new();
            if let Some(Expr::Var(v)) = model.exprs.get(e).map(|n| &n.expr) {
                if let Some(var) = model.vars.get(v.0 as usize) {
                    if matches!(var.domain, Domain::Int { .. }) {
                        vs.push(v.0);
                    }
                }
            }
            for k in kids {
                if let Some(Some(kv)) = out.get(k) {
                    vs.extend(kv.iter().copied());
                }
            }
            vs.sort_unstable();
            vs.dedup();
            if let Some(slot) = out.get_mut(e) {
                *slot = Some(vs);
            }
        }
    }
    out.into_iter().map(|o| o.unwrap_or_default()).collect()
}

/// Operand ids of a node.
pub(crate) fn children(model: &Model, e: ExprId) -> Vec<usize> {
    let Some(node) = model.exprs.get(e.0 as usize) else {
        return Vec::new();
    };
    let ids: Vec<ExprId> = match &node.expr {
        Expr::Bool(_) | Expr::Int(_) | Expr::Var(_) => vec![],
        Expr::Not(a) | Expr::Neg(a) | Expr::Abs(a) | Expr::Div(a, _, _) | Expr::In(a, _) => {
            vec![*a]
        }
        Expr::Table(_, a) => vec![*a],
        Expr::And(xs) | Expr::Or(xs) => xs.clone(),
        Expr::Xor(a, b)
        | Expr::Implies(a, b)
        | Expr::Iff(a, b)
        | Expr::Cmp(_, a, b)
        | Expr::Add(a, b)
        | Expr::Sub(a, b)
        | Expr::Mul(a, b)
        | Expr::Min(a, b)
        | Expr::Max(a, b) => vec![*a, *b],
        Expr::Ite(c, a, b) => vec![*c, *a, *b],
    };
    ids.into_iter().map(|i| i.0 as usize).collect()
}

/// One slot of the order: a variable's bit (`k`, 0 = least significant).
pub(crate) type Slot = (VarId, u32);

/// The order of model bits, root-most first.
pub(crate) fn order(model: &Model, widths: &[u32], how: VarOrder) -> Vec<Slot> {
    let nv = model.vars.len();
    let decl = |out: &mut Vec<Slot>| {
        for (i, w) in widths.iter().enumerate() {
            for k in (0..*w).rev() {
                out.push((VarId(i as u32), k));
            }
        }
    };
    let mut out = Vec::new();
    if how == VarOrder::Declaration {
        decl(&mut out);
        return out;
    }
    let mut g = Groups {
        parent: (0..nv).collect(),
    };
    let iv = int_vars(model);
    let link = |g: &mut Groups, vs: &[u32]| {
        if let Some(first) = vs.first() {
            for v in vs.iter().skip(1) {
                g.union(*first as usize, *v as usize);
            }
        }
    };
    for (i, node) in model.exprs.iter().enumerate() {
        let arithmetic = matches!(
            node.expr,
            Expr::Cmp(..)
                | Expr::Add(..)
                | Expr::Sub(..)
                | Expr::Mul(..)
                | Expr::Min(..)
                | Expr::Max(..)
        );
        if arithmetic {
            if let Some(vs) = iv.get(i) {
                link(&mut g, vs);
            }
        }
    }
    for (x, e) in &model.transitions {
        if let Some(vs) = iv.get(e.0 as usize) {
            let mut vs = vs.clone();
            if matches!(
                model.vars.get(x.0 as usize).map(|v| v.domain),
                Some(Domain::Int { .. })
            ) {
                vs.push(x.0);
            }
            link(&mut g, &vs);
        }
    }
    // groups in order of first member
    let mut groups: Vec<(usize, Vec<usize>)> = Vec::new();
    for v in 0..nv {
        let r = g.find(v);
        match groups.iter_mut().find(|(root, _)| *root == r) {
            Some((_, members)) => members.push(v),
            None => groups.push((r, vec![v])),
        }
    }
    for (_, members) in groups {
        let top = members
            .iter()
            .map(|m| widths.get(*m).copied().unwrap_or(0))
            .max()
            .unwrap_or(0);
        let ks: Vec<u32> = if how == VarOrder::InterleavedLsbFirst {
            (0..top).collect()
        } else {
            (0..top).rev().collect()
        };
        for k in ks {
            for m in &members {
                if widths.get(*m).copied().unwrap_or(0) > k {
                    out.push((VarId(*m as u32), k));
                }
            }
        }
    }
    out
}
