//! A compact printer of expressions, for obligation labels.

use crate::model::{Cmp, Expr, ExprId, Model, Rounding};

/// Longest label text before it is shortened with `...`.
const MAX_LEN: usize = 120;

/// The expression as text (fully parenthesised where needed, shortened when long).
pub(crate) fn show(model: &Model, e: ExprId) -> String {
    let mut s = String::new();
    go(model, e, &mut s, 0);
    if s.chars().count() > MAX_LEN {
        let cut: String = s.chars().take(MAX_LEN).collect();
        format!("{cut}...")
    } else {
        s
    }
}

fn go(model: &Model, e: ExprId, out: &mut String, depth: usize) {
    if depth > 40 || out.len() > 4 * MAX_LEN {
        out.push_str("...");
        return;
    }
    let Some(node) = model.exprs.get(e.0 as usize) else {
        out.push('?');
        return;
    };
    let d = depth + 1;
    let bin = |out: &mut String, a: ExprId, op: &str, b: ExprId| {
        out.push('(');
        go(model, a, out, d);
        out.push_str(op);
        go(model, b, out, d);
        out.push(')');
    };
    let call = |out: &mut String, f: &str, args: &[ExprId]| {
        out.push_str(f);
        out.push('(');
        for (i, a) in args.iter().enumerate() {
            if i > 0 {
                out.push_str(", ");
            }
            go(model, *a, out, d);
        }
        out.push(')');
    };
    match &node.expr {
        Expr::Bool(b) => out.push_str(if *b { "true" } else { "false" }),
        Expr::Int(i) => out.push_str(&i.to_string()),
        Expr::Var(v) => match model.vars.get(v.0 as usize) {
            Some(var) => out.push_str(&var.name),
            None => out.push('?'),
        },
        Expr::Not(a) => {
            out.push_str("not ");
            go(model, *a, out, d);
        }
        Expr::And(xs) | Expr::Or(xs) => {
            let op = if matches!(node.expr, Expr::And(_)) {
                " and "
            } else {
                " or "
            };
            out.push('(');
            for (i, x) in xs.iter().enumerate() {
                if i > 0 {
                    out.push_str(op);
                }
                go(model, *x, out, d);
            }
            out.push(')');
        }
        Expr::Xor(a, b) => bin(out, *a, " xor ", *b),
        Expr::Implies(a, b) => bin(out, *a, " -> ", *b),
        Expr::Iff(a, b) => bin(out, *a, " <-> ", *b),
        Expr::Cmp(op, a, b) => {
            let s = match op {
                Cmp::Eq => " = ",
                Cmp::Ne => " != ",
                Cmp::Lt => " < ",
                Cmp::Le => " <= ",
                Cmp::Gt => " > ",
                Cmp::Ge => " >= ",
            };
            bin(out, *a, s, *b)
        }
        Expr::Add(a, b) => bin(out, *a, " + ", *b),
        Expr::Sub(a, b) => bin(out, *a, " - ", *b),
        Expr::Mul(a, b) => bin(out, *a, " * ", *b),
        Expr::Neg(a) => {
            out.push('-');
            go(model, *a, out, d);
        }
        Expr::Div(a, k, r) => {
            out.push('(');
            go(model, *a, out, d);
            out.push_str(match r {
                Rounding::Floor => " / ",
                Rounding::Nearest => " /~ ",
            });
            out.push_str(&k.to_string());
            out.push(')');
        }
        Expr::Min(a, b) => call(out, "min", &[*a, *b]),
        Expr::Max(a, b) => call(out, "max", &[*a, *b]),
        Expr::Abs(a) => call(out, "abs", &[*a]),
        Expr::Ite(c, a, b) => {
            out.push_str("(if ");
            go(model, *c, out, d);
            out.push_str(" then ");
            go(model, *a, out, d);
            out.push_str(" else ");
            go(model, *b, out, d);
            out.push(')');
        }
        Expr::In(a, set) => {
            go(model, *a, out, d);
            out.push_str(" in {");
            let items: Vec<String> = set.iter().map(|v| v.to_string()).collect();
            out.push_str(&items.join(", "));
            out.push('}');
        }
        Expr::Table(t, i) => {
            match model.tables.get(t.0 as usize) {
                Some(t) => out.push_str(&t.name),
                None => out.push('?'),
            }
            out.push('[');
            go(model, *i, out, d);
            out.push(']');
        }
    }
}
