//! `hdlgen --target verilog --style seq --verilog-lowering table`: the table plan
//! ([`crate::table::Plan`]) in Verilog-2005. Per component: the feature registers, the
//! previous latch values `dcs_m<k>`, a ROM `dcs_rom<k>` read at every enabled edge into
//! `dcs_w<k>` (yosys maps it to block RAM), the slot select that gives the latches, and the
//! next features (adders for affine ones, one 2:1 mux per BDD node for cofactor classes)
//! folded into the address.

use crate::backend::{design_name, port_names, OutFile, Output, Target};
use crate::load::Design;
use crate::netlist::{Netlist, PortRole, Style};
use crate::portmap::PortMap;
use crate::table::{Comp, FeatureBit, Form, Plan, TableError};
use crate::vectors::Vectors;
use crate::GenError;
use std::collections::HashMap;
use synth::{Biodivine, Engine, NodeRef, Var};

/// Everything of a table design below its port list, as Verilog lines.
pub(crate) struct TableBody {
    /// Comment lines describing the components.
    pub notes: Vec<String>,
    /// Register declarations.
    pub regs: Vec<String>,
    /// Wire declarations with their continuous assignments.
    pub wires: Vec<String>,
    /// The ROMs: (declaration, loop variable, initial statements).
    pub roms: Vec<(String, String, Vec<String>)>,
    /// Continuous assignments (target, source).
    pub assigns: Vec<(String, String)>,
    /// Register reset values (target, value).
    pub reset: Vec<(String, String)>,
    /// Register next values at an enabled edge (target, value).
    pub next: Vec<(String, String)>,
    /// ROM reads at an enabled edge (target, value).
    pub reads: Vec<(String, String)>,
}

/// A `w`-bit signed literal.
fn slit(v: i64, w: usize) -> String {
    if v < 0 {
        format!("(-{w}'sd{})", -v)
    } else {
        format!("{w}'sd{v}")
    }
}

/// A `w`-bit unsigned literal.
fn ulit(v: u64, w: usize) -> String {
    format!("{w}'d{v}")
}

/// `(m == code_0) ? v_0 : (m == code_1) ? v_1 : ... : v_last`, collapsing when every value is
/// the same.
fn select(comp: &Comp, nl: &Netlist, m: &str, vals: &[String]) -> String {
    if vals.iter().all(|v| *v == vals[0]) {
        return vals[0].clone();
    }
    let s = select_slots(comp, nl, m, vals);
    match comp.reset_code {
        // The reset code stands for the reset slot.
        Some(rc) if comp.reset_slot + 1 != vals.len() => format!(
            "({m} == {}) ? {} : {s}",
            ulit(rc, comp.slot_bits),
            vals[comp.reset_slot]
        ),
        _ => s,
    }
}

/// [`select`] over the slots only (`m` holding the reset code picks the last value).
fn select_slots(comp: &Comp, nl: &Netlist, m: &str, vals: &[String]) -> String {
    let mut s = vals[vals.len() - 1].clone();
    for i in (0..vals.len() - 1).rev() {
        s = format!(
            "({m} == {}) ? {} : {s}",
            ulit(comp.slot_code(nl, i), comp.slot_bits),
            vals[i]
        );
    }
    s
}

/// Most latch bits a constant select indexes directly (a `2^bits`-bit vector per bit).
const MAX_VECTOR_SELECT: usize = 7;

/// The `w`-bit signed constant `vals[slot]` for the slot `m` holds: one constant vector per
/// bit indexed by `m` (declarations, expression), so each bit is one LUT of `m` and no
/// comparator is shared with other cones. Wider `m`: a chain of comparisons.
fn const_select(
    comp: &Comp,
    nl: &Netlist,
    m: &str,
    vals: &[i64],
    w: usize,
    name: &str,
) -> (Vec<String>, String) {
    if vals.iter().all(|v| *v == vals[0]) {
        return (Vec::new(), slit(vals[0], w));
    }
    if comp.slot_bits > MAX_VECTOR_SELECT {
        let lits: Vec<String> = vals.iter().map(|v| slit(*v, w)).collect();
        return (Vec::new(), format!("({})", select(comp, nl, m, &lits)));
    }
    let n = 1usize << comp.slot_bits;
    let mut decls = Vec::new();
    let mut bits = Vec::new();
    for j in (0..w).rev() {
        let mut mask = 0u128;
        for (s, v) in vals.iter().enumerate() {
            if (v >> j.min(62)) & 1 == 1 {
                mask |= 1 << comp.slot_code(nl, s);
                if s == comp.reset_slot {
                    if let Some(rc) = comp.reset_code {
                        mask |= 1 << rc;
                    }
                }
            }
        }
        decls.push(format!("wire [{}:0] {name}_{j} = {n}'h{mask:x};", n - 1));
        bits.push(format!("{name}_{j}[{m}]"));
    }
    (decls, format!("$signed({{{}}})", bits.join(", ")))
}

