//! # dcs-synth: discrete controller synthesis on BDDs
//!
//! The pipeline, left to right:
//!
//! 1. A model comes in as a `.ctrln` text ([`parse_model`]) or an AIGER safety game
//!    ([`parse_aiger`]).
//! 2. It is bit-blasted into a symbolic [`Game`] over one [`Engine`] ([`encode`],
//!    [`aiger_game`]).
//! 3. [`synthesize`] computes the maximally permissive controller for safety under the
//!    environment assumptions, then reachability, attractivity and recurrence objectives,
//!    with deadlock-freedom. A game made of independent sub-games is solved one sub-game at
//!    a time and the results conjoined, exactly ([`components`], docs/semantics.md,
//!    "Decomposition").
//! 4. [`triangulate`] turns it into deterministic functions, one per controllable bit: the
//!    [`Controller`] IR that code generators lower.
//!    With a `!minimize` cost, [`optimize`] first restricts the permissive controller to its
//!    cost-optimal choices (docs/optimal.md).
//! 5. [`verify`] re-checks the closed loop by forward reachability, independently of the
//!    synthesis code.
//! 6. [`CompiledController`] and [`CompiledBdd`] compile a controller or a BDD into a flat
//!    node array over a bit-packed assignment ([`Packed`]): the fast software step function.
//!
//! All BDD work goes through the [`Engine`] trait; [`Biodivine`] is the first engine.
//!
//! ```
//! use synth::{parse_model, encode, synthesize, triangulate, verify, Biodivine, Budget, SynthOptions};
//! let src = "!state x : int[0..3];\n!controllable up : bool;\n\
//!            !transition x := if up then min(x + 1, 3) else max(x - 1, 0);\n\
//!            !initial x = 0;\n!invariant x <= 2;\n";
//! let model = parse_model("doc.ctrln", src).unwrap();
//! let game = encode::<Biodivine>(&model, Budget::unlimited()).unwrap();
//! let sol = synthesize(&game, &SynthOptions::default()).unwrap();
//! assert!(sol.realizable);
//! let ctl = triangulate(&game, &sol).unwrap();
//! assert!(verify(&game, &ctl).unwrap().ok());
//! ```

#![forbid(unsafe_code)]
#![warn(missing_docs)]

mod aiger;
mod bdd;
mod encode;
mod error;
mod eval;
mod export;
mod game;
mod input;
mod lang;
mod model;
mod solve;
mod union_find;
mod watchdog;

pub use aiger::{
    aig_bdds, aiger_game, aiger_game_with, parse_aiger, Aig, AigAnd, AigInput, AigJustice,
    AigLatch, AigOrder, AigSignal, LatchReset, Literal, UnknownOrder,
};
pub use bdd::{
    Biodivine, Budget, Dag, DagNode, DagPart, Engine, Exhausted, NodeRef, Op, Oxidd, OxiddBdd,
    SiftStats, Sifting, SiftingBdd, Var,
};
pub use encode::{encode, encode_with, EncodeOptions, VarOrder};
pub use error::{Error, InputError, Result, Source};
pub use eval::{
    vector_budget, BlockEntry, BlockTable, CompiledBdd, CompiledController, CompiledDag, Link,
    Packed, VectorTable, BLOCK_VARS, COMPOSE_GROWTH, MAX_BLOCK_VARS, TABLE_BUDGET, TRUTH_BITS,
    TRUTH_LEVELS,
};
pub use export::{
    ControlEntry, ControllerFile, FileError, GuardEntry, LatchEntry, ObjectiveEntry, FORMAT,
};
pub use game::{Bit, BitRole, Control, Game, Goal, Guard, Latch, Objective, Signal};
pub use input::{load_input, load_input_with, parse_controller_file, read_file, Input, Origin};
pub use lang::{parse_model, parse_model_bytes};
pub use model::{
    Clause, Cmp, Cost, Domain, Expr, ExprId, Model, ModelSource, Node, Role, Rounding, Span, Table,
    TableId, Ty, Undefined, Value, VarId, Variable, View,
};
pub use solve::{
    closed_loop_reachable, components, confine_to_reachable, lookahead, optimize, resolve_horizon,
    synthesize, transfer, triangulate, triangulate_with, verify, Bound, BoundUse, Check, Component,
    Confinement, Controller, ControllerCare, CostValue, CounterTrace, Extraction, Horizon,
    IterationReport, Lookahead, LookaheadError, Optimal, OptimalOptions, OptimalStats, Preimage,
    Progress, ReachCare, ReachLowerEval, ReachLowerFn, Representation, SinkUse, Solution, Stats,
    SynthOptions, Trace, TraceStep, ValueFunction, Verdict, VerifyReport, MINIMIZE_ABOVE,
};
pub use union_find::UnionFind;
pub use watchdog::{resident_mb, watch_memory, watch_time};
