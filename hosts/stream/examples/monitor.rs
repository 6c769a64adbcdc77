//! A live monitor of a running simulation: prints probe values and frame statistics (min/max
//! pressure, mean pressure per phase, kinetic energy, lost frames) as frames arrive.
//!
//! Beside a run: `cargo run --release -p cushion -- run dam-break-1p --publish dam` in one
//! terminal, `cargo run --release -p cushion-stream --example monitor -- dam` in another.
//! Options: `--frames N` (stop after N frames), `--dump FILE` (write every frame's header and
//! pressures as text, for tests), `--wait S` (give up after S seconds without a frame, default
//! 30).

use std::io::Write;
use std::time::{Duration, Instant};

use cushion_stream::{FLAG_FAILED, FLAG_LAST, Subscriber};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let stream = args
        .first()
        .ok_or("usage: monitor STREAM [--frames N] [--dump FILE] [--wait S]")?;
    let opt = |name: &str| {
        args.iter()
            .position(|a| a == name)
            .and_then(|k| args.get(k + 1))
            .cloned()
    };
    let max_frames: Option<u64> = opt("--frames").map(|v| v.parse()).transpose()?;
    let wait = Duration::from_secs_f64(opt("--wait").map_or(Ok(30.0), |v| v.parse())?);
    let mut dump = opt("--dump").map(std::fs::File::create).transpose()?;
    let mut sub = Subscriber::new(stream)?;
    println!("monitor: subscribed to `{stream}`");
    let (mut received, mut last_print, mut last_frame) = (0u64, Instant::now(), Instant::now());
    loop {
        if sub.interrupted() {
            break;
        }
        let Some(frame) = sub.next_frame(Duration::from_millis(200))? else {
            if last_frame.elapsed() > wait {
                println!(
                    "monitor: no frame for {:.0} s, stopping",
                    wait.as_secs_f64()
                );
                break;
            }
            continue;
        };
        last_frame = Instant::now();
        received += 1;
        let h = *frame.header();
        if let Some(f) = dump.as_mut() {
            write!(
                f,
                "frame {} step {} t {:e} n {}",
                h.frame, h.step, h.time, h.particles
            )?;
            for p in frame.pressure() {
                write!(f, " {p:e}")?;
            }
            writeln!(f)?;
        }
        let last = h.flags & FLAG_LAST != 0;
        if last_print.elapsed() > Duration::from_millis(500) || last || received == 1 {
            last_print = Instant::now();
            let p = frame.pressure();
            let (lo, hi) = p
                .iter()
                .fold((f64::MAX, f64::MIN), |(a, b), &x| (a.min(x), b.max(x)));
            let mut sums = [(0.0, 0usize); 4];
            for (&q, &ph) in p.iter().zip(frame.phase()) {
                let k = (ph as usize).min(3);
                sums[k].0 += q;
                sums[k].1 += 1;
            }
            let means: Vec<String> = sums[..(h.phases as usize).clamp(1, 4)]
                .iter()
                .enumerate()
                .map(|(k, (s, n))| format!("phase {k} {:.1} Pa", s / (*n).max(1) as f64))
                .collect();
            let v = frame.velocity();
            let kinetic: f64 = frame
                .mass()
                .iter()
                .enumerate()
                .map(|(i, m)| {
                    0.5 * m * (v[3 * i].powi(2) + v[3 * i + 1].powi(2) + v[3 * i + 2].powi(2))
                })
                .sum();
            println!(
                "frame {} step {} t = {:.4} s: {} particles, p {:.1} … {:.1} Pa, mean {}, kinetic energy {:.4e} J, lost {}",
                h.frame,
                h.step,
                h.time,
                h.particles,
                lo,
                hi,
                means.join(", "),
                kinetic,
                sub.lost()
            );
            if let Some(pv) = sub.latest_probes()? {
                let (names, step, values) = (pv.names, pv.step, pv.values);
                let pairs: Vec<String> = names
                    .iter()
                    .zip(values.iter().skip(1))
                    .map(|(n, v)| format!("{n} = {v:.4e}"))
                    .collect();
                println!("  probes at step {step}: {}", pairs.join(", "));
            }
        }
        if h.flags & FLAG_FAILED != 0 {
            println!(
                "monitor: the run failed at step {} (t = {:.4} s)",
                h.step, h.time
            );
        }
        if last || max_frames.is_some_and(|m| received >= m) {
            break;
        }
    }
    println!("monitor: {received} frames received, {} lost", sub.lost());
    Ok(())
}