/// The position of class bit (`port`, `bit`, `class`) among a component's class bits, in
/// feature order.
fn class_index(comp: &Comp, port: usize, bit: usize, class: usize) -> usize {
    let mut i = 0;
    for pr in &comp.preds {
        if let Form::Bits { classes, .. } = &pr.form {
            for (j, cls) in classes.iter().enumerate() {
                for c in 0..cls.len() {
                    if pr.port == port && j == bit && c == class {
                        return i;
                    }
                    i += 1;
                }
            }
        }
    }
    i
}

/// The net of a DAG reference.
fn net(r: NodeRef) -> String {
    match r {
        NodeRef::False => "1'b0".into(),
        NodeRef::True => "1'b1".into(),
        NodeRef::Node(i) => format!("dcs_t{i}"),
    }
}

/// Fresh BDD variables for the design's registers and inputs, so that the next value of a
/// cofactor-class feature can be written over registers directly (no adder in front of it).
struct Regs {
    /// The engine.
    e: Biodivine,
    /// The Verilog bit of every variable.
    names: Vec<String>,
}

impl Regs {
    fn var(&self, i: usize) -> Bdd {
        self.e.var(Var(i as u32))
    }
}

/// A BDD of the design's engine.
type Bdd = <Biodivine as Engine>::Bdd;

