//! Prints, for this machine: the slowdown of three kinds of work when a second copy runs on the
//! other vCPU, the delay before a newly spawned thread runs, the round trip of a message to a
//! thread that waits in `recv` after an idle gap, and how soon such a thread runs when woken
//! while its waker keeps working. Medians of repeated trials.

use std::hint::black_box;
use std::sync::mpsc::channel;
use std::time::{Duration, Instant};

/// Throughput-bound integer work: eight independent multiply-add chains.
fn alu(n: u64) -> u64 {
    let mut a = [1u64, 2, 3, 4, 5, 6, 7, 8];
    for i in 0..n {
        for (k, x) in a.iter_mut().enumerate() {
            *x = x
                .wrapping_mul(6364136223846793005)
                .wrapping_add(i ^ k as u64);
        }
    }
    a.iter().fold(0, |x, y| x ^ y)
}

/// Latency-bound floating point work: one chain of `sin`.
fn chain(n: u64) -> f64 {
    let mut x = 1.0f64;
    for i in 0..n {
        x = (x * 1.0000001 + (i as f64) * 1e-9).sin() + 1.0;
    }
    x
}

/// Memory-bound work: a strided sum over 64 MiB.
fn stream(v: &[u64], rounds: usize) -> u64 {
    let mut s = 0u64;
    for r in 0..rounds {
        for x in v.iter().step_by(8) {
            s = s.wrapping_add(x ^ r as u64);
        }
    }
    s
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Milliseconds of `f` alone and with a second copy on another thread, median of 5 each.
fn alone_and_beside(f: &(dyn Fn() -> u64 + Sync)) -> (f64, f64) {
    let (mut one, mut two) = (Vec::new(), Vec::new());
    for _ in 0..5 {
        let t = Instant::now();
        black_box(f());
        one.push(t.elapsed().as_secs_f64() * 1e3);
        let t = Instant::now();
        std::thread::scope(|s| {
            let h = s.spawn(|| black_box(f()));
            black_box(f());
            h.join().expect("probe thread");
        });
        two.push(t.elapsed().as_secs_f64() * 1e3);
    }
    (median(one), median(two))
}

fn main() {
    let v: Vec<u64> = (0..(8u64 << 20)).collect();
    let work: [(&str, Box<dyn Fn() -> u64 + Sync>); 3] = [
        (
            "integer multiply-add, 8 chains",
            Box::new(|| alu(40_000_000)),
        ),
        ("one chain of sin", Box::new(|| chain(5_000_000).to_bits())),
        ("strided sum over 64 MiB", Box::new(|| stream(&v, 10))),
    ];
    println!("| work | alone | with a copy on the other vCPU | slowdown |");
    println!("|---|---:|---:|---:|");
    for (name, f) in &work {
        let (one, two) = alone_and_beside(f.as_ref());
        println!(
            "| {name} | {one:.1} ms | {two:.1} ms | {:+.0} % |",
            100.0 * (two / one - 1.0)
        );
    }

    // A spawned thread's start: the time from `spawn` to its first instruction, while the
    // spawning thread keeps working (as the planner's main thread does), after an idle gap.
    let mut starts = Vec::new();
    for _ in 0..50 {
        std::thread::sleep(Duration::from_millis(5));
        let t0 = Instant::now();
        std::thread::scope(|s| {
            let h = s.spawn(move || t0.elapsed().as_secs_f64() * 1e6);
            black_box(alu(2_000_000));
            starts.push(h.join().expect("probe thread"));
        });
    }
    starts.sort_by(f64::total_cmp);
    println!(
        "\nspawned thread starts after: median {:.0} µs, 90th percentile {:.0} µs, largest {:.0} µs (50 spawns after 5 ms idle, spawner busy {:.0} µs)",
        starts[25],
        starts[45],
        starts[49],
        {
            let t = Instant::now();
            black_box(alu(2_000_000));
            t.elapsed().as_secs_f64() * 1e6
        }
    );

    // Round trip to a thread blocked in `recv`, after idle gaps of several lengths.
    let (tx, rx) = channel::<u64>();
    let (tx2, rx2) = channel::<u64>();
    let echo = std::thread::spawn(move || {
        for v in rx {
            if tx2.send(v).is_err() {
                break;
            }
        }
    });
    for gap_us in [0u64, 50, 500, 5000] {
        let mut trips = Vec::new();
        for i in 0..200 {
            let t0 = Instant::now();
            while t0.elapsed() < Duration::from_micros(gap_us) {
                std::hint::spin_loop();
            }
            let t = Instant::now();
            tx.send(i).expect("echo thread");
            rx2.recv().expect("echo thread");
            trips.push(t.elapsed().as_secs_f64() * 1e6);
        }
        println!(
            "round trip to a thread in recv after {gap_us} µs of quiet: median {:.1} µs",
            median(trips)
        );
    }
    drop(tx);
    echo.join().expect("echo thread");

    // A thread blocked in `recv` woken while its waker keeps working (as a planner's main thread
    // would hand work to a parked pool thread): the time from `send` to the woken thread running.
    let (wake_tx, wake_rx) = channel::<Instant>();
    let (seen_tx, seen_rx) = channel::<f64>();
    let woken = std::thread::spawn(move || {
        for t in wake_rx {
            if seen_tx.send(t.elapsed().as_secs_f64() * 1e6).is_err() {
                break;
            }
        }
    });
    let mut wakes = Vec::new();
    for _ in 0..50 {
        std::thread::sleep(Duration::from_millis(5));
        wake_tx.send(Instant::now()).expect("woken thread");
        black_box(alu(2_000_000));
        wakes.push(seen_rx.recv().expect("woken thread"));
    }
    drop(wake_tx);
    woken.join().expect("woken thread");
    wakes.sort_by(f64::total_cmp);
    println!(
        "a blocked thread woken while its waker keeps working runs after: median {:.0} µs, 90th percentile {:.0} µs, largest {:.0} µs",
        wakes[25], wakes[45], wakes[49]
    );
}
