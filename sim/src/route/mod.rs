//! Route planning. (Placeholder module file of the `optctl` branch: the `route` branch owns
//! this file, the parsers, the baselines and the CLI; this branch contributes `dcs.rs`.)

pub mod dcs;
