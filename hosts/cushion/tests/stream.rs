//! End to end over iceoryx2 shared memory: `cushion run --publish` in one process, subscribers
//! in others. Frames arrive in order with header values and particle data equal to the run's
//! own output for the same step; a subscriber killed midway does not stop the run; a second
//! publisher on the same name is refused with a clear message.
#![cfg(feature = "stream")]

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use cushion_stream::{FLAG_LAST, Subscriber};

fn scratch(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("scratch folder");
    d
}

/// A name of its own for each test run (several CI runs may share a machine).
fn stream_name(test: &str) -> String {
    format!("cushion-test-{test}-{}", std::process::id())
}

fn publisher(stream: &str, out: &Path, extra: &[&str]) -> Child {
    Command::new(env!("CARGO_BIN_EXE_cushion"))
        .args(["run", "two-layer-box", "--publish", stream, "--out"])
        .arg(out)
        .args(extra)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("publisher starts")
}

/// Pressures of a VTK frame written by the run, and its step.
fn vtp_pressure(path: &Path) -> (u64, Vec<f64>) {
    let text = std::fs::read_to_string(path).expect("frame");
    let field = |name: &str| {
        let start = text.find(&format!("Name=\"{name}\"")).expect(name);
        let open = start + text[start..].find('>').expect(">") + 1;
        let close = open + text[open..].find('<').expect("<");
        text[open..close].to_string()
    };
    let step = field("step").trim().parse().expect("step");
    let p = field("pressure")
        .split_whitespace()
        .map(|v| v.parse().expect("number"))
        .collect();
    (step, p)
}

#[test]
fn frames_arrive_in_order_and_match_the_run_output() {
    let stream = stream_name("order");
    let out = scratch("stream_order");
    // The subscriber first, so that it sees every frame.
    let mut sub = Subscriber::new(&stream).expect("subscriber");
    let run = publisher(
        &stream,
        &out,
        &["--set", "end_time=0.2", "--set", "output.frame_every=0.05"],
    );
    let mut frames: Vec<(u64, u64, f64, Vec<f64>)> = Vec::new();
    let start = Instant::now();
    loop {
        assert!(start.elapsed() < Duration::from_secs(120), "no end frame");
        let Some(f) = sub.next_frame(Duration::from_millis(500)).expect("receive") else {
            continue;
        };
        let h = *f.header();
        assert_eq!(h.particles, 600);
        assert_eq!(h.per_phase[..2], [300, 300]);
        assert_eq!(h.dimension, 2);
        assert!(h.dt > 0.0 && h.solver_iterations > 0);
        frames.push((h.frame, h.step, h.time, f.pressure().to_vec()));
        if h.flags & FLAG_LAST != 0 {
            break;
        }
    }
    let o = run.wait_with_output().expect("publisher ends");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // In order: frame counters, steps and times increase. The run never waits for the
    // subscriber, so on a loaded machine its queue of SUBSCRIBER_BUFFER frames can overflow
    // (CI once lost one frame of 178 here while other tests' publishers ran): a gap in the
    // counter must be exactly what the subscriber counts as lost, and nothing else.
    let mut gaps = 0;
    for w in frames.windows(2) {
        assert!(w[1].0 > w[0].0, "frame counter increases");
        gaps += w[1].0 - w[0].0 - 1;
        assert!(
            w[1].1 > w[0].1 && w[1].2 > w[0].2,
            "steps and times increase"
        );
    }
    assert_eq!(
        frames[0].0, 0,
        "the first frame is received (subscriber opened first)"
    );
    assert_eq!(sub.lost(), gaps, "lost frames are the counter's gaps");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).expect("summary"))
            .expect("json");
    let steps = summary["steps"].as_u64().expect("steps");
    assert_eq!(frames.len() as u64 + gaps, steps, "one frame per step");
    assert_eq!(summary["stream"]["frames_published"].as_u64(), Some(steps));
    // The particle data equal the run's own frames (written with round-trip precision); a VTK
    // frame's step inside the published ones that was not received must lie in a gap (the
    // initial frame, step 0, is written before any step is published).
    let (mut compared, mut in_gap) = (0, 0);
    for entry in std::fs::read_dir(out.join("frames")).expect("frames") {
        let (step, p) = vtp_pressure(&entry.expect("entry").path());
        if let Some(f) = frames.iter().find(|f| f.1 == step) {
            assert_eq!(f.3, p, "pressures at step {step}");
            compared += 1;
        } else if frames[0].1 < step && step < frames[frames.len() - 1].1 {
            assert!(
                frames
                    .windows(2)
                    .any(|w| w[0].1 < step && step < w[1].1 && w[1].0 > w[0].0 + 1),
                "the frame of step {step} was neither received nor lost"
            );
            in_gap += 1;
        }
    }
    println!(
        "{} frames received in order, {gaps} lost, {compared} compared with the VTK frames \
         ({in_gap} of them lost)",
        frames.len()
    );
    assert!(compared + in_gap >= 4, "frames at 0.05, 0.1, 0.15, 0.2 s");
    assert!(
        compared >= 1,
        "at least one frame compared with the run's own"
    );
}