/// The next value of every class feature (per component, per class bit in feature order) as
/// a DAG over the registers, the previous latch values and the inputs: each class cofactor
/// (a function of the current state codes and inputs) with the current codes substituted,
/// `F + d(m)` for affine variables and the class register `m` selects for the others.
fn composed_classes(
    plan: &Plan,
    nl: &Netlist,
    ports: &[String],
    game: &Biodivine,
) -> Result<Classes, GenError> {
    // Variables: per component m, class registers and feature bits; then every input bit.
    let mut names: Vec<String> = Vec::new();
    let mut m_at = Vec::new();
    let mut f_at: Vec<Vec<usize>> = Vec::new();
    let mut b_at: Vec<Vec<Vec<Vec<usize>>>> = Vec::new();
    for (k, comp) in plan.comps.iter().enumerate() {
        m_at.push(names.len());
        names.extend((0..comp.slot_bits).map(|j| format!("dcs_m{k}[{j}]")));
        let mut fs = Vec::new();
        let mut bs = Vec::new();
        for pr in &comp.preds {
            let p = pr.port;
            match &pr.form {
                Form::Affine { width, .. } => {
                    fs.push(names.len());
                    names.extend((0..*width).map(|j| format!("dcs_f{p}[{j}]")));
                    bs.push(Vec::new());
                }
                Form::Bits { classes, .. } => {
                    fs.push(usize::MAX);
                    let mut per_bit = Vec::new();
                    for (j, cls) in classes.iter().enumerate() {
                        per_bit.push(
                            (0..cls.len())
                                .map(|c| {
                                    names.push(format!("dcs_b{p}_{j}_{c}"));
                                    names.len() - 1
                                })
                                .collect(),
                        );
                    }
                    bs.push(per_bit);
                }
            }
        }
        f_at.push(fs);
        b_at.push(bs);
    }
    let mut in_at: Vec<Option<usize>> = vec![None; game.num_vars() as usize];
    for (p, port) in nl.ports.iter().enumerate() {
        if port.role == PortRole::Input {
            for (j, v) in port.vars.iter().enumerate() {
                in_at[v.index()] = Some(names.len());
                names.push(format!("{}[{j}]", ports[p]));
            }
        }
    }
    // What each variable is one edge later (registers only) and after reset.
    let mut next_name: Vec<Option<String>> = vec![None; names.len()];
    let mut reset_value: Vec<bool> = vec![false; names.len()];
    for (k, comp) in plan.comps.iter().enumerate() {
        for (i, pr) in comp.preds.iter().enumerate() {
            let p = pr.port;
            match &pr.form {
                Form::Affine { width, reset, .. } => {
                    for j in 0..*width {
                        next_name[f_at[k][i] + j] = Some(format!("dcs_g{p}[{j}]"));
                        reset_value[f_at[k][i] + j] = (reset >> j.min(62)) & 1 == 1;
                    }
                }
                Form::Bits { reset, .. } => {
                    for (j, per_class) in b_at[k][i].iter().enumerate() {
                        for (c, v) in per_class.iter().enumerate() {
                            next_name[*v] = Some(format!("dcs_cv{p}_{j}_{c}"));
                            reset_value[*v] = reset[j][c];
                        }
                    }
                }
            }
        }
    }
    let r = Regs {
        e: Biodivine::new(names.len().max(1) as u32, synth::Budget::unlimited()),
        names,
    };
    let e = &r.e;
    // The current code bits of every state bit, over the new variables.
    let mut cur: Vec<Option<Bdd>> = vec![None; game.num_vars() as usize];
    for (k, comp) in plan.comps.iter().enumerate() {
        let meq: Vec<Bdd> = (0..comp.slots.len())
            .map(|s| {
                let code = comp.slot_code(nl, s);
                let lits: Vec<(Var, bool)> = (0..comp.slot_bits)
                    .map(|j| (Var((m_at[k] + j) as u32), (code >> j) & 1 == 1))
                    .collect();
                let hit = e.cube(&lits)?;
                match comp.reset_code {
                    Some(rc) if s == comp.reset_slot => {
                        let lits: Vec<(Var, bool)> = (0..comp.slot_bits)
                            .map(|j| (Var((m_at[k] + j) as u32), (rc >> j) & 1 == 1))
                            .collect();
                        e.or(&hit, &e.cube(&lits)?)
                    }
                    _ => Ok(hit),
                }
            })
            .collect::<Result<_, synth::Exhausted>>()?;
        let pick = |vals: Vec<Bdd>| -> Result<Bdd, synth::Exhausted> {
            let mut acc = vals[vals.len() - 1].clone();
            for s in (0..vals.len() - 1).rev() {
                acc = e.ite(&meq[s], &vals[s], &acc)?;
            }
            Ok(acc)
        };
        for (i, pr) in comp.preds.iter().enumerate() {
            let port = &nl.ports[pr.port];
            match &pr.form {
                Form::Affine { delta, width, .. } => {
                    // Bit j of F + delta[s] for every slot s.
                    let mut sums: Vec<Vec<Bdd>> = Vec::new();
                    for d in delta {
                        let mut carry = e.ff();
                        let mut bits = Vec::new();
                        for j in 0..port.width {
                            let f = r.var(f_at[k][i] + j.min(width - 1));
                            let c = e.constant((d >> j.min(62)) & 1 == 1);
                            let fc = e.xor(&f, &c)?;
                            bits.push(e.xor(&fc, &carry)?);
                            let both = e.and(&f, &c)?;
                            let either = e.and(&fc, &carry)?;
                            carry = e.or(&both, &either)?;
                        }
                        sums.push(bits);
                    }
                    for (j, v) in port.vars.iter().enumerate() {
                        cur[v.index()] = Some(pick(sums.iter().map(|b| b[j].clone()).collect())?);
                    }
                }
                Form::Bits { class_of, .. } => {
                    for (j, v) in port.vars.iter().enumerate() {
                        let vals = class_of[j]
                            .iter()
                            .map(|c| r.var(b_at[k][i][j][*c]))
                            .collect();
                        cur[v.index()] = Some(pick(vals)?);
                    }
                }
            }
        }
    }
    // Each class cofactor, rebuilt bottom-up over the new variables.
    let mut roots = Vec::new();
    for comp in &plan.comps {
        for pr in &comp.preds {
            if let Form::Bits { classes, .. } = &pr.form {
                roots.extend(classes.iter().flatten().cloned());
            }
        }
    }
    let dag = game.to_dag(&roots);
    let mut built: Vec<Bdd> = Vec::with_capacity(dag.nodes.len());
    let get = |built: &[Bdd], n: NodeRef| match n {
        NodeRef::False => e.ff(),
        NodeRef::True => e.tt(),
        NodeRef::Node(i) => built[i as usize].clone(),
    };
    for n in &dag.nodes {
        let sel = match (&cur[n.var.index()], in_at[n.var.index()]) {
            (Some(b), _) => b.clone(),
            (None, Some(i)) => r.var(i),
            (None, None) => e.ff(),
        };
        let hi = get(&built, n.hi);
        let lo = get(&built, n.lo);
        built.push(e.ite(&sel, &hi, &lo)?);
    }
    let roots: Vec<Bdd> = dag.roots.iter().map(|x| get(&built, *x)).collect();
    Ok(Classes {
        roots,
        names: r.names,
        next_name,
        reset_value,
        m_at,
        e: r.e,
    })
}

/// The class features of every component over the design's registers ([`composed_classes`]).
struct Classes {
    /// Per component, per class bit in feature order: its value in the current cycle.
    roots: Vec<Bdd>,
    /// The Verilog bit of every variable.
    names: Vec<String>,
    /// The wire that holds a register's value one edge later (`None`: `m` and inputs).
    next_name: Vec<Option<String>>,
    /// Every register's reset value.
    reset_value: Vec<bool>,
    /// Per component, its first `m` variable.
    m_at: Vec<usize>,
    /// The engine of the diagrams.
    e: Biodivine,
}

