//! A VCD waveform of the controllers' ports, sampled once per evaluation, written by hand
//! (IEEE 1364 §18 four-state VCD; GTKWave opens it): one scope per controller instance
//! (`uav0_x` ... for the axis controllers, `mission` for the manager), one `$var` per model
//! variable, time in milliseconds of simulated time.

use sim::{Evaluator, Synthesized};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::sync::{Arc, Mutex};
use synth::{Packed, Signal};

#[derive(Debug, Clone)]
struct Var {
    name: String,
    width: usize,
    id: String,
}

#[derive(Debug, Clone)]
struct Scope {
    name: String,
    vars: Vec<Var>,
    last: Vec<Option<u64>>,
}

/// The waveform being recorded.
#[derive(Debug, Default)]
pub struct Vcd {
    scopes: Vec<Scope>,
    /// time (ms) → (scope, var, value)
    changes: BTreeMap<u64, Vec<(usize, usize, u64)>>,
    next_id: usize,
}

/// A shared handle on a [`Vcd`].
pub type SharedVcd = Arc<Mutex<Vcd>>;

/// VCD identifier codes: printable ASCII 33..=126, base 94.
fn ident(mut n: usize) -> String {
    let mut s = String::new();
    loop {
        s.push(char::from(33 + (n % 94) as u8));
        n /= 94;
        if n == 0 {
            break;
        }
    }
    s
}

/// A VCD reference name: letters, digits and `_` only.
fn clean(name: &str) -> String {
    let s: String = name
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect();
    s.trim_end_matches('_').to_string()
}

impl Vcd {
    /// Add a scope with the game's variables; returns its index.
    pub fn scope(&mut self, name: &str, syn: &Synthesized) -> usize {
        let mut vars = Vec::new();
        for s in &syn.game.signals {
            let id = ident(self.next_id);
            self.next_id += 1;
            vars.push(Var {
                name: clean(&s.name),
                width: s.bits.len().min(64),
                id,
            });
        }
        self.scopes.push(Scope {
            name: clean(name),
            last: vec![None; vars.len()],
            vars,
        });
        self.scopes.len() - 1
    }

    /// Sample every variable of scope `k` (whose variables are `signals`, the game's) from
    /// an assignment at `time_ms`.
    pub fn sample(&mut self, k: usize, time_ms: u64, signals: &[Signal], a: &Packed) {
        let Some(scope) = self.scopes.get_mut(k) else {
            return;
        };
        for (j, s) in signals.iter().enumerate() {
            let mut code = 0u64;
            for (i, v) in s.bits.iter().enumerate().take(64) {
                code |= u64::from(a.get(*v)) << i;
            }
            if let Some(last) = scope.last.get_mut(j) {
                if *last != Some(code) {
                    *last = Some(code);
                    self.changes.entry(time_ms).or_default().push((k, j, code));
                }
            }
        }
    }

    /// The VCD text.
    pub fn render(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(s, "$date dcs sim $end");
        let _ = writeln!(s, "$version dcsflow dcs-cosim $end");
        let _ = writeln!(s, "$timescale 1 ms $end");
        let _ = writeln!(s, "$scope module dcs_sim $end");
        for sc in &self.scopes {
            let _ = writeln!(s, "$scope module {} $end", sc.name);
            for v in &sc.vars {
                if v.width == 1 {
                    let _ = writeln!(s, "$var wire 1 {} {} $end", v.id, v.name);
                } else {
                    let _ = writeln!(
                        s,
                        "$var wire {} {} {} [{}:0] $end",
                        v.width,
                        v.id,
                        v.name,
                        v.width - 1
                    );
                }
            }
            let _ = writeln!(s, "$upscope $end");
        }
        let _ = writeln!(s, "$upscope $end");
        let _ = writeln!(s, "$enddefinitions $end");
        for (t, ch) in &self.changes {
            let _ = writeln!(s, "#{t}");
            for &(k, j, code) in ch {
                let Some(v) = self.scopes.get(k).and_then(|sc| sc.vars.get(j)) else {
                    continue;
                };
                if v.width == 1 {
                    let _ = writeln!(s, "{}{}", code & 1, v.id);
                } else {
                    let _ = writeln!(s, "b{:b} {}", code, v.id);
                }
            }
        }
        s
    }
}

/// Records every evaluation of a controller into a [`Vcd`], then passes it on.
#[derive(Debug)]
pub struct Recorder {
    inner: Box<dyn Evaluator>,
    vcd: SharedVcd,
    signals: Vec<Signal>,
    scopes: Vec<usize>,
    dt_ms: f64,
    calls: u64,
}

impl Recorder {
    /// Record `inner` (a controller of `syn`) into `vcd`; evaluation `k` of a tick goes to
    /// `scopes[k]` (the loop evaluates `scopes.len()` instances per tick, in order); `dt_ms`
    /// is the tick period.
    pub fn new(
        inner: Box<dyn Evaluator>,
        syn: &Synthesized,
        vcd: SharedVcd,
        scopes: Vec<usize>,
        dt_ms: f64,
    ) -> Self {
        Recorder {
            inner,
            vcd,
            signals: syn.game.signals.clone(),
            scopes,
            dt_ms,
            calls: 0,
        }
    }
}

impl Evaluator for Recorder {
    fn name(&self) -> &str {
        self.inner.name()
    }
    fn reset(&mut self) {
        self.inner.reset();
    }
    fn apply(&mut self, a: &mut Packed) {
        self.inner.apply(a);
        let n = self.scopes.len().max(1) as u64;
        let tick = self.calls / n;
        let k = self.scopes.get((self.calls % n) as usize).copied();
        if let (Some(k), Ok(mut v)) = (k, self.vcd.lock()) {
            v.sample(
                k,
                (tick as f64 * self.dt_ms).round() as u64,
                &self.signals,
                a,
            );
        }
        self.calls += 1;
    }
    fn advance(&mut self, a: &mut Packed) {
        self.inner.advance(a);
    }
    fn halted(&self) -> bool {
        self.inner.halted()
    }
}
