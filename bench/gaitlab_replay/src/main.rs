//! gaitlab's simulation step on the same work as bench/mujoco/hertz_bench.c: the shipped
//! biped, `sim::Simulation` with its own contact law and PD servo, following a joint CSV
//! (column `t` + the 12 JOINT_NAMES columns; extra columns ignored, a repeated name: the last
//! column wins; linear interpolation, q̇_ref = slope of the current segment, the last row held).
//!
//! Timing: thread CPU time (CLOCK_THREAD_CPUTIME_ID) around the step loop only (interpolation +
//! `Simulation::step`); the world is built before the clock starts; `--runs` runs from the same
//! start, the median is reported. Prints one `bench case=... dt=... law=bristle
//! us_per_step=...` line per case (the format bench/compare.py reads) and a sanity line.
//!
//!     gaitlab-replay-bench --case standing=plan_stand.csv --case walking=plan.csv
//!         [--dt 0.001,0.0005] [--runs 3] [--duration s] [--kp 12 values] [--kd 12 values]
//!         [--engine tree|rapier]
//!         [--E 1e7] [--Cr 0.5] [--vt 0.1] [--mu 0.8] [--kb 5e4] [--cb 300]

use std::process::ExitCode;

use model::{JOINT_NAMES, NUM_JOINTS, RobotModel, Terrain};
use nalgebra::Isometry3;
use sim::{Command, SimConfig, Simulation};

struct Plan {
    t: Vec<f64>,
    q: Vec<[f64; NUM_JOINTS]>,
}

impl Plan {
    fn read(path: &str) -> Result<Plan, String> {
        let text = std::fs::read_to_string(path).map_err(|e| format!("{path}: {e}"))?;
        let mut lines = text.lines();
        let header = lines.next().ok_or(format!("{path}: empty"))?;
        let cols: Vec<&str> = header.split(',').map(str::trim).collect();
        let tcol = cols
            .iter()
            .position(|c| *c == "t")
            .ok_or(format!("{path}: no column t"))?;
        let mut jcol = [0usize; NUM_JOINTS];
        for (j, name) in JOINT_NAMES.iter().enumerate() {
            jcol[j] = cols
                .iter()
                .rposition(|c| c == name)
                .ok_or(format!("{path}: no column {name}"))?;
        }
        let (mut t, mut q) = (Vec::new(), Vec::new());
        for line in lines {
            if line.trim().is_empty() || line.starts_with('#') {
                continue;
            }
            let f: Vec<&str> = line.split(',').collect();
            let num = |c: usize| -> Result<f64, String> {
                f.get(c)
                    .ok_or(format!("{path}: short row"))?
                    .trim()
                    .parse::<f64>()
                    .map_err(|e| format!("{path}: {e}"))
            };
            let ti = num(tcol)?;
            if let Some(&last) = t.last()
                && ti <= last
            {
                return Err(format!("{path}: times not increasing"));
            }
            let mut row = [0.0; NUM_JOINTS];
            for j in 0..NUM_JOINTS {
                row[j] = num(jcol[j])?;
            }
            t.push(ti);
            q.push(row);
        }
        if t.is_empty() {
            return Err(format!("{path}: no rows"));
        }
        Ok(Plan { t, q })
    }

    fn duration(&self) -> f64 {
        *self.t.last().unwrap()
    }

    /// q_ref, q̇_ref at time `t`; `cursor` is a monotone segment index.
    fn sample(
        &self,
        t: f64,
        cursor: &mut usize,
        q: &mut [f64; NUM_JOINTS],
        qd: &mut [f64; NUM_JOINTS],
    ) {
        let n = self.t.len();
        if n == 1 || t <= self.t[0] {
            *q = self.q[0];
            *qd = [0.0; NUM_JOINTS];
            return;
        }
        if t >= self.t[n - 1] {
            *q = self.q[n - 1];
            *qd = [0.0; NUM_JOINTS];
            return;
        }
        let mut i = *cursor;
        while i + 1 < n - 1 && self.t[i + 1] <= t {
            i += 1;
        }
        *cursor = i;
        let h = self.t[i + 1] - self.t[i];
        let a = (t - self.t[i]) / h;
        for j in 0..NUM_JOINTS {
            let (q0, q1) = (self.q[i][j], self.q[i + 1][j]);
            q[j] = q0 + a * (q1 - q0);
            qd[j] = (q1 - q0) / h;
        }
    }
}

fn thread_cpu_s() -> f64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: clock_gettime writes one timespec into the pointer we own.
    unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) };
    ts.tv_sec as f64 + 1e-9 * ts.tv_nsec as f64
}

fn list(s: &str, what: &str) -> Result<Vec<f64>, String> {
    s.split(',')
        .map(|x| x.trim().parse::<f64>().map_err(|e| format!("{what}: {e}")))
        .collect()
}

/// A comma-separated list of exactly one value per joint.
fn joint_list(s: &str, what: &str) -> Result<Vec<f64>, String> {
    let v = list(s, what)?;
    if v.len() != NUM_JOINTS {
        return Err(format!("{what}: {} values, expected {NUM_JOINTS}", v.len()));
    }
    Ok(v)
}

