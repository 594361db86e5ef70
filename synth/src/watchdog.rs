//! Budgets enforced from outside the BDD operations: a single operation cannot be
//! interrupted from inside (and one biodivine operation keeps all its intermediate nodes, so
//! no node limit bounds its memory), so the command-line tools watch the process from a
//! thread and end it with exit status 3 and a clear message.

use std::time::Duration;

/// The resident set of this process in MB (Linux `/proc/self/status`), `None` elsewhere.
pub fn resident_mb() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmRSS:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb / 1024)
}

/// End the process with status 3 once its resident set passes `mb` MB (polled every
/// 10 ms; `0`, or a platform without `/proc`, turns it off). `help` is the hint printed
/// after the message.
pub fn watch_memory(mb: u64, help: &'static str) {
    if mb == 0 || resident_mb().is_none() {
        return;
    }
    let check = move || {
        if resident_mb().is_some_and(|r| r > mb) {
            eprintln!("resource limit reached: memory budget of {mb} MB exceeded");
            eprintln!("  help: {help}");
            std::process::exit(3);
        }
    };
    check();
    std::thread::spawn(move || loop {
        std::thread::sleep(Duration::from_millis(10));
        check();
    });
}

/// End the process with status 3 half a second after `secs` seconds.
pub fn watch_time(secs: f64) {
    let grace = Duration::from_secs_f64(secs.max(0.0) + 0.5);
    std::thread::spawn(move || {
        std::thread::sleep(grace);
        eprintln!("resource limit reached: time budget of {secs:.1} s exceeded");
        std::process::exit(3);
    });
}
