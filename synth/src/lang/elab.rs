//! Name resolution, type checking, constant folding, loop expansion and lowering to the
//! model IR. The scaling rules for fixed-point values are described in `docs/language.md`.

use super::ast::*;
use super::rat::Rat;
use crate::error::{Error, Result, Source};
use crate::model::{
    Clause, Cmp, Cost, Domain, Expr as MExpr, ExprId, Model, Role, Rounding, Span, Table, TableId,
    Ty, VarId, Variable, View,
};
use std::collections::{BTreeMap, HashMap};

/// Deepest elaboration recursion (expression levels plus definition indirections).
const MAX_ELAB_DEPTH: u32 = 1024;
/// Most iterations of one `for`/quantifier range.
const MAX_RANGE: i64 = 100_000;
/// Most expression nodes in a model.
const MAX_NODES: usize = 4_000_000;
/// Widest set range lowered to an explicit value list.
const MAX_SET_RANGE: i64 = 256;

/// A constant value.
#[derive(Copy, Clone, Debug, PartialEq)]
enum Val {
    Bool(bool),
    Num(Rat),
    Enum(usize, i64),
}

/// The type of an expression: Boolean, number (with a scale) or enumeration.
#[derive(Copy, Clone, Debug, PartialEq)]
enum Kind {
    Bool,
    Num,
    Enum(usize),
}

/// An elaborated expression: a constant, or a node whose raw integer times `scale` is the
/// value (`scale` is 1 for Booleans and enumerations).
#[derive(Copy, Clone, Debug)]
enum Ev {
    Const(Val),
    Dyn { id: ExprId, kind: Kind, scale: Rat },
}

struct EnumTy {
    name: String,
    variants: Vec<String>,
}

struct Family {
    dims: usize,
    map: BTreeMap<Vec<i64>, usize>,
}

enum Global {
    Type(usize),
    Variant(usize, i64),
    Const(usize),
    Var(Family),
    Def(Family),
}

enum Memo<T> {
    Todo,
    Busy,
    Done(T),
}

#[derive(Copy, Clone)]
enum ConstDone {
    Val(Val),
    Table(usize),
}

enum ConstBody<'a> {
    Expr(&'a Expr),
    Table(&'a Option<(Vec<Expr>, Span)>, &'a TableLit),
}

struct ConstEntry<'a> {
    name: String,
    span: Span,
    body: ConstBody<'a>,
    memo: Memo<ConstDone>,
}

struct TableInfo {
    id: TableId,
    dims: Vec<i64>,
    scale: Rat,
    raw: Vec<i64>,
}

struct DefEntry<'a> {
    display: String,
    span: Span,
    expr: &'a Expr,
    env: Vec<(String, Val)>,
    memo: Memo<Ev>,
}

struct El<'a> {
    src: &'a Source,
    m: Model,
    enums: Vec<EnumTy>,
    globals: HashMap<String, Global>,
    consts: Vec<ConstEntry<'a>>,
    tables: Vec<TableInfo>,
    defs: Vec<DefEntry<'a>>,
    /// Kind and scale of each variable.
    vkind: Vec<(Kind, Rat)>,
    scope: Vec<(String, Val)>,
    depth: u32,
    assigned: HashMap<VarId, Span>,
}

/// Elaborate parsed sections into a model.
pub(crate) fn elaborate(src: &Source, name: &str, sections: &[Section]) -> Result<Model> {
    let mut el = El {
        src,
        m: Model {
            name: name.to_string(),
            source: crate::model::ModelSource {
                file: src.name.clone(),
                text: src.text.clone(),
            },
            ..Model::default()
        },
        enums: Vec::new(),
        globals: HashMap::new(),
        consts: Vec::new(),
        tables: Vec::new(),
        defs: Vec::new(),
        vkind: Vec::new(),
        scope: Vec::new(),
        depth: 0,
        assigned: HashMap::new(),
    };
    // Pass 1: enumerations and constants (constants are evaluated on demand).
    for sec in sections {
        for st in &sec.stmts {
            match st {
                Stmt::Typedef { name, variants } => el.typedef(name, variants)?,
                Stmt::Const { name, expr } => el.add_const(name, ConstBody::Expr(expr))?,
                Stmt::Table { name, dims, value } => {
                    el.add_const(name, ConstBody::Table(dims, value))?
                }
                _ => {}
            }
        }
    }
    for i in 0..el.consts.len() {
        el.resolve_const(i)?;
    }
    // Pass 2: variables, then definition names.
    for sec in sections {
        let role = match sec.kind {
            SectionKind::State => Role::State,
            SectionKind::Input => Role::Input,
            SectionKind::Controllable => Role::Controllable,
            _ => continue,
        };
        el.walk(&sec.stmts, &mut |el, st| el.declare(role, st))?;
    }
    for sec in sections {
        if sec.kind == SectionKind::Definition {
            el.walk(&sec.stmts, &mut |el, st| el.add_def(st))?;
        }
    }
    for i in 0..el.defs.len() {
        let ev = el.resolve_def(i)?;
        let span = el.defs[i].span;
        let id = el.materialize(ev, span)?;
        let name = el.defs[i].display.clone();
        el.m.definitions.push((name, id));
    }
    // Pass 3: transitions, objectives and the cost, in source order.
    for sec in sections {
        let kind = sec.kind;
        match kind {
            SectionKind::Transition => el.walk(&sec.stmts, &mut |el, st| el.assign(st))?,
            SectionKind::Initial
            | SectionKind::Assertion
            | SectionKind::Invariant
            | SectionKind::Reachable
            | SectionKind::Attractive
            | SectionKind::Recurrent => el.walk(&sec.stmts, &mut |el, st| el.formula(kind, st))?,
            SectionKind::Minimize => {
                for st in &sec.stmts {
                    el.minimize(st)?;
                }
            }
            _ => {}
        }
    }
    Ok(el.m)
}

fn kind_name(k: Kind, enums: &[EnumTy]) -> String {
    match k {
        Kind::Bool => "a Boolean".into(),
        Kind::Num => "a number".into(),
        Kind::Enum(t) => match enums.get(t) {
            Some(e) => format!("a `{}` value", e.name),
            None => "an enumeration value".into(),
        },
    }
}

fn val_kind(v: Val) -> Kind {
    match v {
        Val::Bool(_) => Kind::Bool,
        Val::Num(_) => Kind::Num,
        Val::Enum(t, _) => Kind::Enum(t),
    }
}

fn ev_kind(e: Ev) -> Kind {
    match e {
        Ev::Const(v) => val_kind(v),
        Ev::Dyn { kind, .. } => kind,
    }
}

fn binders_suffix(scope: &[(String, Val)], enums: &[EnumTy]) -> String {
    if scope.is_empty() {
        return String::new();
    }
    let parts: Vec<String> = scope
        .iter()
        .map(|(n, v)| format!("{n}={}", show_val(*v, enums)))
        .collect();
    format!(" [{}]", parts.join(", "))
}

fn show_val(v: Val, enums: &[EnumTy]) -> String {
    match v {
        Val::Bool(b) => b.to_string(),
        Val::Num(r) => r.to_string(),
        Val::Enum(t, i) => enums
            .get(t)
            .and_then(|e| e.variants.get(i as usize))
            .cloned()
            .unwrap_or_else(|| i.to_string()),
    }
}

impl<'a> El<'a> {
    fn err(&self, span: Span, msg: impl Into<String>, label: impl Into<String>) -> Error {
        self.src.error(span, msg, label)
    }

    fn overflow(&self, span: Span) -> Error {
        self.err(
            span,
            "integer overflow in constant arithmetic",
            "the exact value does not fit in 64 bits",
        )
    }

    fn loc(&self, span: Span) -> String {
        let (l, c) = self.src.line_col(span.start);
        format!("{}:{l}:{c}", self.src.name)
    }

    fn push(&mut self, e: MExpr, ty: Ty, span: Span) -> Result<ExprId> {
        if self.m.exprs.len() >= MAX_NODES {
            return Err(self.err(
                span,
                format!("model too large (more than {MAX_NODES} expression nodes)"),
                "while elaborating this",
            ));
        }
        Ok(self.m.push(e, ty, span))
    }

    fn int_node(&mut self, v: i64, span: Span) -> Result<ExprId> {
        self.push(MExpr::Int(v), Ty::Int, span)
    }

    // ----- declarations -----------------------------------------------------------------

    fn define(&mut self, id: &Ident, g: Global) -> Result<()> {
        if self.globals.contains_key(&id.name) {
            return Err(self.err(
                id.span,
                format!("`{}` is declared twice", id.name),
                "second declaration",
            ));
        }
        self.globals.insert(id.name.clone(), g);
        Ok(())
    }

