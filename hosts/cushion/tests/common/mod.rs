//! Shared by the host's test binaries: run the `cushion` program on a scene and read back the
//! summary it wrote.

use std::path::Path;
use std::process::{Command, Output};

/// `cushion run <scene> --out <out> --set <s>…`: the program's output and its `summary.json`.
pub fn run_scene(scene: &str, out: &Path, sets: &[&str]) -> (Output, serde_json::Value) {
    let mut args = vec!["run", scene, "--out", out.to_str().expect("path")];
    for s in sets {
        args.extend(["--set", s]);
    }
    let o = Command::new(env!("CARGO_BIN_EXE_cushion"))
        .args(&args)
        .output()
        .expect("cushion runs");
    let summary = serde_json::from_str(
        &std::fs::read_to_string(out.join("summary.json")).expect("summary written"),
    )
    .expect("summary is JSON");
    (o, summary)
}