fn run() -> Result<(), String> {
    let model = RobotModel::default_biped();
    let mut base = SimConfig::default_for(&model);
    let mut cases: Vec<(String, String)> = Vec::new();
    let mut dts = vec![0.001];
    let mut runs = 3usize;
    let mut duration: Option<f64> = None;
    let (mut kp, mut kd): (Option<Vec<f64>>, Option<Vec<f64>>) = (None, None);
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        let mut v = || args.next().ok_or(format!("{a} needs a value"));
        match a.as_str() {
            "--case" => {
                let s = v()?;
                let (c, p) = s.split_once('=').ok_or("--case NAME=CSV")?;
                cases.push((c.to_string(), p.to_string()));
            }
            "--dt" => dts = list(&v()?, "--dt")?,
            "--runs" => runs = v()?.parse().map_err(|e| format!("--runs: {e}"))?,
            "--duration" => duration = Some(v()?.parse().map_err(|e| format!("--duration: {e}"))?),
            "--kp" => kp = Some(joint_list(&v()?, "--kp")?),
            "--kd" => kd = Some(joint_list(&v()?, "--kd")?),
            "--E" => base.contact.e_m = v()?.parse().map_err(|e| format!("--E: {e}"))?,
            "--Cr" => base.contact.cr = v()?.parse().map_err(|e| format!("--Cr: {e}"))?,
            "--vt" => base.contact.v_t = v()?.parse().map_err(|e| format!("--vt: {e}"))?,
            "--mu" => base.contact.mu = v()?.parse().map_err(|e| format!("--mu: {e}"))?,
            "--kb" => {
                base.contact.friction.stiffness = v()?.parse().map_err(|e| format!("--kb: {e}"))?
            }
            "--cb" => {
                base.contact.friction.damping = v()?.parse().map_err(|e| format!("--cb: {e}"))?
            }
            "--engine" => {
                base.engine = match v()?.as_str() {
                    "tree" => sim::Engine::Tree,
                    "rapier" => sim::Engine::Rapier,
                    e => return Err(format!("--engine: {e} is not tree or rapier")),
                }
            }
            _ => return Err(format!("unknown option {a}")),
        }
    }
    if cases.is_empty() {
        return Err("need at least one --case NAME=CSV".into());
    }
    let terrain = Terrain::flat();
    for (case, path) in &cases {
        let plan = Plan::read(path)?;
        for &dt in &dts {
            let mut cfg = base.clone();
            cfg.dt = dt;
            cfg.gains = sim::ServoGains::default_for(&model, dt);
            if let Some(k) = &kp {
                cfg.gains.kp.copy_from_slice(&k[..NUM_JOINTS]);
            }
            if let Some(k) = &kd {
                cfg.gains.kd.copy_from_slice(&k[..NUM_JOINTS]);
            }
            let nsteps = (duration.unwrap_or(plan.duration()) / dt).round() as usize;
            let mut times = Vec::new();
            let mut last = None;
            for _ in 0..runs {
                let mut s = Simulation::new(
                    &model,
                    &terrain,
                    cfg.clone(),
                    Isometry3::identity(),
                    &plan.q[0],
                )
                .map_err(|e| e.to_string())?;
                let (mut q, mut qd) = ([0.0; NUM_JOINTS], [0.0; NUM_JOINTS]);
                let mut cursor = 0;
                let mut fell = None;
                let c0 = thread_cpu_s();
                let mut done = 0usize;
                for k in 0..nsteps {
                    plan.sample(k as f64 * dt, &mut cursor, &mut q, &mut qd);
                    if let Err(e) = s.step(Command::Servo {
                        q: &q,
                        qd: &qd,
                        tau_ff: None,
                    }) {
                        fell = Some(e.to_string());
                        break;
                    }
                    done += 1;
                }
                let c1 = thread_cpu_s();
                times.push(1e6 * (c1 - c0) / done.max(1) as f64);
                last = Some((s, fell, done));
            }
            let mut sorted = times.clone();
            sorted.sort_by(f64::total_cmp);
            let med = sorted[sorted.len() / 2];
            println!(
                "bench case={case} dt={dt} law=bristle us_per_step={med:.3} runs={} rtf={:.1}",
                times
                    .iter()
                    .map(|x| format!("{x:.3}"))
                    .collect::<Vec<_>>()
                    .join("/"),
                dt / (med * 1e-6)
            );
            if let Some((s, fell, done)) = last {
                let st = s.state();
                let p = st.world_from_trunk.translation.vector;
                let (solves, its) = s.world().implicit_stats();
                println!(
                    "  sanity {case} dt={dt}: {done}/{nsteps} steps{}, trunk end ({:+.4}, {:+.4}, {:.4}) m, {:.2} Newton its/solve",
                    fell.map(|e| format!(" (stopped: {e})")).unwrap_or_default(),
                    p.x,
                    p.y,
                    p.z,
                    if solves > 0 {
                        its as f64 / solves as f64
                    } else {
                        0.0
                    }
                );
            }
        }
    }
    Ok(())
}

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("gaitlab-replay-bench: {e}");
            ExitCode::from(2)
        }
    }
}