    fn typedef(&mut self, name: &Ident, variants: &[Ident]) -> Result<()> {
        let t = self.enums.len();
        self.define(name, Global::Type(t))?;
        let mut names = Vec::new();
        for (i, v) in variants.iter().enumerate() {
            self.define(v, Global::Variant(t, i as i64))?;
            names.push(v.name.clone());
        }
        self.enums.push(EnumTy {
            name: name.name.clone(),
            variants: names,
        });
        Ok(())
    }

    fn add_const(&mut self, name: &Ident, body: ConstBody<'a>) -> Result<()> {
        let c = self.consts.len();
        self.define(name, Global::Const(c))?;
        self.consts.push(ConstEntry {
            name: name.name.clone(),
            span: name.span,
            body,
            memo: Memo::Todo,
        });
        Ok(())
    }

    fn resolve_const(&mut self, c: usize) -> Result<ConstDone> {
        let Some(entry) = self.consts.get(c) else {
            return Err(self.err(Span::default(), "internal: bad constant", ""));
        };
        match entry.memo {
            Memo::Done(d) => return Ok(d),
            Memo::Busy => {
                return Err(self.err(
                    entry.span,
                    format!("constant `{}` depends on itself", entry.name),
                    "cyclic definition",
                ))
            }
            Memo::Todo => {}
        }
        let span = entry.span;
        let name = entry.name.clone();
        let body = match &entry.body {
            ConstBody::Expr(e) => ConstBody::Expr(e),
            ConstBody::Table(d, l) => ConstBody::Table(d, l),
        };
        self.consts[c].memo = Memo::Busy;
        self.enter(span)?;
        let saved = std::mem::take(&mut self.scope);
        let r = match body {
            ConstBody::Expr(e) => self.const_val(e).map(ConstDone::Val),
            ConstBody::Table(dims, lit) => self.table(&name, span, dims, lit).map(ConstDone::Table),
        };
        self.scope = saved;
        self.depth -= 1;
        let d = r?;
        self.consts[c].memo = Memo::Done(d);
        Ok(d)
    }

    fn table(
        &mut self,
        name: &str,
        span: Span,
        dims: &Option<(Vec<Expr>, Span)>,
        lit: &TableLit,
    ) -> Result<usize> {
        let mut shape: Vec<i64> = Vec::new();
        let mut leaves: Vec<(Rat, Span)> = Vec::new();
        self.table_leaves(lit, 0, &mut shape, &mut leaves)?;
        if leaves.is_empty() {
            return Err(self.err(span, format!("table `{name}` is empty"), "no entries"));
        }
        if let Some((ds, dspan)) = dims {
            let mut want = Vec::new();
            for d in ds {
                want.push(self.const_int(d, "a table dimension")?);
            }
            if want != shape {
                let show = |v: &[i64]| v.iter().map(|d| format!("[{d}]")).collect::<String>();
                return Err(self.err(
                    *dspan,
                    format!(
                        "table `{name}` is declared as int{} but its literal has shape int{}",
                        show(&want),
                        show(&shape)
                    ),
                    "declared shape",
                ));
            }
        }
        let mut scale = leaves[0].0.natural_scale();
        for (v, s) in &leaves {
            scale = scale
                .gcd(v.natural_scale())
                .ok_or_else(|| self.overflow(*s))?;
        }
        let mut raw = Vec::new();
        for (v, s) in &leaves {
            let r = v.div(scale).ok_or_else(|| self.overflow(*s))?;
            raw.push(r.n);
        }
        let id = TableId(self.m.tables.len() as u32);
        self.m.tables.push(Table {
            name: name.to_string(),
            lo: 0,
            values: raw.clone(),
        });
        self.tables.push(TableInfo {
            id,
            dims: shape,
            scale,
            raw,
        });
        Ok(self.tables.len() - 1)
    }

    fn table_leaves(
        &mut self,
        lit: &TableLit,
        level: usize,
        shape: &mut Vec<i64>,
        leaves: &mut Vec<(Rat, Span)>,
    ) -> Result<()> {
        match lit {
            TableLit::Leaf(e) => {
                if level != shape.len() || level == 0 {
                    return Err(self.err(
                        e.span,
                        "table rows have different shapes",
                        "expected a nested list here",
                    ));
                }
                match self.const_val(e)? {
                    Val::Num(r) => leaves.push((r, e.span)),
                    v => {
                        return Err(self.err(
                            e.span,
                            "table entries must be numbers",
                            format!("this is {}", kind_name(val_kind(v), &self.enums)),
                        ))
                    }
                }
            }
            TableLit::List(items, span) => {
                let n = items.len() as i64;
                if level == shape.len() {
                    if !leaves.is_empty() {
                        return Err(self.err(
                            *span,
                            "table rows have different shapes",
                            "expected a number here",
                        ));
                    }
                    shape.push(n);
                } else if shape.get(level) != Some(&n) {
                    return Err(self.err(
                        *span,
                        format!(
                            "table rows have different lengths: this one has {n} entries, the first has {}",
                            shape.get(level).copied().unwrap_or(0)
                        ),
                        "row of a different length",
                    ));
                }
                if n == 0 {
                    return Err(self.err(*span, "empty table row", "no entries"));
                }
                for it in items {
                    self.table_leaves(it, level + 1, shape, leaves)?;
                }
            }
        }
        Ok(())
    }

