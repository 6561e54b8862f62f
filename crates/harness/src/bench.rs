//! `gaitlab bench`: wall-clock timings of the planner, the walking simulation and the paper's
//! three actuator studies on this machine. Timings go here, never into tests.

use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;

use crate::error::HarnessError;
use crate::resolve::resolve;
use crate::run::{RunOptions, plan, simulate};
use crate::scenario::LoadedScenario;
use crate::sweep::{BUILTIN_STUDIES, Sweep, SweepOptions, run_sweep};

/// Time this thread has spent on a CPU, s (`/proc/thread-self/schedstat`, Linux; `None`
/// elsewhere). Unlike the wall clock it leaves out the time the thread waited for a CPU, so
/// it shows what the log costs the simulation thread itself: its own work and the slowdown
/// from the writer thread beside it.
fn thread_cpu_s() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    let ns: f64 = s.split_whitespace().next()?.parse().ok()?;
    Some(ns * 1e-9)
}

fn median(mut v: Vec<f64>) -> f64 {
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
    /// The paper's three actuator studies.
    Studies,
}

impl BenchPart {
    /// Every part, in the order they are timed.
    pub const ALL: [BenchPart; 3] = [BenchPart::Plan, BenchPart::Walk, BenchPart::Studies];
}

/// Runs the timings of `parts` and returns a Markdown table.
///
/// `studies_dir` holds the three study files (`fig7_foot_clearance.toml`, …); without it the
/// studies embedded in the binary are run. `scratch` receives their outputs.
pub fn bench(
    studies_dir: Option<&Path>,
    scratch: &Path,
    jobs: usize,
    repeats: usize,
    parts: &[BenchPart],
) -> Result<String, HarnessError> {
    let repeats = repeats.max(1);
    // The studies are read first: a missing or bad file fails before any timing runs.
    let sweeps = BUILTIN_STUDIES
        .iter()
        .map(|(name, _)| match studies_dir {
            Some(dir) => Sweep::from_file(&dir.join(format!("{name}.toml"))),
            None => Sweep::builtin(name),
        })
        .collect::<Result<Vec<_>, _>>()?;
    let sc = LoadedScenario::builtin_default();
    let r = resolve(&sc)?;
    let mut out = String::from("| what | median of runs | figure |\n|---|---|---|\n");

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
    if parts.contains(&BenchPart::Studies) {
        studies(&mut out, sweeps, scratch, jobs, repeats)?;
    }
    Ok(out)
}

/// The default walk without and with the log, alternating.
fn walk(
    out: &mut String,
    sc: &LoadedScenario,
    r: &crate::resolve::Resolved,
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

/// The three studies, each `repeats` times.
fn studies(
    out: &mut String,
    sweeps: Vec<Sweep>,
    scratch: &Path,
    jobs: usize,
    repeats: usize,
) -> Result<(), HarnessError> {
    let mut total = 0.0;
    for ((name, _), sweep) in BUILTIN_STUDIES.iter().zip(sweeps) {
        let mut ts = Vec::new();
        for _ in 0..repeats {
            let t0 = Instant::now();
            run_sweep(
                &sweep,
                &scratch.join(name),
                &SweepOptions {
                    stop: None,
                    jobs,
                    shard: None,
                    progress: None,
                },
            )?;
            ts.push(t0.elapsed().as_secs_f64());
        }
        let t = median(ts);
        total += t;
        let _ = writeln!(
            out,
            "| study {name} ({} cases, {jobs} threads) | {repeats} | {t:.2} s wall |",
            sweep.cases.len()
        );
    }
    let _ = writeln!(
        out,
        "| the three studies together | {repeats} | {total:.2} s wall |"
    );
    Ok(())
}
