//! The embedding example runs and reads a hydrostatic bottom pressure.

#[test]
fn embedding_example_runs() {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_cushion-embed-example"))
        .output()
        .expect("runs");
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{text}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // "... bottom-row pressure P Pa (hydrostatic H Pa)": within 5 % after 0.2 s.
    let numbers: Vec<f64> = text
        .split_whitespace()
        .filter_map(|w| w.trim_start_matches('(').parse().ok())
        .collect();
    let (p, h) = (numbers[numbers.len() - 2], numbers[numbers.len() - 1]);
    println!("{text}");
    assert!((p / h - 1.0).abs() < 0.05, "{p} vs {h}");
}
