//! Stream benchmark (not a test): frames per second and publish-to-receive latency (median,
//! p99) for frames of 10 k and 40 k particles, publisher and subscriber in separate threads with
//! their own iceoryx2 nodes; and, given the `cushion` binary, the slowdown of a run with a
//! subscriber attached against none (medians of repeated runs).
//!
//! `cargo run --release -p cushion-stream --example bench -- [--cushion target/release/cushion]`

use std::process::Command;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use cushion_stream::{FLAG_LAST, FrameHeader, FrameLayout, Publisher, Subscriber, now_ns};

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn percentile(v: &mut [f64], q: f64) -> f64 {
    v.sort_by(f64::total_cmp);
    v[((v.len() - 1) as f64 * q).round() as usize]
}

/// Publish `frames` frames of `n` particles, one every `pace` (zero: as fast as possible);
/// returns (frames/s published, frames received, latencies in µs).
fn run(n: usize, frames: u64, pace: Duration, tag: &str) -> (f64, u64, Vec<f64>) {
    let stream = format!("cushion-bench-{tag}-{}", std::process::id());
    let ready = Arc::new(AtomicBool::new(false));
    let sub_stream = stream.clone();
    let sub_ready = ready.clone();
    let subscriber = std::thread::spawn(move || {
        let mut sub = Subscriber::new(&sub_stream).expect("subscriber");
        sub_ready.store(true, Ordering::SeqCst);
        let (mut received, mut latency) = (0u64, Vec::new());
        loop {
            match sub.next_frame(Duration::from_millis(500)) {
                Ok(Some(f)) => {
                    latency.push((now_ns().saturating_sub(f.header().sent_ns)) as f64 * 1e-3);
                    received += 1;
                    if f.header().flags & FLAG_LAST != 0 {
                        break;
                    }
                }
                Ok(None) => break,
                Err(e) => panic!("{e}"),
            }
        }
        (received, latency)
    });
    while !ready.load(Ordering::SeqCst) {
        std::thread::sleep(Duration::from_millis(10));
    }
    std::thread::sleep(Duration::from_millis(100));
    let mut publisher = Publisher::new(&stream, n, &[]).expect("publisher");
    let payload: Vec<f64> = (0..FrameLayout::new(n).len()).map(|i| i as f64).collect();
    let start = Instant::now();
    for k in 0..frames {
        let header = FrameHeader {
            particles: n as u32,
            phases: 1,
            per_phase: [n as u32, 0, 0, 0],
            step: k,
            flags: if k + 1 == frames { FLAG_LAST } else { 0 },
            ..Default::default()
        };
        publisher.frame(header, &payload).expect("publish");
        if !pace.is_zero() {
            std::thread::sleep(pace);
        }
    }
    let rate = frames as f64 / start.elapsed().as_secs_f64();
    let (received, latency) = subscriber.join().expect("subscriber thread");
    (rate, received, latency)
}

fn cushion_ms_per_step(cushion: &str, publish: bool, tag: usize) -> f64 {
    let out = std::env::temp_dir().join(format!("cushion-bench-run-{}-{tag}", std::process::id()));
    let stream = format!("cushion-bench-sim-{}-{tag}", std::process::id());
    let mut args = vec![
        "run".to_string(),
        "dam-break-1p".into(),
        "--set".into(),
        "end_time=0.6".into(),
        "--set".into(),
        "output.frame_every=0".into(),
        "--set".into(),
        "output.snapshots=[]".into(),
        "--out".into(),
        out.display().to_string(),
    ];
    let watcher = publish.then(|| {
        args.extend(["--publish".into(), stream.clone()]);
        let s = stream.clone();
        std::thread::spawn(move || {
            let mut sub = Subscriber::new(&s).expect("subscriber");
            let mut n = 0u64;
            let t0 = Instant::now();
            while t0.elapsed() < Duration::from_secs(600) {
                if let Ok(Some(f)) = sub.next_frame(Duration::from_millis(500)) {
                    n += 1;
                    if f.header().flags & FLAG_LAST != 0 {
                        break;
                    }
                }
            }
            n
        })
    });
    std::thread::sleep(Duration::from_millis(200));
    let o = Command::new(cushion)
        .args(&args)
        .output()
        .expect("cushion runs");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    if let Some(w) = watcher {
        let _ = w.join();
    }
    let s: serde_like::Summary = serde_like::read(&out.join("summary.json"));
    let _ = std::fs::remove_dir_all(&out);
    s.ms_per_step
}

/// The one number the benchmark needs from summary.json, without a JSON dependency.
mod serde_like {
    pub struct Summary {
        pub ms_per_step: f64,
    }
    pub fn read(path: &std::path::Path) -> Summary {
        let text = std::fs::read_to_string(path).expect("summary.json");
        let at = text.find("\"ms_per_step\":").expect("ms_per_step") + "\"ms_per_step\":".len();
        let rest = text[at..].trim_start();
        let end = rest.find([',', '\n']).unwrap_or(rest.len());
        Summary {
            ms_per_step: rest[..end].trim().parse().expect("a number"),
        }
    }
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    println!(
        "| frame | payload | paced 5 ms: latency median / p99 (µs) | flat out: frames/s published, received |"
    );
    println!("|---|---|---|---|");
    for n in [10_000usize, 40_000] {
        let mb = FrameLayout::new(n).len() as f64 * 8.0 / 1e6;
        let (_, got, mut lat) = run(n, 400, Duration::from_millis(5), &format!("paced{n}"));
        let (m, p99) = (median(&mut lat.clone()), percentile(&mut lat, 0.99));
        let (rate, received, _) = run(n, 2000, Duration::ZERO, &format!("flat{n}"));
        println!(
            "| {n} particles | {mb:.1} MB | {m:.0} / {p99:.0} ({got} of 400 received) | {rate:.0}, {received} of 2000 |"
        );
    }
    if let Some(k) = args.iter().position(|a| a == "--cushion") {
        let cushion = &args[k + 1];
        let (mut alone, mut watched) = (Vec::new(), Vec::new());
        for r in 0..5 {
            alone.push(cushion_ms_per_step(cushion, false, 2 * r));
            watched.push(cushion_ms_per_step(cushion, true, 2 * r + 1));
        }
        let (a, w) = (median(&mut alone), median(&mut watched));
        println!(
            "dam-break-1p (1800 particles) to 0.6 s, median of 5: {a:.3} ms/step alone, {w:.3} ms/step publishing every step to a subscriber: {:+.1} %",
            100.0 * (w / a - 1.0)
        );
    }
}
