//! The `dcs` command: synthesis, verification and closed-loop runs.
fn main() {
    println!("dcs: under construction");
}
