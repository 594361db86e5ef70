//! Empty on purpose: its build-dependency (serde with `derive` and `alloc`, see Cargo.toml)
//! gives the host graph (askama's derive) the same serde features as the crates use, so the
//! builds with and without dcs-cosim's `native` feature share hdl-gen and everything above it
//! (`make unit` and `make cosim` compile it once; `cargo test --unit-graph` shows it).

fn main() {}
