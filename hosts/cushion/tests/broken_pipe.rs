//! A reader that goes away (`cushion scenes | head -1`) ends the program quietly, with the
//! status of a process killed by SIGPIPE (141), instead of a panic and its backtrace.

use std::io::Read;
use std::process::{Command, Stdio};

#[test]
fn a_closed_stdout_ends_the_program_without_a_panic() {
    let mut child = Command::new(env!("CARGO_BIN_EXE_cushion"))
        .arg("scenes")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("cushion starts");
    // Close the reading end before the program writes (it may have written already, into the
    // pipe's buffer: then it ends normally).
    drop(child.stdout.take());
    let mut stderr = String::new();
    child
        .stderr
        .take()
        .expect("stderr")
        .read_to_string(&mut stderr)
        .expect("stderr read");
    let status = child.wait().expect("cushion ends");
    println!("status {:?}, stderr {stderr:?}", status.code());
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert!(matches!(status.code(), Some(0 | 141)), "{status:?}");
}