    /// Run `f` on every statement, expanding `for` blocks.
    fn walk(
        &mut self,
        stmts: &'a [Stmt],
        f: &mut dyn FnMut(&mut Self, &'a Stmt) -> Result<()>,
    ) -> Result<()> {
        for st in stmts {
            if let Stmt::For { binders, body } = st {
                self.expand(binders, &mut |el| el.walk(body, f))?;
            } else {
                f(self, st)?;
            }
        }
        Ok(())
    }

    /// Run `f` once per binding of `binders` (nested, the last varying fastest).
    fn expand(
        &mut self,
        binders: &[Binder],
        f: &mut dyn FnMut(&mut Self) -> Result<()>,
    ) -> Result<()> {
        let Some((b, rest)) = binders.split_first() else {
            return f(self);
        };
        let (lo, hi) = self.range(b)?;
        for i in lo..hi {
            self.scope.push((b.var.name.clone(), Val::Num(Rat::int(i))));
            let r = self.expand(rest, f);
            self.scope.pop();
            r?;
        }
        Ok(())
    }

    /// Bounds of `i in lo..hi` (hi exclusive), checked.
    fn range(&mut self, b: &Binder) -> Result<(i64, i64)> {
        if self.globals.contains_key(&b.var.name)
            || self.scope.iter().any(|(n, _)| *n == b.var.name)
        {
            return Err(self.err(
                b.var.span,
                format!("loop variable `{}` shadows another name", b.var.name),
                "already declared",
            ));
        }
        let lo = self.const_int(&b.lo, "a range bound")?;
        let hi = self.const_int(&b.hi, "a range bound")?;
        let span = b.lo.span.join(b.hi.span);
        if hi < lo {
            return Err(self
                .err(
                    span,
                    format!("bad range `{lo}..{hi}`: the upper bound is below the lower bound"),
                    "empty range",
                )
                .with_help("loop ranges `lo..hi` include `lo` and exclude `hi`"));
        }
        if hi.checked_sub(lo).is_none_or(|n| n > MAX_RANGE) {
            return Err(self.err(
                span,
                format!("range `{lo}..{hi}` is too long (at most {MAX_RANGE} iterations)"),
                "too many iterations",
            ));
        }
        Ok((lo, hi))
    }

    fn index_key(&mut self, name: &str, indices: &[Expr]) -> Result<Vec<i64>> {
        let mut key = Vec::new();
        for ix in indices {
            key.push(self.const_int(ix, &format!("an index of `{name}`"))?);
        }
        Ok(key)
    }

    fn display(name: &str, key: &[i64]) -> String {
        let mut s = name.to_string();
        for k in key {
            s.push_str(&format!("[{k}]"));
        }
        s
    }

    /// Register `key` of family `name` (creating it); returns false if `name` exists with
    /// another meaning.
    fn family_insert(&mut self, lhs: &Lhs, key: Vec<i64>, item: usize, var: bool) -> Result<()> {
        let name = &lhs.name.name;
        let dup = |el: &Self| {
            el.err(
                lhs.span,
                format!("`{}` is declared twice", Self::display(name, &key)),
                "second declaration",
            )
        };
        match self.globals.get_mut(name) {
            None => {
                let mut map = BTreeMap::new();
                let dims = key.len();
                map.insert(key, item);
                let fam = Family { dims, map };
                self.globals.insert(
                    name.clone(),
                    if var {
                        Global::Var(fam)
                    } else {
                        Global::Def(fam)
                    },
                );
                Ok(())
            }
            Some(Global::Var(fam)) if var && fam.dims == key.len() && !key.is_empty() => {
                if fam.map.contains_key(&key) {
                    return Err(dup(self));
                }
                fam.map.insert(key, item);
                Ok(())
            }
            Some(Global::Def(fam)) if !var && fam.dims == key.len() && !key.is_empty() => {
                if fam.map.contains_key(&key) {
                    return Err(dup(self));
                }
                fam.map.insert(key, item);
                Ok(())
            }
            Some(_) => Err(dup(self)),
        }
    }

    fn declare(&mut self, role: Role, st: &'a Stmt) -> Result<()> {
        let Stmt::Decl {
            names,
            ty,
            ty_span,
            preferred,
            binders,
        } = st
        else {
            return Ok(());
        };
        self.expand(binders, &mut |el| {
            let (domain, view, kind, scale) = el.ty(ty, *ty_span)?;
            let pref = match preferred {
                None => None,
                Some(p) => {
                    if role != Role::Controllable {
                        return Err(el.err(
                            p.span,
                            "only controllable variables can have a preferred value",
                            "not a controllable",
                        ));
                    }
                    Some(el.preferred(p, domain, kind, scale)?)
                }
            };
            for lhs in names {
                let key = el.index_key(&lhs.name.name, &lhs.indices)?;
                let name = Self::display(&lhs.name.name, &key);
                let v = el.m.vars.len();
                el.family_insert(lhs, key, v, true)?;
                el.m.vars.push(Variable {
                    name,
                    role,
                    domain,
                    view: view.clone(),
                    span: lhs.span,
                    preferred: pref,
                });
                el.vkind.push((kind, scale));
            }
            Ok(())
        })
    }

    fn preferred(&mut self, p: &Expr, domain: Domain, kind: Kind, scale: Rat) -> Result<i64> {
        let v = self.const_val(p)?;
        let raw = match (kind, v) {
            (Kind::Bool, Val::Bool(b)) => b as i64,
            (Kind::Enum(t), Val::Enum(u, i)) if t == u => i,
            (Kind::Num, Val::Num(r)) => {
                let q = r.div(scale).ok_or_else(|| self.overflow(p.span))?;
                if !q.is_int() {
                    return Err(self.err(
                        p.span,
                        format!("preferred value {r} is not a multiple of the step {scale}"),
                        "not representable",
                    ));
                }
                q.n
            }
            _ => {
                return Err(self.err(
                    p.span,
                    format!(
                        "type mismatch: the variable holds {} but the preferred value is {}",
                        kind_name(kind, &self.enums),
                        kind_name(val_kind(v), &self.enums)
                    ),
                    "wrong type",
                ))
            }
        };
        if let Domain::Int { lo, hi } = domain {
            if raw < lo || raw > hi {
                return Err(self.err(
                    p.span,
                    "preferred value is outside the variable's range",
                    "out of range",
                ));
            }
        }
        Ok(raw)
    }

    fn ty(&mut self, ty: &TypeAst, span: Span) -> Result<(Domain, View, Kind, Rat)> {
        match ty {
            TypeAst::Bool => Ok((Domain::Bool, View::Bool, Kind::Bool, Rat::ONE)),
            TypeAst::Int(lo, hi) => {
                let l = self.const_int(lo, "a type bound")?;
                let h = self.const_int(hi, "a type bound")?;
                if l > h {
                    return Err(self
                        .err(
                            span,
                            format!("empty type `int[{l}..{h}]`: the lower bound exceeds the upper bound"),
                            "bad range",
                        )
                        .with_help("type ranges `int[lo..hi]` include both bounds"));
                }
                Ok((Domain::Int { lo: l, hi: h }, View::Int, Kind::Num, Rat::ONE))
            }
            TypeAst::Real(lo, hi, step) => {
                let l = self.const_num(lo, "a type bound")?;
                let h = self.const_num(hi, "a type bound")?;
                let r = self.const_num(step, "a step")?;
                if r.n <= 0 {
                    return Err(self.err(step.span, "the step must be positive", "bad step"));
                }
                if l.cmp_rat(h) == std::cmp::Ordering::Greater {
                    return Err(self.err(
                        span,
                        format!("empty type `real[{l}..{h}]`: the lower bound exceeds the upper bound"),
                        "bad range",
                    ));
                }
                let rl = l.div(r).ok_or_else(|| self.overflow(span))?.ceil();
                let rh = h.div(r).ok_or_else(|| self.overflow(span))?.floor();
                if rl > rh {
                    return Err(self.err(
                        span,
                        format!("no multiple of the step {r} lies in {l}..{h}"),
                        "empty type",
                    ));
                }
                Ok((
                    Domain::Int { lo: rl, hi: rh },
                    View::Fixed { num: r.n, den: r.d },
                    Kind::Num,
                    r,
                ))
            }
            TypeAst::Named(id) => match self.globals.get(&id.name) {
                Some(Global::Type(t)) => {
                    let t = *t;
                    let e = &self.enums[t];
                    Ok((
                        Domain::Int {
                            lo: 0,
                            hi: e.variants.len() as i64 - 1,
                        },
                        View::Enum {
                            type_name: e.name.clone(),
                            variants: e.variants.clone(),
                        },
                        Kind::Enum(t),
                        Rat::ONE,
                    ))
                }
                Some(_) => Err(self.err(
                    id.span,
                    format!("`{}` is not a type", id.name),
                    "expected a type",
                )),
                None => Err(self
                    .err(
                        id.span,
                        format!("unknown type `{}`", id.name),
                        "not declared in `!typedef`",
                    )
                    .with_help("types are `bool`, `int[lo..hi]`, `real[lo..hi] step r` or a `!typedef` enumeration")),
            },
        }
    }

    fn add_def(&mut self, st: &'a Stmt) -> Result<()> {
        let Stmt::Def { lhs, expr, binders } = st else {
            return Ok(());
        };
        self.expand(binders, &mut |el| {
            let key = el.index_key(&lhs.name.name, &lhs.indices)?;
            let display = Self::display(&lhs.name.name, &key);
            let d = el.defs.len();
            el.family_insert(lhs, key, d, false)?;
            el.defs.push(DefEntry {
                display,
                span: expr.span,
                expr,
                env: el.scope.clone(),
                memo: Memo::Todo,
            });
            Ok(())
        })
    }

    fn resolve_def(&mut self, d: usize) -> Result<Ev> {
        let Some(entry) = self.defs.get(d) else {
            return Err(self.err(Span::default(), "internal: bad definition", ""));
        };
        match entry.memo {
            Memo::Done(ev) => return Ok(ev),
            Memo::Busy => {
                return Err(self.err(
                    entry.span,
                    format!("definition `{}` depends on itself", entry.display),
                    "cyclic definition",
                ))
            }
            Memo::Todo => {}
        }
        let expr = entry.expr;
        let env = entry.env.clone();
        let span = entry.span;
        self.defs[d].memo = Memo::Busy;
        self.enter(span)?;
        let saved = std::mem::replace(&mut self.scope, env);
        let r = self.expr(expr);
        self.scope = saved;
        self.depth -= 1;
        let ev = r?;
        self.defs[d].memo = Memo::Done(ev);
        Ok(ev)
    }

    // ----- statements -------------------------------------------------------------------

    fn lhs_var(&mut self, lhs: &Lhs) -> Result<VarId> {
        let key = self.index_key(&lhs.name.name, &lhs.indices)?;
        let found = match self.globals.get(&lhs.name.name) {
            Some(Global::Var(fam)) => fam.map.get(&key).copied(),
            Some(_) => {
                return Err(self.err(
                    lhs.span,
                    format!("`{}` is not a variable", lhs.name.name),
                    "cannot be assigned",
                ))
            }
            None => {
                return Err(self.err(
                    lhs.name.span,
                    format!("undeclared name `{}`", lhs.name.name),
                    "not declared",
                ))
            }
        };
        match found {
            Some(v) => Ok(VarId(v as u32)),
            None => Err(self.err(
                lhs.span,
                format!("`{}` does not exist", Self::display(&lhs.name.name, &key)),
                "no such variable",
            )),
        }
    }

    fn assign(&mut self, st: &'a Stmt) -> Result<()> {
        let Stmt::Assign { lhs, expr, binders } = st else {
            return Ok(());
        };
        self.expand(binders, &mut |el| {
            let v = el.lhs_var(lhs)?;
            let var = el.m.var(v).clone();
            if var.role != Role::State {
                let what = match var.role {
                    Role::Input => "an uncontrollable input",
                    _ => "a controllable",
                };
                return Err(el
                    .err(
                        lhs.span,
                        format!(
                            "only state variables can be assigned; `{}` is {what}",
                            var.name
                        ),
                        "not a state variable",
                    )
                    .with_help("declare it in `!state` to give it a transition"));
            }
            if let Some(first) = el.assigned.get(&v) {
                let at = el.loc(*first);
                return Err(el
                    .err(
                        lhs.span,
                        format!("`{}` has more than one transition", var.name),
                        "second transition",
                    )
                    .with_help(format!("the first one is at {at}")));
            }
            el.assigned.insert(v, lhs.span);
            let ev = el.expr(expr)?;
            let id = el.coerce(ev, v, expr.span)?;
            el.m.transitions.push((v, id));
            Ok(())
        })
    }

    /// Convert an expression to the raw representation of variable `v` (rescaling numbers
    /// with rounding to nearest).
    fn coerce(&mut self, ev: Ev, v: VarId, span: Span) -> Result<ExprId> {
        let (kind, step) = self.vkind[v.0 as usize];
        let ek = ev_kind(ev);
        if ek != kind {
            return Err(self.err(
                span,
                format!(
                    "type mismatch: `{}` holds {} but the expression is {}",
                    self.m.var(v).name,
                    kind_name(kind, &self.enums),
                    kind_name(ek, &self.enums)
                ),
                "wrong type",
            ));
        }
        match (ev, kind) {
            (Ev::Const(Val::Num(r)), _) => {
                let raw = r
                    .div(step)
                    .and_then(|q| q.round_nearest())
                    .ok_or_else(|| self.overflow(span))?;
                self.int_node(raw, span)
            }
            (Ev::Dyn { id, scale, .. }, Kind::Num) => {
                let f = scale.div(step).ok_or_else(|| self.overflow(span))?;
                let mut id = id;
                if f.n != 1 {
                    let k = self.int_node(f.n, span)?;
                    id = self.push(MExpr::Mul(id, k), Ty::Int, span)?;
                }
                if f.d != 1 {
                    id = self.push(MExpr::Div(id, f.d, Rounding::Nearest), Ty::Int, span)?;
                }
                Ok(id)
            }
            _ => self.materialize(ev, span),
        }
    }

    fn formula(&mut self, kind: SectionKind, st: &'a Stmt) -> Result<()> {
        let Stmt::Formula {
            expr,
            label,
            binders,
        } = st
        else {
            return Ok(());
        };
        self.expand(binders, &mut |el| {
            let ev = el.expr(expr)?;
            if ev_kind(ev) != Kind::Bool {
                return Err(el.err(
                    expr.span,
                    format!(
                        "a `!{}` formula must be Boolean, but this is {}",
                        kind.name(),
                        kind_name(ev_kind(ev), &el.enums)
                    ),
                    "not a Boolean",
                ));
            }
            let id = el.materialize(ev, expr.span)?;
            let allowed: &[Role] = match kind {
                SectionKind::Assertion => &[Role::State, Role::Input],
                SectionKind::Invariant => &[Role::State, Role::Input, Role::Controllable],
                _ => &[Role::State],
            };
            el.check_roles(id, allowed, kind, expr.span)?;
            let clause = Clause {
                expr: id,
                label: format!("{label}{}", binders_suffix(&el.scope, &el.enums)),
                span: expr.span,
            };
            let list = match kind {
                SectionKind::Initial => &mut el.m.initial,
                SectionKind::Assertion => &mut el.m.assertions,
                SectionKind::Reachable => &mut el.m.reachable,
                SectionKind::Attractive => &mut el.m.attractive,
                SectionKind::Recurrent => &mut el.m.recurrent,
                _ => &mut el.m.invariants,
            };
            list.push(clause);
            Ok(())
        })
    }

    fn check_roles(
        &self,
        root: ExprId,
        allowed: &[Role],
        kind: SectionKind,
        span: Span,
    ) -> Result<()> {
        let mut seen = vec![false; self.m.exprs.len()];
        let mut stack = vec![root];
        while let Some(e) = stack.pop() {
            let Some(s) = seen.get_mut(e.0 as usize) else {
                continue;
            };
            if *s {
                continue;
            }
            *s = true;
            let node = self.m.node(e);
            let mut kids: Vec<ExprId> = Vec::new();
            match &node.expr {
                MExpr::Var(v) => {
                    let var = self.m.var(*v);
                    if !allowed.contains(&var.role) {
                        let what = match var.role {
                            Role::Input => "an uncontrollable input",
                            Role::Controllable => "a controllable",
                            Role::State => "a state variable",
                        };
                        let only = if allowed.len() == 1 {
                            "state variables only"
                        } else {
                            "state variables and uncontrollable inputs only"
                        };
                        let inside = node.span.start >= span.start
                            && node.span.start + node.span.len <= span.start + span.len;
                        let at = if inside { node.span } else { span };
                        let label = if inside {
                            format!("`{}` is {what}", var.name)
                        } else {
                            format!("uses `{}` ({what}) through a definition", var.name)
                        };
                        return Err(self.err(
                            at,
                            format!(
                                "`!{}` formulas may mention {only}, but `{}` is {what}",
                                kind.name(),
                                var.name
                            ),
                            label,
                        ));
                    }
                }
                MExpr::Bool(_) | MExpr::Int(_) => {}
                MExpr::Not(a) | MExpr::Neg(a) | MExpr::Abs(a) | MExpr::Div(a, _, _) => {
                    kids.push(*a)
                }
                MExpr::In(a, _) | MExpr::Table(_, a) => kids.push(*a),
                MExpr::And(xs) | MExpr::Or(xs) => kids.extend(xs.iter().copied()),
                MExpr::Xor(a, b)
                | MExpr::Implies(a, b)
                | MExpr::Iff(a, b)
                | MExpr::Cmp(_, a, b)
                | MExpr::Add(a, b)
                | MExpr::Sub(a, b)
                | MExpr::Mul(a, b)
                | MExpr::Min(a, b)
                | MExpr::Max(a, b) => {
                    kids.push(*a);
                    kids.push(*b);
                }
                MExpr::Ite(c, a, b) => kids.extend([*c, *a, *b]),
            }
            // Visit children left to right so the first offending use is reported.
            stack.extend(kids.into_iter().rev());
        }
        Ok(())
    }

    fn minimize(&mut self, st: &'a Stmt) -> Result<()> {
        let Stmt::Minimize { expr, horizon } = st else {
            return Ok(());
        };
        if let Some(c) = &self.m.minimize {
            let at = self.loc(c.span);
            return Err(self
                .err(expr.span, "more than one `!minimize` cost", "second cost")
                .with_help(format!("the first one is at {at}; add them into one sum")));
        }
        let ev = self.expr(expr)?;
        if ev_kind(ev) != Kind::Num {
            return Err(self.err(
                expr.span,
                format!(
                    "a cost must be a number, but this is {}",
                    kind_name(ev_kind(ev), &self.enums)
                ),
                "not a number",
            ));
        }
        let id = match ev {
            Ev::Const(Val::Num(r)) => self.int_node(r.n, expr.span)?,
            _ => self.materialize(ev, expr.span)?,
        };
        let horizon = match horizon {
            None => None,
            Some(h) => {
                let v = self.const_int(h, "a horizon")?;
                match u32::try_from(v) {
                    Ok(v) => Some(v),
                    Err(_) => {
                        return Err(self.err(
                            h.span,
                            format!("horizon {v} is out of range (0 to {})", u32::MAX),
                            "bad horizon",
                        ))
                    }
                }
            }
        };
        self.m.minimize = Some(Cost {
            expr: id,
            horizon,
            span: expr.span,
        });
        Ok(())
    }

    // ----- expressions ------------------------------------------------------------------

    fn enter(&mut self, span: Span) -> Result<()> {
        self.depth += 1;
        if self.depth > MAX_ELAB_DEPTH {
            self.depth -= 1;
            return Err(self
                .err(
                    span,
                    format!("expression nested too deeply (more than {MAX_ELAB_DEPTH} levels, counting definitions)"),
                    "nesting limit reached here",
                )
                .with_help("split the expression or its chain of definitions"));
        }
        Ok(())
    }

    fn const_val(&mut self, e: &Expr) -> Result<Val> {
        match self.expr(e)? {
            Ev::Const(v) => Ok(v),
            Ev::Dyn { .. } => {
                Err(self.err(e.span, "not a constant expression", "depends on a variable"))
            }
        }
    }

    fn const_num(&mut self, e: &Expr, what: &str) -> Result<Rat> {
        match self.const_val(e)? {
            Val::Num(r) => Ok(r),
            v => Err(self.err(
                e.span,
                format!(
                    "{what} must be a number, but this is {}",
                    kind_name(val_kind(v), &self.enums)
                ),
                "not a number",
            )),
        }
    }

    fn const_int(&mut self, e: &Expr, what: &str) -> Result<i64> {
        let what_cap = what.to_string();
        match self.expr(e)? {
            Ev::Const(Val::Num(r)) if r.is_int() => Ok(r.n),
            Ev::Const(Val::Num(r)) => Err(self.err(
                e.span,
                format!("{what_cap} must be an integer, but this is {r}"),
                "not an integer",
            )),
            Ev::Const(v) => Err(self.err(
                e.span,
                format!(
                    "{what_cap} must be an integer, but this is {}",
                    kind_name(val_kind(v), &self.enums)
                ),
                "not an integer",
            )),
            Ev::Dyn { .. } => Err(self
                .err(
                    e.span,
                    format!("{what_cap} must be a constant expression"),
                    "depends on a variable",
                )
                .with_help("only constants and loop variables may appear here")),
        }
    }

    /// Push a node for an elaborated expression (constants become literal nodes; numbers at
    /// their natural scale).
    fn materialize(&mut self, ev: Ev, span: Span) -> Result<ExprId> {
        match ev {
            Ev::Dyn { id, .. } => Ok(id),
            Ev::Const(Val::Bool(b)) => self.push(MExpr::Bool(b), Ty::Bool, span),
            Ev::Const(Val::Enum(_, i)) => self.int_node(i, span),
            Ev::Const(Val::Num(r)) => self.int_node(r.n, span),
        }
    }

    fn scale_of(ev: Ev) -> Rat {
        match ev {
            Ev::Const(Val::Num(r)) => r.natural_scale(),
            Ev::Dyn { scale, .. } => scale,
            Ev::Const(_) => Rat::ONE,
        }
    }

    /// The raw integer of a numeric expression at scale `g` (which divides its scale).
    fn raw_at(&mut self, ev: Ev, g: Rat, span: Span) -> Result<ExprId> {
        match ev {
            Ev::Const(Val::Num(r)) => {
                let q = r.div(g).ok_or_else(|| self.overflow(span))?;
                if !q.is_int() {
                    return Err(self.err(span, "internal: bad scale", ""));
                }
                self.int_node(q.n, span)
            }
            Ev::Dyn { id, scale, .. } => {
                let f = scale.div(g).ok_or_else(|| self.overflow(span))?;
                if !f.is_int() {
                    return Err(self.err(span, "internal: bad scale", ""));
                }
                if f.n == 1 {
                    Ok(id)
                } else {
                    let k = self.int_node(f.n, span)?;
                    self.push(MExpr::Mul(id, k), Ty::Int, span)
                }
            }
            Ev::Const(_) => Err(self.err(span, "internal: not a number", "")),
        }
    }

    fn need(&self, ev: Ev, k: Kind, e: &Expr, ctx: &str) -> Result<()> {
        let got = ev_kind(ev);
        if got == k || (k == Kind::Num && got == Kind::Num) {
            return Ok(());
        }
        Err(self.err(
            e.span,
            format!(
                "type mismatch: {ctx} needs {}, but this is {}",
                kind_name(k, &self.enums),
                kind_name(got, &self.enums)
            ),
            format!("this is {}", kind_name(got, &self.enums)),
        ))
    }

    fn num(&self, ev: Ev, e: &Expr, ctx: &str) -> Result<()> {
        self.need(ev, Kind::Num, e, ctx)
    }

    fn boolean(&self, ev: Ev, e: &Expr, ctx: &str) -> Result<()> {
        self.need(ev, Kind::Bool, e, ctx)
    }

    fn expr(&mut self, e: &Expr) -> Result<Ev> {
        self.enter(e.span)?;
        let r = self.expr_inner(e);
        self.depth -= 1;
        r
    }

    fn dyn_num(id: ExprId, scale: Rat) -> Ev {
        Ev::Dyn {
            id,
            kind: Kind::Num,
            scale,
        }
    }

    fn dyn_bool(id: ExprId) -> Ev {
        Ev::Dyn {
            id,
            kind: Kind::Bool,
            scale: Rat::ONE,
        }
    }

    fn expr_inner(&mut self, e: &Expr) -> Result<Ev> {
        let span = e.span;
        match &e.kind {
            ExprKind::Bool(b) => Ok(Ev::Const(Val::Bool(*b))),
            ExprKind::Num(r) => Ok(Ev::Const(Val::Num(*r))),
            ExprKind::Name(id, idx) => self.name(id, idx, span),
            ExprKind::Neg(a) => {
                let x = self.expr(a)?;
                self.num(x, a, "`-`")?;
                match x {
                    Ev::Const(Val::Num(r)) => Ok(Ev::Const(Val::Num(
                        r.neg().ok_or_else(|| self.overflow(span))?,
                    ))),
                    Ev::Dyn { id, scale, .. } => {
                        let n = self.push(MExpr::Neg(id), Ty::Int, span)?;
                        Ok(Self::dyn_num(n, scale))
                    }
                    Ev::Const(_) => Err(self.err(span, "internal: neg", "")),
                }
            }
            ExprKind::Not(a) => {
                let x = self.expr(a)?;
                self.boolean(x, a, "`not`")?;
                match x {
                    Ev::Const(Val::Bool(b)) => Ok(Ev::Const(Val::Bool(!b))),
                    Ev::Dyn { id, .. } => {
                        Ok(Self::dyn_bool(self.push(MExpr::Not(id), Ty::Bool, span)?))
                    }
                    Ev::Const(_) => Err(self.err(span, "internal: not", "")),
                }
            }
            ExprKind::And(xs) => self.junction(true, xs, span),
            ExprKind::Or(xs) => self.junction(false, xs, span),
            ExprKind::Bin(op, a, b) => self.binary(*op, a, b, span),
            ExprKind::Ite(c, a, b) => {
                let cv = self.expr(c)?;
                self.boolean(cv, c, "the condition of `if`")?;
                match cv {
                    Ev::Const(Val::Bool(true)) => self.expr(a),
                    Ev::Const(_) => self.expr(b),
                    Ev::Dyn { id: cid, .. } => {
                        let x = self.expr(a)?;
                        let y = self.expr(b)?;
                        let (kx, ky) = (ev_kind(x), ev_kind(y));
                        if kx != ky {
                            return Err(self.err(
                                b.span,
                                format!(
                                    "type mismatch: the `then` branch is {} but the `else` branch is {}",
                                    kind_name(kx, &self.enums),
                                    kind_name(ky, &self.enums)
                                ),
                                "wrong type",
                            ));
                        }
                        match kx {
                            Kind::Num => {
                                let g = Self::scale_of(x)
                                    .gcd(Self::scale_of(y))
                                    .ok_or_else(|| self.overflow(span))?;
                                let xi = self.raw_at(x, g, a.span)?;
                                let yi = self.raw_at(y, g, b.span)?;
                                let n = self.push(MExpr::Ite(cid, xi, yi), Ty::Int, span)?;
                                Ok(Self::dyn_num(n, g))
                            }
                            k => {
                                let xi = self.materialize(x, a.span)?;
                                let yi = self.materialize(y, b.span)?;
                                let ty = if k == Kind::Bool { Ty::Bool } else { Ty::Int };
                                let n = self.push(MExpr::Ite(cid, xi, yi), ty, span)?;
                                Ok(Ev::Dyn {
                                    id: n,
                                    kind: k,
                                    scale: Rat::ONE,
                                })
                            }
                        }
                    }
                }
            }
            ExprKind::In(a, items) => self.in_set(a, items, span),
            ExprKind::Call(f, args) => self.call(f, args, span),
            ExprKind::Quant(q, b, body) => self.quant(*q, b, body, span),
        }
    }

    fn name(&mut self, id: &Ident, idx: &[Expr], span: Span) -> Result<Ev> {
        if idx.is_empty() {
            if let Some((_, v)) = self.scope.iter().rev().find(|(n, _)| *n == id.name) {
                return Ok(Ev::Const(*v));
            }
        }
        let no_index = |el: &Self, what: &str| {
            el.err(
                span,
                format!("`{}` is {what} and cannot be indexed", id.name),
                "unexpected index",
            )
        };
        enum R {
            Variant(usize, i64),
            Const(usize),
            Var(Option<usize>, usize),
            Def(Option<usize>, usize),
            Type,
        }
        let key = match self.globals.get(&id.name) {
            Some(Global::Var(f)) | Some(Global::Def(f)) => Some(f.dims),
            _ => None,
        };
        let key = match key {
            Some(dims) => {
                if dims != idx.len() {
                    let want = if dims == 0 {
                        "no index".to_string()
                    } else {
                        format!("{dims} index(es)")
                    };
                    return Err(self.err(
                        span,
                        format!("`{}` takes {want}, but {} given", id.name, idx.len()),
                        "wrong number of indices",
                    ));
                }
                let mut key = Vec::new();
                for ix in idx {
                    match self.expr(ix)? {
                        Ev::Const(Val::Num(r)) if r.is_int() => key.push(r.n),
                        Ev::Const(_) => {
                            return Err(self.err(
                                ix.span,
                                format!("index of `{}` must be an integer", id.name),
                                "not an integer",
                            ))
                        }
                        Ev::Dyn { .. } => {
                            return Err(self
                                .err(
                                    ix.span,
                                    format!(
                                        "index of `{}` must be a constant expression (after loop expansion)",
                                        id.name
                                    ),
                                    "depends on a variable",
                                )
                                .with_help(
                                    "only `!constant` tables can be indexed by variables; for a variable family, compare explicitly, e.g. `exists k in 0..N : i = k and pos[k] = 0`",
                                ))
                        }
                    }
                }
                Some(key)
            }
            None => None,
        };
        let r = match self.globals.get(&id.name) {
            None => {
                return Err(self.err(
                    id.span,
                    format!("undeclared name `{}`", id.name),
                    "not declared",
                ))
            }
            Some(Global::Type(_)) => R::Type,
            Some(Global::Variant(t, i)) => R::Variant(*t, *i),
            Some(Global::Const(c)) => R::Const(*c),
            Some(Global::Var(f)) => R::Var(
                key.as_ref().and_then(|k| f.map.get(k).copied()),
                f.map.len(),
            ),
            Some(Global::Def(f)) => R::Def(
                key.as_ref().and_then(|k| f.map.get(k).copied()),
                f.map.len(),
            ),
        };
        let missing = |el: &Self, n: usize| {
            let key = key.clone().unwrap_or_default();
            el.err(
                span,
                format!(
                    "`{}` does not exist (the family `{}` has {n} members)",
                    Self::display(&id.name, &key),
                    id.name
                ),
                "index out of range",
            )
        };
        match r {
            R::Type => Err(self.err(
                span,
                format!("`{}` is a type, not a value", id.name),
                "a type",
            )),
            R::Variant(t, i) => {
                if !idx.is_empty() {
                    return Err(no_index(self, "an enumeration value"));
                }
                Ok(Ev::Const(Val::Enum(t, i)))
            }
            R::Const(c) => match self.resolve_const(c)? {
                ConstDone::Val(v) => {
                    if !idx.is_empty() {
                        return Err(no_index(self, "a constant"));
                    }
                    Ok(Ev::Const(v))
                }
                ConstDone::Table(t) => self.lookup(t, id, idx, span),
            },
            R::Var(None, n) | R::Def(None, n) => Err(missing(self, n)),
            R::Var(Some(v), _) => {
                let (kind, scale) = self.vkind[v];
                let ty = if kind == Kind::Bool {
                    Ty::Bool
                } else {
                    Ty::Int
                };
                let n = self.push(MExpr::Var(VarId(v as u32)), ty, span)?;
                Ok(Ev::Dyn { id: n, kind, scale })
            }
            R::Def(Some(d), _) => self.resolve_def(d),
        }
    }

    fn lookup(&mut self, t: usize, id: &Ident, idx: &[Expr], span: Span) -> Result<Ev> {
        let dims = self.tables[t].dims.clone();
        if idx.len() != dims.len() {
            return Err(self.err(
                span,
                format!(
                    "table `{}` has {} dimension(s) but {} index(es) given",
                    id.name,
                    dims.len(),
                    idx.len()
                ),
                "wrong number of indices",
            ));
        }
        let mut evs = Vec::new();
        for ix in idx {
            let v = self.expr(ix)?;
            self.num(v, ix, "a table index")?;
            if let Ev::Dyn { scale, .. } = v {
                if !scale.is_int() {
                    return Err(self.err(
                        ix.span,
                        format!("a table index must be an integer, but this expression has resolution {scale}"),
                        "not an integer",
                    ));
                }
            }
            if let Ev::Const(Val::Num(r)) = v {
                if !r.is_int() {
                    return Err(self.err(
                        ix.span,
                        format!("a table index must be an integer, but this is {r}"),
                        "not an integer",
                    ));
                }
            }
            evs.push(v);
        }
        // Constant indices are checked now.
        for ((v, ix), d) in evs.iter().zip(idx).zip(&dims) {
            if let Ev::Const(Val::Num(r)) = v {
                if r.n < 0 || r.n >= *d {
                    return Err(self.err(
                        ix.span,
                        format!(
                            "index {} is out of range for table `{}` (0 to {})",
                            r.n,
                            id.name,
                            d - 1
                        ),
                        "out of range",
                    ));
                }
            }
        }
        let (tid, scale) = (self.tables[t].id, self.tables[t].scale);
        if evs.iter().all(|v| matches!(v, Ev::Const(_))) {
            let mut flat: i64 = 0;
            for (v, d) in evs.iter().zip(&dims) {
                if let Ev::Const(Val::Num(r)) = v {
                    flat = flat * d + r.n;
                }
            }
            let raw = self.tables[t].raw.get(flat as usize).copied().unwrap_or(0);
            let val = Rat::int(raw)
                .mul(scale)
                .ok_or_else(|| self.overflow(span))?;
            return Ok(Ev::Const(Val::Num(val)));
        }
        let mut flat: Option<ExprId> = None;
        let mut guards = Vec::new();
        for (k, ((v, ix), d)) in evs.iter().zip(idx).zip(&dims).enumerate() {
            let raw = self.raw_at(*v, Rat::ONE, ix.span)?;
            if k > 0 && matches!(v, Ev::Dyn { .. }) {
                let g = self.push(MExpr::In(raw, (0..*d).collect()), Ty::Bool, ix.span)?;
                guards.push(g);
            }
            flat = Some(match flat {
                None => raw,
                Some(f) => {
                    let dn = self.int_node(*d, ix.span)?;
                    let m = self.push(MExpr::Mul(f, dn), Ty::Int, span)?;
                    self.push(MExpr::Add(m, raw), Ty::Int, span)?
                }
            });
        }
        let Some(flat) = flat else {
            return Err(self.err(span, "internal: empty index", ""));
        };
        let mut node = self.push(MExpr::Table(tid, flat), Ty::Int, span)?;
        if !guards.is_empty() {
            let cond = if guards.len() == 1 {
                guards[0]
            } else {
                self.push(MExpr::And(guards), Ty::Bool, span)?
            };
            let bad = self.int_node(-1, span)?;
            let undef = self.push(MExpr::Table(tid, bad), Ty::Int, span)?;
            node = self.push(MExpr::Ite(cond, node, undef), Ty::Int, span)?;
        }
        Ok(Self::dyn_num(node, scale))
    }

    fn junction(&mut self, and: bool, xs: &[Expr], span: Span) -> Result<Ev> {
        let ctx = if and { "`and`" } else { "`or`" };
        let mut ids = Vec::new();
        for x in xs {
            let v = self.expr(x)?;
            self.boolean(v, x, ctx)?;
            self.junction_add(and, v, &mut ids);
            if ids.is_empty() && matches!(v, Ev::Const(Val::Bool(b)) if b != and) {
                return Ok(Ev::Const(Val::Bool(!and)));
            }
        }
        self.junction_finish(and, ids, span)
    }

    /// Add one operand; an absorbing constant clears the list and is recorded by the caller.
    fn junction_add(&mut self, and: bool, v: Ev, ids: &mut Vec<ExprId>) {
        match v {
            Ev::Const(Val::Bool(b)) if b == and => {}
            Ev::Const(_) => ids.clear(),
            Ev::Dyn { id, .. } => ids.push(id),
        }
    }

    fn junction_finish(&mut self, and: bool, ids: Vec<ExprId>, span: Span) -> Result<Ev> {
        match ids.len() {
            0 => Ok(Ev::Const(Val::Bool(and))),
            1 => Ok(Self::dyn_bool(ids[0])),
            _ => {
                let e = if and { MExpr::And(ids) } else { MExpr::Or(ids) };
                Ok(Self::dyn_bool(self.push(e, Ty::Bool, span)?))
            }
        }
    }

    fn binary(&mut self, op: BinOp, a: &Expr, b: &Expr, span: Span) -> Result<Ev> {
        use BinOp::*;
        let x = self.expr(a)?;
        match op {
            Implies => {
                self.boolean(x, a, "`->`")?;
                if let Ev::Const(Val::Bool(false)) = x {
                    return Ok(Ev::Const(Val::Bool(true)));
                }
                let y = self.expr(b)?;
                self.boolean(y, b, "`->`")?;
                match (x, y) {
                    (Ev::Const(_), _) => Ok(y),
                    (_, Ev::Const(Val::Bool(true))) => Ok(y),
                    (Ev::Dyn { id, .. }, Ev::Const(_)) => {
                        Ok(Self::dyn_bool(self.push(MExpr::Not(id), Ty::Bool, span)?))
                    }
                    (Ev::Dyn { id: p, .. }, Ev::Dyn { id: q, .. }) => Ok(Self::dyn_bool(
                        self.push(MExpr::Implies(p, q), Ty::Bool, span)?,
                    )),
                }
            }
            Iff | Xor => {
                let ctx = if op == Iff { "`<->`" } else { "`xor`" };
                self.boolean(x, a, ctx)?;
                let y = self.expr(b)?;
                self.boolean(y, b, ctx)?;
                self.iff(op == Xor, x, y, span)
            }
            Eq | Ne => {
                let y = self.expr(b)?;
                let (kx, ky) = (ev_kind(x), ev_kind(y));
                if kx != ky {
                    return Err(self.err(
                        span,
                        format!(
                            "type mismatch: cannot compare {} with {}",
                            kind_name(kx, &self.enums),
                            kind_name(ky, &self.enums)
                        ),
                        "incompatible operands",
                    ));
                }
                if kx == Kind::Bool {
                    return self.iff(op == Ne, x, y, span);
                }
                let c = if op == Eq { Cmp::Eq } else { Cmp::Ne };
                self.compare(c, x, y, a, b, span)
            }
            Lt | Le | Gt | Ge => {
                let y = self.expr(b)?;
                let ctx = "an ordering comparison";
                self.num(x, a, ctx)?;
                self.num(y, b, ctx)?;
                let c = match op {
                    Lt => Cmp::Lt,
                    Le => Cmp::Le,
                    Gt => Cmp::Gt,
                    _ => Cmp::Ge,
                };
                self.compare(c, x, y, a, b, span)
            }
            Add | Sub => {
                let ctx = if op == Add { "`+`" } else { "`-`" };
                self.num(x, a, ctx)?;
                let y = self.expr(b)?;
                self.num(y, b, ctx)?;
                if let (Ev::Const(Val::Num(p)), Ev::Const(Val::Num(q))) = (x, y) {
                    let r = if op == Add { p.add(q) } else { p.sub(q) };
                    return Ok(Ev::Const(Val::Num(r.ok_or_else(|| self.overflow(span))?)));
                }
                let g = Self::scale_of(x)
                    .gcd(Self::scale_of(y))
                    .ok_or_else(|| self.overflow(span))?;
                let xi = self.raw_at(x, g, a.span)?;
                let yi = self.raw_at(y, g, b.span)?;
                let e = if op == Add {
                    MExpr::Add(xi, yi)
                } else {
                    MExpr::Sub(xi, yi)
                };
                Ok(Self::dyn_num(self.push(e, Ty::Int, span)?, g))
            }
            Mul => {
                self.num(x, a, "`*`")?;
                let y = self.expr(b)?;
                self.num(y, b, "`*`")?;
                match (x, y) {
                    (Ev::Const(Val::Num(p)), Ev::Const(Val::Num(q))) => Ok(Ev::Const(Val::Num(
                        p.mul(q).ok_or_else(|| self.overflow(span))?,
                    ))),
                    (Ev::Const(Val::Num(c)), Ev::Dyn { id, scale, .. })
                    | (Ev::Dyn { id, scale, .. }, Ev::Const(Val::Num(c))) => {
                        self.scale_by(id, scale, c, span)
                    }
                    (
                        Ev::Dyn {
                            id: p, scale: s, ..
                        },
                        Ev::Dyn {
                            id: q, scale: t, ..
                        },
                    ) => {
                        let g = s.mul(t).ok_or_else(|| self.overflow(span))?;
                        Ok(Self::dyn_num(
                            self.push(MExpr::Mul(p, q), Ty::Int, span)?,
                            g,
                        ))
                    }
                    _ => Err(self.err(span, "internal: mul", "")),
                }
            }
            Div => {
                self.num(x, a, "`/`")?;
                let y = self.expr(b)?;
                self.num(y, b, "`/`")?;
                let c = match y {
                    Ev::Const(Val::Num(c)) => c,
                    _ => {
                        return Err(self
                            .err(
                                b.span,
                                "division by a non-constant",
                                "depends on a variable",
                            )
                            .with_help("`/` divides only by constants"))
                    }
                };
                if c.n == 0 {
                    return Err(self.err(b.span, "division by zero", "this is zero"));
                }
                let inv = Rat::ONE.div(c).ok_or_else(|| self.overflow(span))?;
                match x {
                    Ev::Const(Val::Num(p)) => Ok(Ev::Const(Val::Num(
                        p.mul(inv).ok_or_else(|| self.overflow(span))?,
                    ))),
                    Ev::Dyn { id, scale, .. } => self.scale_by(id, scale, inv, span),
                    _ => Err(self.err(span, "internal: div", "")),
                }
            }
        }
    }

    /// A raw node at `scale` multiplied by the constant `c`: exact, by changing the scale.
    fn scale_by(&mut self, id: ExprId, scale: Rat, c: Rat, span: Span) -> Result<Ev> {
        if c.n == 0 {
            let z = self.int_node(0, span)?;
            let n = self.push(MExpr::Mul(id, z), Ty::Int, span)?;
            return Ok(Self::dyn_num(n, scale));
        }
        let s = scale
            .mul(c.abs().ok_or_else(|| self.overflow(span))?)
            .ok_or_else(|| self.overflow(span))?;
        let id = if c.n < 0 {
            self.push(MExpr::Neg(id), Ty::Int, span)?
        } else {
            id
        };
        Ok(Self::dyn_num(id, s))
    }

    fn iff(&mut self, negate: bool, x: Ev, y: Ev, span: Span) -> Result<Ev> {
        match (x, y) {
            (Ev::Const(Val::Bool(p)), Ev::Const(Val::Bool(q))) => {
                Ok(Ev::Const(Val::Bool((p == q) != negate)))
            }
            _ => {
                let xi = self.materialize(x, span)?;
                let yi = self.materialize(y, span)?;
                let e = if negate {
                    MExpr::Xor(xi, yi)
                } else {
                    MExpr::Iff(xi, yi)
                };
                Ok(Self::dyn_bool(self.push(e, Ty::Bool, span)?))
            }
        }
    }

    fn compare(&mut self, c: Cmp, x: Ev, y: Ev, a: &Expr, b: &Expr, span: Span) -> Result<Ev> {
        match (x, y) {
            (Ev::Const(Val::Num(p)), Ev::Const(Val::Num(q))) => {
                let o = p.cmp_rat(q);
                Ok(Ev::Const(Val::Bool(c.holds(o as i64, 0))))
            }
            (Ev::Const(Val::Enum(_, p)), Ev::Const(Val::Enum(_, q))) => {
                Ok(Ev::Const(Val::Bool(c.holds(p, q))))
            }
            _ => {
                let (xi, yi) = if ev_kind(x) == Kind::Num {
                    let g = Self::scale_of(x)
                        .gcd(Self::scale_of(y))
                        .ok_or_else(|| self.overflow(span))?;
                    (self.raw_at(x, g, a.span)?, self.raw_at(y, g, b.span)?)
                } else {
                    (self.materialize(x, a.span)?, self.materialize(y, b.span)?)
                };
                Ok(Self::dyn_bool(self.push(
                    MExpr::Cmp(c, xi, yi),
                    Ty::Bool,
                    span,
                )?))
            }
        }
    }

    fn in_set(&mut self, a: &Expr, items: &[SetItem], span: Span) -> Result<Ev> {
        let x = self.expr(a)?;
        let kx = ev_kind(x);
        if kx == Kind::Bool {
            return Err(self.err(
                a.span,
                "`in` needs a number or an enumeration value, but this is a Boolean",
                "a Boolean",
            ));
        }
        // Constant elements: (lo, hi) inclusive, as values.
        let mut elems: Vec<(Rat, Rat, Span)> = Vec::new();
        for it in items {
            let (lo_e, hi_e) = match it {
                SetItem::One(e) => (e, e),
                SetItem::Range(l, h) => (l, h),
            };
            let mut vals = [Rat::ZERO; 2];
            for (k, e) in [lo_e, hi_e].into_iter().enumerate() {
                let v = self.const_val(e)?;
                let r = match (kx, v) {
                    (Kind::Num, Val::Num(r)) => r,
                    (Kind::Enum(t), Val::Enum(u, i)) if t == u => {
                        if matches!(it, SetItem::Range(..)) {
                            return Err(self.err(
                                e.span,
                                "ranges of enumeration values are not supported in sets",
                                "list the variants",
                            ));
                        }
                        Rat::int(i)
                    }
                    _ => {
                        return Err(self.err(
                            e.span,
                            format!(
                                "type mismatch: the set element is {} but the tested value is {}",
                                kind_name(val_kind(v), &self.enums),
                                kind_name(kx, &self.enums)
                            ),
                            "wrong type",
                        ))
                    }
                };
                vals[k] = r;
            }
            let sp = lo_e.span.join(hi_e.span);
            if vals[0].cmp_rat(vals[1]) == std::cmp::Ordering::Greater {
                return Err(self
                    .err(
                        sp,
                        format!("empty range `{}..{}` in a set", vals[0], vals[1]),
                        "bad range",
                    )
                    .with_help("set ranges `lo..hi` include both bounds"));
            }
            elems.push((vals[0], vals[1], sp));
        }
        if let Ev::Const(v) = x {
            let r = match v {
                Val::Num(r) => r,
                Val::Enum(_, i) => Rat::int(i),
                Val::Bool(_) => Rat::ZERO,
            };
            let hit = elems.iter().any(|(l, h, _)| {
                l.cmp_rat(r) != std::cmp::Ordering::Greater
                    && r.cmp_rat(*h) != std::cmp::Ordering::Greater
            });
            return Ok(Ev::Const(Val::Bool(hit)));
        }
        let mut g = Self::scale_of(x);
        for (l, h, s) in &elems {
            g = g
                .gcd(l.natural_scale())
                .and_then(|g| g.gcd(h.natural_scale()))
                .ok_or_else(|| self.overflow(*s))?;
        }
        let xi = match kx {
            Kind::Num => self.raw_at(x, g, a.span)?,
            _ => self.materialize(x, a.span)?,
        };
        let mut singles = Vec::new();
        let mut wide = Vec::new();
        for (l, h, s) in &elems {
            let lo = l.div(g).ok_or_else(|| self.overflow(*s))?.n;
            let hi = h.div(g).ok_or_else(|| self.overflow(*s))?.n;
            if hi.checked_sub(lo).is_some_and(|w| w < MAX_SET_RANGE) {
                singles.extend(lo..=hi);
            } else {
                wide.push((lo, hi, *s));
            }
        }
        singles.sort_unstable();
        singles.dedup();
        let mut ids = Vec::new();
        if !singles.is_empty() || wide.is_empty() {
            ids.push(self.push(MExpr::In(xi, singles), Ty::Bool, span)?);
        }
        for (lo, hi, s) in wide {
            let l = self.int_node(lo, s)?;
            let h = self.int_node(hi, s)?;
            let c1 = self.push(MExpr::Cmp(Cmp::Ge, xi, l), Ty::Bool, s)?;
            let c2 = self.push(MExpr::Cmp(Cmp::Le, xi, h), Ty::Bool, s)?;
            ids.push(self.push(MExpr::And(vec![c1, c2]), Ty::Bool, s)?);
        }
        self.junction_finish(false, ids, span)
    }

    fn call(&mut self, f: &Ident, args: &[Expr], span: Span) -> Result<Ev> {
        let arity = match f.name.as_str() {
            "min" | "max" => 2,
            "abs" => 1,
            _ => {
                return Err(self
                    .err(
                        f.span,
                        format!("unknown function `{}`", f.name),
                        "not a function",
                    )
                    .with_help("the functions are `min(a, b)`, `max(a, b)` and `abs(a)`"))
            }
        };
        if args.len() != arity {
            return Err(self.err(
                span,
                format!(
                    "`{}` takes {arity} argument(s), but {} given",
                    f.name,
                    args.len()
                ),
                "wrong number of arguments",
            ));
        }
        let ctx = format!("`{}`", f.name);
        let mut evs = Vec::new();
        for a in args {
            let v = self.expr(a)?;
            self.num(v, a, &ctx)?;
            evs.push(v);
        }
        if f.name == "abs" {
            return match evs[0] {
                Ev::Const(Val::Num(r)) => Ok(Ev::Const(Val::Num(
                    r.abs().ok_or_else(|| self.overflow(span))?,
                ))),
                Ev::Dyn { id, scale, .. } => Ok(Self::dyn_num(
                    self.push(MExpr::Abs(id), Ty::Int, span)?,
                    scale,
                )),
                Ev::Const(_) => Err(self.err(span, "internal: abs", "")),
            };
        }
        let is_min = f.name == "min";
        let (x, y) = (evs[0], evs[1]);
        if let (Ev::Const(Val::Num(p)), Ev::Const(Val::Num(q))) = (x, y) {
            let less = p.cmp_rat(q) == std::cmp::Ordering::Less;
            let r = if less == is_min { p } else { q };
            return Ok(Ev::Const(Val::Num(r)));
        }
        let g = Self::scale_of(x)
            .gcd(Self::scale_of(y))
            .ok_or_else(|| self.overflow(span))?;
        let xi = self.raw_at(x, g, args[0].span)?;
        let yi = self.raw_at(y, g, args[1].span)?;
        let e = if is_min {
            MExpr::Min(xi, yi)
        } else {
            MExpr::Max(xi, yi)
        };
        Ok(Self::dyn_num(self.push(e, Ty::Int, span)?, g))
    }

    fn quant(&mut self, q: Quant, b: &Binder, body: &Expr, span: Span) -> Result<Ev> {
        let (lo, hi) = self.range(b)?;
        let mut evs = Vec::new();
        for i in lo..hi {
            self.scope.push((b.var.name.clone(), Val::Num(Rat::int(i))));
            let r = self.expr(body);
            self.scope.pop();
            let v = r?;
            match q {
                Quant::Sum => self.num(v, body, "`sum`")?,
                _ => self.boolean(
                    v,
                    body,
                    if q == Quant::Forall {
                        "`forall`"
                    } else {
                        "`exists`"
                    },
                )?,
            }
            evs.push(v);
        }
        match q {
            Quant::Forall | Quant::Exists => {
                let and = q == Quant::Forall;
                let mut ids = Vec::new();
                for v in evs {
                    self.junction_add(and, v, &mut ids);
                    if ids.is_empty() && matches!(v, Ev::Const(Val::Bool(c)) if c != and) {
                        return Ok(Ev::Const(Val::Bool(!and)));
                    }
                }
                self.junction_finish(and, ids, span)
            }
            Quant::Sum => {
                let mut k = Rat::ZERO;
                let mut dyns = Vec::new();
                for v in evs {
                    match v {
                        Ev::Const(Val::Num(r)) => {
                            k = k.add(r).ok_or_else(|| self.overflow(span))?;
                        }
                        d => dyns.push(d),
                    }
                }
                if dyns.is_empty() {
                    return Ok(Ev::Const(Val::Num(k)));
                }
                let mut g = if k.n == 0 {
                    Self::scale_of(dyns[0])
                } else {
                    k.natural_scale()
                };
                for d in &dyns {
                    g = g
                        .gcd(Self::scale_of(*d))
                        .ok_or_else(|| self.overflow(span))?;
                }
                let mut ids = Vec::new();
                for d in dyns {
                    ids.push(self.raw_at(d, g, body.span)?);
                }
                if k.n != 0 {
                    ids.push(self.raw_at(Ev::Const(Val::Num(k)), g, span)?);
                }
                // Balanced tree of additions.
                while ids.len() > 1 {
                    let mut next = Vec::new();
                    for pair in ids.chunks(2) {
                        match pair {
                            [p, q] => next.push(self.push(MExpr::Add(*p, *q), Ty::Int, span)?),
                            [p] => next.push(*p),
                            _ => {}
                        }
                    }
                    ids = next;
                }
                Ok(Self::dyn_num(ids[0], g))
            }
        }
    }
}