/// Build the body. `ports` are the escaped port names (same order as `nl.ports`).
pub(crate) fn table_body(
    plan: &Plan,
    nl: &Netlist,
    ports: &[String],
    engine: &Biodivine,
) -> Result<TableBody, GenError> {
    let mut b = TableBody {
        notes: Vec::new(),
        regs: Vec::new(),
        wires: Vec::new(),
        roms: Vec::new(),
        assigns: Vec::new(),
        reset: Vec::new(),
        next: Vec::new(),
        reads: Vec::new(),
    };
    // A reset flag, for components whose latch codes leave no reset code free.
    if plan.comps.iter().any(|c| c.reset_code.is_none()) {
        b.regs.push("reg dcs_r;".into());
        b.reset.push(("dcs_r".into(), "1'b1".into()));
        b.next.push(("dcs_r".into(), "1'b0".into()));
    }
    // The code of every state and input port, by port: inputs are the port itself.
    let code = |p: usize| -> String {
        match nl.ports[p].role {
            PortRole::Input => ports[p].clone(),
            _ => format!("dcs_k{p}"),
        }
    };
    // The class features over the registers. A component whose class features read no
    // input gets them one edge early: per slot, the value for the next features (registered
    // as `dcs_q…`), so that in the cycle only the select by `m` stands before the address.
    let cl = composed_classes(plan, nl, ports, engine)?;
    let ce = &cl.e;
    let mut at = 0;
    let mut early: Vec<Option<Vec<Vec<Bdd>>>> = Vec::new();
    let mut late_roots: Vec<Bdd> = Vec::new();
    for (k, comp) in plan.comps.iter().enumerate() {
        let n: usize = comp
            .preds
            .iter()
            .map(|pr| match &pr.form {
                Form::Bits { classes, .. } => classes.iter().map(Vec::len).sum(),
                Form::Affine { .. } => 0,
            })
            .sum();
        let mine = &cl.roots[at..at + n];
        at += n;
        let per_slot: Vec<Vec<Bdd>> = mine
            .iter()
            .map(|r| {
                (0..comp.slots.len())
                    .map(|s| {
                        let code = comp.slot_code(nl, s);
                        let asg: Vec<(Var, bool)> = (0..comp.slot_bits)
                            .map(|j| (Var((cl.m_at[k] + j) as u32), (code >> j) & 1 == 1))
                            .collect();
                        ce.restrict(r, &asg)
                    })
                    .collect()
            })
            .collect();
        let registers_only = per_slot.iter().flatten().all(|f| {
            ce.support(f)
                .iter()
                .all(|v| cl.next_name[v.index()].is_some())
        });
        if registers_only && n > 0 {
            early.push(Some(per_slot));
        } else {
            late_roots.extend(mine.iter().cloned());
            early.push(None);
        }
    }
    let dag = ce.to_dag(&late_roots);
    for (i, n) in dag.nodes.iter().enumerate() {
        b.wires.push(format!(
            "wire dcs_t{i} = {} ? {} : {};",
            cl.names[n.var.index()],
            net(n.hi),
            net(n.lo)
        ));
    }
    let mut root = dag.roots.iter();
    let early_roots: Vec<Bdd> = early
        .iter()
        .flatten()
        .flatten()
        .flatten()
        .cloned()
        .collect();
    let edag = ce.to_dag(&early_roots);
    let unet = |r: NodeRef| match r {
        NodeRef::Node(i) => format!("dcs_u{i}"),
        other => net(other),
    };
    for (i, n) in edag.nodes.iter().enumerate() {
        b.wires.push(format!(
            "wire dcs_u{i} = {} ? {} : {};",
            cl.next_name[n.var.index()]
                .clone()
                .unwrap_or_else(|| "1'b0".into()),
            unet(n.hi),
            unet(n.lo)
        ));
    }
    let mut eroot = edag.roots.iter();
    let reset_of = |f: &Bdd| ce.eval(f, &cl.reset_value);
    for (k, comp) in plan.comps.iter().enumerate() {
        let m = format!("dcs_m{k}");
        // The value of every class bit (port, bit, class) in the current cycle.
        let mut class_now: HashMap<(usize, usize, usize), String> = HashMap::new();
        let sb = comp.slot_bits;
        let wb = comp.word_bits();
        let ab = comp.address.len().max(1);
        b.notes.push(format!(
            "component {k}: latches {}; {} feature bits folded into {} address bits; {}-bit words \
             ({} slots of {sb} bits), {} filled of {} (from {} state and input pairs)",
            comp.latches
                .iter()
                .map(|(l, _)| nl.ports[*l].name.as_str())
                .collect::<Vec<_>>()
                .join(", "),
            comp.features.len(),
            comp.address.len(),
            wb,
            comp.slots.len(),
            comp.words.len(),
            1u64 << comp.address.len(),
            comp.pairs
        ));
        b.regs.push(format!("reg [{}:0] {m};", sb - 1));
        b.regs.push(format!("reg [{}:0] dcs_w{k};", wb - 1));
        let l0 = ulit(comp.slot_code(nl, comp.reset_slot), sb);
        let (m_reset, after_reset) = match comp.reset_code {
            Some(rc) => (ulit(rc, sb), format!("({m} == {})", ulit(rc, sb))),
            None => (l0.clone(), "dcs_r".to_string()),
        };
        b.reset.push((m.clone(), m_reset));
        b.next.push((m.clone(), format!("dcs_l{k}")));
        // The latches: the slot `m` selects, or the reset values right after reset.
        let slots: Vec<String> = (0..comp.slots.len())
            .map(|s| format!("dcs_w{k}[{}:{}]", (s + 1) * sb - 1, s * sb))
            .collect();
        b.wires.push(format!(
            "wire [{}:0] dcs_l{k} = {after_reset} ? {l0} : {};",
            sb - 1,
            select_slots(comp, nl, &m, &slots)
        ));
        let mut at = 0;
        for (l, _) in &comp.latches {
            let w = nl.ports[*l].width;
            b.wires.push(format!(
                "wire [{}:0] dcs_k{l} = dcs_l{k}[{}:{at}];",
                w - 1,
                at + w - 1
            ));
            at += w;
        }
        // A common width for the affine arithmetic.
        let mut bound: i64 = 1;
        for pr in &comp.preds {
            if let Form::Affine {
                terms,
                delta,
                width,
                ..
            } = &pr.form
            {
                let s: i64 = terms
                    .iter()
                    .map(|(p, c)| c.abs() << (nl.ports[*p].width + 1))
                    .sum();
                let d = delta.iter().map(|d| d.abs()).max().unwrap_or(0);
                bound = bound.max(s + d + (1 << width));
            }
        }
        let vw = crate::table::signed_bits(-bound, bound) + 1;
        let sext = |name: &str, w: usize| -> String {
            if vw > w {
                format!("$signed({{{{{}{{{name}[{}]}}}}, {name}}})", vw - w, w - 1)
            } else {
                format!("$signed({name})")
            }
        };
        let affine = |i: usize| matches!(comp.preds[i].form, Form::Affine { .. });
        let pred_of = |p: usize| comp.preds.iter().position(|x| x.port == p);
        // Predicted variables: the current codes from the registers and `m`.
        for pr in &comp.preds {
            let p = pr.port;
            let w = nl.ports[p].width;
            match &pr.form {
                Form::Affine {
                    delta,
                    width,
                    reset,
                    ..
                } => {
                    b.regs
                        .push(format!("reg signed [{}:0] dcs_f{p};", width - 1));
                    b.reset.push((format!("dcs_f{p}"), slit(*reset, *width)));
                    b.next
                        .push((format!("dcs_f{p}"), format!("dcs_g{p}[{}:0]", width - 1)));
                    let (decls, dsel) =
                        const_select(comp, nl, &m, delta, vw, &format!("dcs_dx{p}"));
                    b.wires.extend(decls);
                    b.wires.push(format!(
                        "wire signed [{}:0] dcs_x{p} = {} + {dsel};",
                        vw - 1,
                        sext(&format!("dcs_f{p}"), *width),
                    ));
                    b.wires.push(format!(
                        "wire [{}:0] dcs_k{p} = dcs_x{p}[{}:0];",
                        w - 1,
                        w - 1
                    ));
                }
                Form::Bits {
                    classes,
                    class_of,
                    reset,
                } => {
                    let mut bits = Vec::new();
                    for (j, resets) in reset.iter().enumerate().take(classes.len()) {
                        for (c, r0) in resets.iter().enumerate() {
                            let r = format!("dcs_b{p}_{j}_{c}");
                            b.regs.push(format!("reg {r};"));
                            b.reset.push((r.clone(), ulit(u64::from(*r0), 1)));
                            let value = match &early[k] {
                                Some(per_class) => {
                                    // Which class bit of the component this is.
                                    let idx = class_index(comp, p, j, c);
                                    let mut qs = Vec::new();
                                    for (sl, f) in per_class[idx].iter().enumerate() {
                                        let q = format!("dcs_q{p}_{j}_{c}_{sl}");
                                        b.regs.push(format!("reg {q};"));
                                        b.reset.push((q.clone(), ulit(u64::from(reset_of(f)), 1)));
                                        let n = eroot.next().copied().unwrap_or(NodeRef::False);
                                        b.next.push((q.clone(), unet(n)));
                                        qs.push(q);
                                    }
                                    let cv = format!("dcs_cv{p}_{j}_{c}");
                                    b.wires.push(format!(
                                        "wire {cv} = {};",
                                        select(comp, nl, &m, &qs)
                                    ));
                                    cv
                                }
                                None => net(root.next().copied().unwrap_or(NodeRef::False)),
                            };
                            class_now.insert((p, j, c), value.clone());
                            b.next.push((r, value));
                        }
                        let vals: Vec<String> = class_of[j]
                            .iter()
                            .map(|c| format!("dcs_b{p}_{j}_{c}"))
                            .collect();
                        bits.push(select(comp, nl, &m, &vals));
                    }
                    bits.reverse();
                    b.wires.push(format!(
                        "wire [{}:0] dcs_k{p} = {{{}}};",
                        w - 1,
                        bits.join(", ")
                    ));
                }
            }
        }
        // The next affine features: `g = S + h`, with `S = Σ a·F` over the affine terms kept
        // in a register (its next value from the next features) and `h` a table of `m` and
        // the inputs (with the codes of non-affine terms added).
        for pr in &comp.preds {
            let p = pr.port;
            let Form::Affine { terms, .. } = &pr.form else {
                continue;
            };
            let reg_terms: Vec<(usize, i64)> = terms
                .iter()
                .filter(|(q, _)| pred_of(*q).is_some_and(affine))
                .copied()
                .collect();
            let in_terms: Vec<(usize, i64)> = terms
                .iter()
                .filter(|(q, _)| nl.ports[*q].role == PortRole::Input)
                .copied()
                .collect();
            let other_terms: Vec<(usize, i64)> = terms
                .iter()
                .filter(|(q, _)| {
                    nl.ports[*q].role != PortRole::Input && !pred_of(*q).is_some_and(affine)
                })
                .copied()
                .collect();
            // S: reset Σ a·F_reset, next Σ a·g.
            let lin = |items: &[(String, i64)], w: usize| -> String {
                let mut sum = String::new();
                for (z, c) in items {
                    let t = match c.unsigned_abs() {
                        1 => z.clone(),
                        a if a.is_power_of_two() => {
                            format!("({z} <<< {})", a.trailing_zeros())
                        }
                        a => format!("({} * {z})", slit(a as i64, w)),
                    };
                    if sum.is_empty() {
                        sum = if *c < 0 { format!("-{t}") } else { t };
                    } else {
                        sum = format!("{sum} {} {t}", if *c < 0 { "-" } else { "+" });
                    }
                }
                if sum.is_empty() {
                    slit(0, w)
                } else {
                    sum
                }
            };
            let s_reset: i64 = reg_terms
                .iter()
                .map(|(q, c)| {
                    let Some(Form::Affine { reset, .. }) = pred_of(*q).map(|i| &comp.preds[i].form)
                    else {
                        return 0;
                    };
                    c * reset
                })
                .sum();
            let s_next: Vec<(String, i64)> = reg_terms
                .iter()
                .map(|(q, c)| (format!("dcs_g{q}"), *c))
                .collect();
            // h: Σ a·d(m) over the register terms, plus the input terms, by (inputs, m).
            let dsum = |s: usize| -> i64 {
                reg_terms
                    .iter()
                    .map(|(q, c)| {
                        let Some(Form::Affine { delta, .. }) =
                            pred_of(*q).map(|i| &comp.preds[i].form)
                        else {
                            return 0;
                        };
                        c * delta[s]
                    })
                    .sum()
            };
            // Its range over the slots and every input code, centred so that `h` has as few
            // bits as possible (the register holds the centre).
            let (dlo, dhi) = (0..comp.slots.len())
                .map(dsum)
                .fold((i64::MAX, i64::MIN), |(l, h), d| (l.min(d), h.max(d)));
            let (mut lo, mut hi) = (dlo, dhi);
            for (q, c) in &in_terms {
                let top = c * ((1i64 << nl.ports[*q].width) - 1);
                lo += top.min(0);
                hi += top.max(0);
            }
            let centre = lo + (hi - lo) / 2;
            let mut hw = crate::table::signed_bits(lo - centre, hi - centre);
            for (q, _) in &in_terms {
                hw = hw.max(nl.ports[*q].width + 1);
            }
            let dvals: Vec<i64> = (0..comp.slots.len()).map(|s| dsum(s) - centre).collect();
            // D = Σ a·d(m) - centre, registered: its next value from the new latches.
            let (decls, dnext) = const_select(
                comp,
                nl,
                &format!("dcs_l{k}"),
                &dvals,
                hw,
                &format!("dcs_dh{p}"),
            );
            b.wires.extend(decls);
            b.regs.push(format!("reg signed [{}:0] dcs_d{p};", hw - 1));
            b.reset
                .push((format!("dcs_d{p}"), slit(dvals[comp.reset_slot], hw)));
            b.next.push((format!("dcs_d{p}"), dnext));
            // E = the input terms.
            let e_items: Vec<(String, i64)> = in_terms
                .iter()
                .map(|(q, c)| {
                    let qw = nl.ports[*q].width;
                    (format!("$signed({{{}'d0, {}}})", hw - qw, code(*q)), *c)
                })
                .collect();
            b.wires.push(format!(
                "wire signed [{}:0] dcs_e{p} = {};",
                hw - 1,
                lin(&e_items, hw)
            ));
            b.regs.push(format!("reg signed [{}:0] dcs_s{p};", vw - 1));
            b.reset
                .push((format!("dcs_s{p}"), slit(s_reset + centre, vw)));
            let centred = format!("{} + {}", lin(&s_next, vw), slit(centre, vw));
            b.next.push((format!("dcs_s{p}"), centred));
            // g = S + D + E in one carry chain: a carry-save layer (one LUT per bit) first.
            let (sd, se) = (format!("dcs_sd{p}"), format!("dcs_se{p}"));
            b.wires.push(format!(
                "wire [{}:0] {sd} = {};",
                vw - 1,
                sext(&format!("dcs_d{p}"), hw)
            ));
            b.wires.push(format!(
                "wire [{}:0] {se} = {};",
                vw - 1,
                sext(&format!("dcs_e{p}"), hw)
            ));
            b.wires.push(format!(
                "wire [{}:0] dcs_cx{p} = dcs_s{p} ^ {sd} ^ {se};",
                vw - 1
            ));
            b.wires.push(format!(
                "wire [{}:0] dcs_cm{p} = (dcs_s{p} & {sd}) | (dcs_s{p} & {se}) | ({sd} & {se});",
                vw - 1
            ));
            let mut items: Vec<(String, i64)> = vec![
                (format!("$signed(dcs_cx{p})"), 1),
                (format!("$signed({{dcs_cm{p}[{}:0], 1'b0}})", vw - 2), 1),
            ];
            for (q, c) in &other_terms {
                let qw = nl.ports[*q].width;
                items.push((format!("$signed({{{}'d0, {}}})", vw - qw, code(*q)), *c));
            }
            b.wires.push(format!(
                "wire signed [{}:0] dcs_g{p} = {};",
                vw - 1,
                lin(&items, vw)
            ));
        }
        let mut feature_next: Vec<String> = Vec::new();
        for fb in &comp.features {
            feature_next.push(match *fb {
                FeatureBit::Affine { pred, bit } => {
                    format!("dcs_g{}[{bit}]", comp.preds[pred].port)
                }
                FeatureBit::Class { pred, bit, class } => class_now
                    .get(&(comp.preds[pred].port, bit, class))
                    .cloned()
                    .unwrap_or_else(|| "1'b0".into()),
            });
        }
        b.wires.push(format!("wire [{}:0] dcs_a{k};", ab - 1));
        if comp.address.is_empty() {
            b.assigns.push((format!("dcs_a{k}"), "1'b0".into()));
        }
        for (i, set) in comp.address.iter().enumerate() {
            let x: Vec<&str> = set.iter().map(|f| feature_next[*f].as_str()).collect();
            b.assigns.push((format!("dcs_a{k}[{i}]"), x.join(" ^ ")));
        }
        // The ROM.
        let depth = 1u64 << ab;
        let mut init = vec![format!(
            "for (dcs_i{k} = 0; dcs_i{k} < {depth}; dcs_i{k} = dcs_i{k} + 1) dcs_rom{k}[dcs_i{k}] = {wb}'d0;"
        )];
        for (a, w) in &comp.words {
            init.push(format!("dcs_rom{k}[{a}] = {wb}'h{w:x};"));
        }
        b.roms.push((
            format!("reg [{}:0] dcs_rom{k} [0:{}];", wb - 1, depth - 1),
            format!("dcs_i{k}"),
            init,
        ));
        b.reads
            .push((format!("dcs_w{k}"), format!("dcs_rom{k}[dcs_a{k}]")));
    }
    // Output ports: the current state codes.
    for (p, port) in nl.ports.iter().enumerate() {
        if port.role == PortRole::State {
            b.assigns.push((ports[p].clone(), format!("dcs_k{p}")));
        }
    }
    Ok(b)
}