/// Not a test on its own: the subscriber process of `killed_subscriber_does_not_stop_the_run`.
#[test]
#[ignore = "a child process of another test"]
fn subscriber_child() {
    let Ok(stream) = std::env::var("CUSHION_TEST_STREAM") else {
        return;
    };
    let mut sub = Subscriber::new(&stream).expect("subscriber");
    println!("subscribed");
    loop {
        if let Ok(Some(f)) = sub.next_frame(Duration::from_millis(200)) {
            println!("frame {}", f.header().frame);
        }
    }
}

#[test]
fn killed_subscriber_does_not_stop_the_run() {
    let stream = stream_name("kill");
    let out = scratch("stream_kill");
    let mut child = Command::new(std::env::current_exe().expect("test binary"))
        .args(["--exact", "subscriber_child", "--ignored", "--nocapture"])
        .env("CUSHION_TEST_STREAM", &stream)
        .stdout(Stdio::null())
        .spawn()
        .expect("subscriber process");
    std::thread::sleep(Duration::from_millis(500));
    let run = publisher(&stream, &out, &["--set", "end_time=0.4"]);
    // Let frames flow, then kill the subscriber (SIGKILL: no clean-up on its side).
    std::thread::sleep(Duration::from_millis(700));
    child.kill().expect("kill subscriber");
    let _ = child.wait();
    let o = run.wait_with_output().expect("publisher ends");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).expect("summary"))
            .expect("json");
    assert_eq!(summary["status"], "completed");
    assert_eq!(summary["steps"], 400);
    println!("stream summary: {}", summary["stream"]);
}

#[test]
fn a_second_publisher_on_the_same_name_is_refused() {
    let stream = stream_name("twice");
    let (a, b) = (scratch("stream_twice_a"), scratch("stream_twice_b"));
    let first = publisher(&stream, &a, &["--set", "end_time=1.0"]);
    // Wait until the first one is publishing (its first frame file exists).
    let t0 = Instant::now();
    while !a.join("frames.pvd").exists() && t0.elapsed() < Duration::from_secs(30) {
        std::thread::sleep(Duration::from_millis(50));
    }
    std::thread::sleep(Duration::from_millis(300));
    let second = publisher(&stream, &b, &["--set", "end_time=0.01"])
        .wait_with_output()
        .expect("second ends");
    let text = String::from_utf8_lossy(&second.stderr);
    assert_eq!(second.status.code(), Some(2), "{text}");
    assert!(text.contains("already has a publisher"), "{text}");
    let o = first.wait_with_output().expect("first ends");
    assert!(o.status.success());
}

#[test]
fn a_publisher_killed_with_sigkill_leaves_no_stale_service_in_the_way() {
    let stream = stream_name("stale");
    let (a, b) = (scratch("stream_stale_a"), scratch("stream_stale_b"));
    let mut first = publisher(&stream, &a, &["--set", "end_time=2.0"]);
    let t0 = Instant::now();
    while !a.join("frames.pvd").exists() && t0.elapsed() < Duration::from_secs(30) {
        std::thread::sleep(Duration::from_millis(50));
    }
    std::thread::sleep(Duration::from_millis(300));
    first.kill().expect("SIGKILL the publisher");
    let _ = first.wait();
    // Its shared memory is left behind; a new publisher on the same name cleans it and runs.
    let o = publisher(&stream, &b, &["--set", "end_time=0.02"])
        .wait_with_output()
        .expect("second publisher ends");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(b.join("summary.json")).expect("summary"))
            .expect("json");
    assert_eq!(summary["stream"]["frames_published"], 20);
}
