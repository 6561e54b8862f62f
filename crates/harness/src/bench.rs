//! `gaitlab bench`: wall-clock timings of the planner and the walking simulation on this
//! machine (the studies' and the optimizer's timings are `study::bench`). Timings go here,
//! never into tests.

use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;

use crate::error::HarnessError;
use crate::run::{RunOptions, plan, simulate};
use scenario::LoadedScenario;
use scenario::resolve;

/// Time this thread has spent on a CPU, s (`/proc/thread-self/schedstat`, Linux; `None`
/// elsewhere). Unlike the wall clock it leaves out the time the thread waited for a CPU, so
/// it shows what the log costs the simulation thread itself: its own work and the slowdown
/// from the writer thread beside it.
fn thread_cpu_s() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    let ns: f64 = s.split_whitespace().next()?.parse().ok()?;
    Some(ns * 1e-9)
}

/// The median of `v` (the upper one of an even count); `v` must not be empty.
pub fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// What `gaitlab bench` times.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BenchPart {
    /// The default plan with the hip search.
    Plan,
    /// The default walk simulated without and with the MCAP log.
    Walk,
}

impl BenchPart {
    /// Every part, in the order they are timed.
    pub const ALL: [BenchPart; 2] = [BenchPart::Plan, BenchPart::Walk];
}

/// The header of `gaitlab bench`'s Markdown table; [`bench()`] and the studies' timings write
/// its rows.
pub const BENCH_TABLE_HEADER: &str = "| what | median of runs | figure |\n|---|---|---|\n";

/// Runs the timings of `parts` and returns their rows of the Markdown table
/// ([`BENCH_TABLE_HEADER`]). `scratch` receives the timed log.
pub fn bench(scratch: &Path, repeats: usize, parts: &[BenchPart]) -> Result<String, HarnessError> {
    let repeats = repeats.max(1);
    let sc = LoadedScenario::builtin_default();
    let r = resolve(&sc)?;
    let mut out = String::new();

    let mut plan_times = Vec::new();
    let mut pattern = None;
    // The walk needs a plan; timed only when asked for.
    let plans = if parts.contains(&BenchPart::Plan) {
        repeats.max(5)
    } else if parts.contains(&BenchPart::Walk) {
        1
    } else {
        0
    };
    for _ in 0..plans {
        let t0 = Instant::now();
        pattern = Some(plan(&sc, &r)?);
        plan_times.push(t0.elapsed().as_secs_f64());
    }
    if parts.contains(&BenchPart::Plan) {
        let _ = writeln!(
            out,
            "| default plan with the hip search (10 steps) | {plans} | {:.2} ms |",
            1e3 * median(plan_times)
        );
    }
    if let (Some(pattern), true) = (&pattern, parts.contains(&BenchPart::Walk)) {
        walk(&mut out, &sc, &r, pattern, scratch, repeats)?;
    }
    Ok(out)
}

/// The default walk without and with the log, alternating.
fn walk(
    out: &mut String,
    sc: &LoadedScenario,
    r: &scenario::Resolved,
    pattern: &planner::WalkingPattern,
    scratch: &Path,
    repeats: usize,
) -> Result<(), HarnessError> {
    // The runs without and with the log alternate, so that a change of the machine's speed
    // during the benchmark (a shared host) falls on both alike; the log's overhead is the
    // median of the pairs' ratios.
    let mut sim_times = Vec::new();
    let mut log_times = Vec::new();
    let mut overheads = Vec::new();
    let mut cpu_overheads = Vec::new();
    let mut sim_dur = 0.0;
    let mut steps = 0.0;
    for _ in 0..repeats {
        let (t0, c0) = (Instant::now(), thread_cpu_s());
        let o = simulate(sc, r, pattern, &RunOptions::default())?;
        let (bare, bare_cpu) = (t0.elapsed().as_secs_f64(), thread_cpu_s());
        sim_dur = o.summary.duration_s;
        steps = (sim_dur / r.sim.dt).round();
        let (t0, c1) = (Instant::now(), thread_cpu_s());
        simulate(
            sc,
            r,
            pattern,
            &RunOptions {
                mcap: Some(scratch.join("bench.mcap")),
                ..RunOptions::default()
            },
        )?;
        let (logged, logged_cpu) = (t0.elapsed().as_secs_f64(), thread_cpu_s());
        if let (Some(c0), Some(b), Some(c1), Some(l)) = (c0, bare_cpu, c1, logged_cpu) {
            cpu_overheads.push((l - c1) / (b - c0) - 1.0);
        }
        sim_times.push(bare);
        log_times.push(logged);
        overheads.push(logged / bare - 1.0);
    }
    let t = median(sim_times);
    let _ = writeln!(
        out,
        "| default walk simulated, no log ({sim_dur:.2} s of sim, {steps} steps) | {repeats} | {:.3} s wall, {:.1} µs/step, real-time factor {:.1} |",
        t,
        1e6 * t / steps.max(1.0),
        sim_dur / t
    );
    let tl = median(log_times);
    let _ = writeln!(
        out,
        "| default walk simulated with the MCAP log | {repeats} | {tl:.3} s wall, real-time factor {:.1} |",
        sim_dur / tl
    );
    let _ = writeln!(
        out,
        "| the log's overhead (runs without and with it alternating; median of the pairs) | {repeats} | {:+.1} % |",
        100.0 * median(overheads)
    );
    if cpu_overheads.len() == repeats {
        let _ = writeln!(
            out,
            "| the log's overhead on the simulation thread's CPU time (same pairs) | {repeats} | {:+.1} % |",
            100.0 * median(cpu_overheads)
        );
    }

    Ok(())
}
