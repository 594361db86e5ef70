fn main() {
    let f = std::env::args()
        .nth(1)
        .unwrap_or("scenarios/delivery5.toml".into());
    let text = std::fs::read_to_string(&f).unwrap();
    let sc = sim::parse_scenario(&f, &text).unwrap();
    if std::env::args().nth(2).as_deref() == Some("model") {
        println!("{}", sim::mission_text(&sc));
        println!("{}", sim::axis_spec(&sc).model_text());
        return;
    }
    let t = std::time::Instant::now();
    let mut c = sim::Controllers::new(&sc).unwrap();
    eprintln!("synth {:.2}s", t.elapsed().as_secs_f64());
    for seed in 0..2 {
        let t = std::time::Instant::now();
        let r = sim::simulate(
            &sc,
            &mut c,
            &sim::SimOptions {
                seed,
                ..Default::default()
            },
            &mut |_| {},
        );
        eprintln!("{:.2}s {:?}", t.elapsed().as_secs_f64(), r);
    }
}