#[derive(askama::Template)]
#[template(path = "verilog/table.v", escape = "none")]
struct TableView {
    header: Vec<String>,
    name: String,
    ports: Vec<String>,
    body: TableBody,
}

/// The design with its control ports removed (the table design shows the latches, which
/// carry the controls one tick later) and vectors that neither drive nor check them.
fn without_controls(nl: &Netlist, v: Option<Vectors>) -> (Netlist, Option<Vectors>) {
    let keep: Vec<usize> = (0..nl.ports.len())
        .filter(|p| nl.ports[*p].role != PortRole::Control)
        .collect();
    let mut out = nl.clone();
    out.ports = keep.iter().map(|p| nl.ports[*p].clone()).collect();
    out.reset = keep
        .iter()
        .map(|p| nl.reset.get(*p).cloned().unwrap_or_default())
        .collect();
    out.controls.clear();
    let v = v.map(|mut v| {
        for f in &mut v.fields {
            f.port = f.port.and_then(|p| keep.iter().position(|k| *k == p));
        }
        v
    });
    (out, v)
}

/// `hdlgen --target verilog --style seq --verilog-lowering table` for a design whose mux
/// netlist `nl` gives the ports, names and reset state.
pub(crate) fn generate(design: &Design, nl: &Netlist, testbench: bool) -> Result<Output, GenError> {
    if nl.style != Style::Seq {
        return Err(TableError::NotSeq.into());
    }
    let plan = crate::table::plan(design, nl)?;
    let name = design_name(&nl.model, nl.style);
    let vectors = if testbench {
        Some(crate::vectors::compute_with(design, nl, true)?)
    } else {
        None
    };
    let (snl, vectors) = without_controls(nl, vectors);
    let full_ports = port_names(nl, Target::Verilog);
    let ports: Vec<String> = full_ports
        .iter()
        .zip(&nl.ports)
        .filter(|(_, p)| p.role != PortRole::Control)
        .map(|(n, _)| n.clone())
        .collect();
    let body = table_body(&plan, nl, &full_ports, &design.game.engine)?;
    let mut decls: Vec<String> = ["dcs_clk", "dcs_rst", "dcs_tick"]
        .iter()
        .map(|s| format!("input  wire {s}"))
        .collect();
    for (p, n) in snl.ports.iter().zip(&ports) {
        let dir = if p.role == PortRole::State {
            "output"
        } else {
            "input "
        };
        decls.push(format!("{dir} wire [{}:0] {n}", p.width.saturating_sub(1)));
    }
    let mut header: Vec<String> = crate::verilog::header(&snl, &name, &ports)
        .into_iter()
        .map(|l| match l.as_str() {
            "registers are also outputs. Controllable outputs depend on the current state" => {
                "outputs show the current state, decoded from the registers. Inputs must be".into()
            }
            "and inputs (they are the choices of the tick that the next edge completes)." => {
                "admissible (valid codes, the model's assumption): the table holds the runs from reset.".into()
            }
            _ => l,
        })
        .collect();
    if let Some(line) = header.get_mut(1) {
        *line = "hdlgen --verilog-lowering table: the controller as a table addressed by the predicted state".into();
    }
    header.insert(
        2,
        "(block RAM), one word per address for every latch value; registers hold the features"
            .into(),
    );
    header.insert(
        3,
        "and the previous latch values. No controllable outputs: the latches carry them, one tick later.".into(),
    );
    let words: usize = plan.comps.iter().map(|c| c.words.len()).sum();
    let bits: usize = plan
        .comps
        .iter()
        .map(|c| (1usize << c.address.len()) * c.word_bits())
        .sum();
    let view = TableView {
        header,
        name: name.clone(),
        ports: decls,
        body,
    };
    let mut out = Output {
        files: vec![OutFile {
            name: format!("{name}.v"),
            text: askama::Template::render(&view)?,
        }],
        ..Output::default()
    };
    let map = PortMap::new(&snl, &name, Target::Verilog, &ports);
    out.files.push(OutFile {
        name: format!("{name}.portmap.json"),
        text: map.to_json(),
    });
    out.report.push(format!(
        "{name}: table: {} components, {} address bits, {} words filled, {} ROM bits ({} block RAMs of 4 kbit at least), {} state bits, {} input bits",
        plan.comps.len(),
        plan.comps
            .iter()
            .map(|c| c.address.len().to_string())
            .collect::<Vec<_>>()
            .join("+"),
        words,
        bits,
        bits.div_ceil(4096),
        snl.bits_of(PortRole::State),
        snl.bits_of(PortRole::Input),
    ));
    if let Some(v) = vectors {
        let be = crate::verilog::Verilog {
            lowering: crate::backend::VerilogLowering::Muxes,
        };
        out.testbench = crate::backend::Backend::testbench(&be, &snl, &name, &ports, &v)?;
        out.testbench.push(OutFile {
            name: format!("{name}.vectors.hex"),
            text: v.hex(),
        });
        out.report.push(format!(
            "testbench: {} vectors (seeded random admissible inputs; states checked every cycle)",
            v.rows.len()
        ));
    }
    Ok(out)
}
