//! The FFI shim: the only module with `unsafe`. Every native controller (a Verilated model
//! or a compiled C file) is reached through the same five `extern "C"` functions generated
//! by `build.rs`: `new`, `free`, `reset`, `eval` (port codes in, port codes out) and `tick`
//! (one clock edge of a sequential design). [`Instance`] wraps one live instance safely.

#![allow(unsafe_code)]
#![allow(dead_code)]

use crate::registry::{Entry, Native, PortInfo};
use hdl_gen::{CLowering, PortRole, Style};
use std::ffi::c_void;
use std::ptr::NonNull;

/// The functions of one built-in design.
pub(crate) struct VTable {
    pub(crate) new: unsafe extern "C" fn() -> *mut c_void,
    pub(crate) free: unsafe extern "C" fn(*mut c_void),
    pub(crate) reset: unsafe extern "C" fn(*mut c_void),
    pub(crate) eval: unsafe extern "C" fn(*mut c_void, *const u64, *mut u64),
    pub(crate) tick: unsafe extern "C" fn(*mut c_void, *mut u64),
}

/// A built-in design: its description and its functions.
pub(crate) struct Raw {
    pub(crate) info: Entry,
    pub(crate) vt: VTable,
}

// The generated list (empty without the `native` feature).
include!(concat!(env!("OUT_DIR"), "/registry.rs"));

/// Every built-in design.
pub(crate) fn entries() -> &'static [Raw] {
    ENTRIES
}

/// One live instance of a built-in design (its own Verilator context, or its own C state).
pub struct Instance {
    vt: &'static VTable,
    p: NonNull<c_void>,
    n_in: usize,
    n_out: usize,
}

impl std::fmt::Debug for Instance {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Instance")
            .field("inputs", &self.n_in)
            .field("outputs", &self.n_out)
            .finish()
    }
}

impl Instance {
    /// Create an instance of `raw` (reset, for sequential designs); `None` when the native
    /// side could not allocate it.
    pub(crate) fn new(raw: &'static Raw) -> Option<Self> {
        // SAFETY: `new` takes no arguments and returns an owned pointer or null.
        let p = NonNull::new(unsafe { (raw.vt.new)() })?;
        let n_in = raw.info.ports.iter().filter(|p| !p.output).count();
        let n_out = raw.info.ports.iter().filter(|p| p.output).count();
        let mut i = Instance {
            vt: &raw.vt,
            p,
            n_in,
            n_out,
        };
        i.reset();
        Some(i)
    }

    /// Number of input codes [`Instance::eval`] reads.
    pub fn inputs(&self) -> usize {
        self.n_in
    }

    /// Number of output codes [`Instance::eval`] writes.
    pub fn outputs(&self) -> usize {
        self.n_out
    }

    /// Synchronous reset (sequential designs; nothing for combinational ones).
    pub fn reset(&mut self) {
        // SAFETY: `p` came from `new` of the same table and is not freed before `drop`.
        unsafe { (self.vt.reset)(self.p.as_ptr()) }
    }

    /// Drive the input ports with `inp` (one code per input port, port order), evaluate,
    /// and read every output port into `out`. Does nothing (returns false) when a slice is
    /// shorter than the design's port count.
    pub fn eval(&mut self, inp: &[u64], out: &mut [u64]) -> bool {
        if inp.len() < self.n_in || out.len() < self.n_out {
            return false;
        }
        // SAFETY: the shim reads exactly `n_in` codes and writes exactly `n_out` codes
        // (checked above); `p` is live.
        unsafe { (self.vt.eval)(self.p.as_ptr(), inp.as_ptr(), out.as_mut_ptr()) };
        true
    }

    /// One clock edge with the tick enabled; the state output codes in `out` are updated
    /// (control outputs are left as they were). Nothing for combinational designs.
    pub fn tick(&mut self, out: &mut [u64]) -> bool {
        if out.len() < self.n_out {
            return false;
        }
        // SAFETY: as in `eval`; the shim writes at most `n_out` codes.
        unsafe { (self.vt.tick)(self.p.as_ptr(), out.as_mut_ptr()) };
        true
    }
}

impl Drop for Instance {
    fn drop(&mut self) {
        // SAFETY: `p` came from `new` of the same table and is freed exactly once.
        unsafe { (self.vt.free)(self.p.as_ptr()) }
    }
}

// Keep the imports used by the generated table referenced in every configuration.
const _: Option<(Native, Style, PortRole, &PortInfo, CLowering)> = None;
