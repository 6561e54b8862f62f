//! `gaitlab`: plan biped walking patterns (Huang et al. 2001) and prove them in simulation.
//!
//! A thin front end: argument parsing, then a call into the harness; errors are mapped to
//! exit codes (0 success, 2 bad input — nothing written, 1 a run that started and then failed
//! — its log is valid).

use std::io::IsTerminal;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};

/// `print!` to stdout that does not panic when the reader has gone (`gaitlab plan | head`):
/// a closed pipe ends the output, the command's own outcome and exit code stand.
macro_rules! out {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let _ = write!(std::io::stdout(), $($t)*);
    }};
}

/// `println!` that does not panic on a closed pipe (see [`out!`]).
macro_rules! outln {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stdout(), $($t)*);
    }};
}

use clap::{Args, Parser, Subcommand, ValueEnum};
use harness::{HarnessError, LoadedScenario, RunOptions};

#[derive(Debug, Parser)]
#[command(
    name = "gaitlab",
    version,
    about = "Plan biped walking patterns (Huang et al. 2001) and prove them in a dynamic simulation"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Plan and simulate a scenario (default: the built-in Fig. 5 level-ground walk) and write
    /// its MCAP log and summary.
    Run {
        /// Scenario file (`scenarios/*.toml`); omitted: the built-in default.
        scenario: Option<PathBuf>,
        /// MCAP log to write.
        #[arg(short, long, default_value = "run.mcap")]
        output: PathBuf,
        /// summary.json to write.
        #[arg(long, default_value = "summary.json")]
        summary: PathBuf,
        /// Simulated time, s (default: the plan's duration plus the scenario's settle time).
        #[arg(long, allow_hyphen_values = true)]
        duration: Option<f64>,
        /// Log every simulator step (dt, 0.5 ms by default) instead of every control tick
        /// (1 ms): for checking the physics step by step (docs/logging.md).
        #[arg(long)]
        every_step: bool,
        /// Override a scenario key, checked like the file: `--set gait.h_ao=0.2` (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
    },
    /// Plan a scenario and write the walking pattern as CSV (and plots).
    Plan {
        /// Scenario file; omitted: the built-in default.
        scenario: Option<PathBuf>,
        /// CSV to write.
        #[arg(short, long, default_value = "plan.csv")]
        output: PathBuf,
        /// Folder for SVG plots in the style of the paper's Fig. 5(b)–(e).
        #[arg(long)]
        plot: Option<PathBuf>,
        /// Rate of the CSV rows, Hz.
        #[arg(long, default_value_t = 1000.0, allow_hyphen_values = true)]
        rate: f64,
        /// Override a scenario key, checked like the file: `--set gait.h_ao=0.2` (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
    },
    /// Run a parameter study (actuator sizing): a base scenario and a grid over its keys.
    Sweep(SweepArgs),
    /// Search the walking pattern that needs the smallest actuators (docs/optimize.md):
    /// CMA-ES over the problem's scenario keys, every evaluation kept in DIR/evals (a rerun
    /// resumes), the optimum beside the base pattern in DIR/report.md, the Pareto front of
    /// knee peak torque against planned margin in DIR/pareto.csv and .svg.
    Optimize {
        /// Problem file (`scenarios/optimize/*.toml`).
        problem: PathBuf,
        /// Output folder.
        #[arg(short, long, default_value = "optimize-out")]
        output: PathBuf,
    },
    /// Check a paper's claims (`scenarios/claims/*.toml`) on one fixed metric set: every
    /// study run under every variant into DIR/runs (resumable), the table of verdicts and
    /// their numbers in DIR/claims.md, .csv and .json.
    Claims {
        /// Claims file (`scenarios/claims/huang2001.toml`).
        file: PathBuf,
        /// Output folder.
        #[arg(short, long, default_value = "claims-out")]
        output: PathBuf,
        /// Worker threads (default: all cores).
        #[arg(short, long, allow_hyphen_values = true)]
        jobs: Option<i64>,
    },
    /// Time the planner, the default walk and the paper's three studies on this machine.
    Bench {
        /// Folder of the three study sweep files (default: the studies built into the binary,
        /// the same as `scenarios/sweeps`).
        #[arg(long)]
        studies: Option<PathBuf>,
        /// Scratch folder for the outputs.
        #[arg(long, default_value = "target/bench-out")]
        scratch: PathBuf,
        /// Worker threads for the studies (default: all cores).
        #[arg(short, long, allow_hyphen_values = true)]
        jobs: Option<i64>,
        /// Repetitions of each timing (the median is reported).
        #[arg(long, default_value_t = 3, allow_hyphen_values = true)]
        repeats: i64,
        /// Time only these parts (repeatable; default: all three).
        #[arg(long, value_enum)]
        only: Vec<BenchOnly>,
    },
    /// Scenario files.
    Scenario {
        /// Print the built-in default scenario as commented TOML.
        #[arg(long)]
        print_default: bool,
    },
    /// Print a summary of the robot model (default: the shipped Table I biped).
    Model {
        /// URDF file to read instead of the shipped one.
        urdf: Option<PathBuf>,
    },
}

#[derive(Debug, Args)]
#[command(args_conflicts_with_subcommands = true)]
struct SweepArgs {
    #[command(subcommand)]
    command: Option<SweepCommand>,
    /// Sweep file (`scenarios/sweeps/*.toml`).
    file: Option<PathBuf>,
    /// Output folder.
    #[arg(short, long, default_value = "sweep-out")]
    output: PathBuf,
    /// Run only every N-th case from I (`I/N`, 0 <= I < N), for job arrays; join with `merge`.
    #[arg(long, allow_hyphen_values = true)]
    shard: Option<String>,
    /// Worker threads (default: all cores).
    #[arg(short, long, allow_hyphen_values = true)]
    jobs: Option<i64>,
}

/// A part of `gaitlab bench`.
#[derive(Debug, Clone, Copy, ValueEnum)]
enum BenchOnly {
    /// The default plan with the hip search.
    Plan,
    /// The default walk without and with the log.
    Walk,
    /// The paper's three actuator studies.
    Studies,
    /// `gaitlab optimize` on its default problem (500 evaluations; only when asked for).
    Optimize,
}

impl BenchOnly {
    /// The harness's part, for the plan and the walk; the studies and the optimizer are timed
    /// by the study crate.
    fn part(self) -> Option<harness::BenchPart> {
        match self {
            BenchOnly::Plan => Some(harness::BenchPart::Plan),
            BenchOnly::Walk => Some(harness::BenchPart::Walk),
            BenchOnly::Studies | BenchOnly::Optimize => None,
        }
    }
}

#[derive(Debug, Subcommand)]
enum SweepCommand {
    /// Join the output folders of several shards into one.
    Merge {
        /// Shard output folders.
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// Merged output folder.
        #[arg(short, long, default_value = "sweep-out")]
        output: PathBuf,
    },
}

fn main() -> ExitCode {
    // The planner's threads start while the arguments, the scenario and the URDF are read.
    planner::warm_threads();
    let cli = Cli::parse();
    match run(cli) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(e.exit_code())
        }
    }
}

/// Set by Ctrl-C / SIGTERM: a run stops stepping and finalises its log, a sweep starts no
/// new case.
static STOP: AtomicBool = AtomicBool::new(false);

/// Most worker threads `--jobs` takes.
const MAX_JOBS: i64 = 1024;

/// `--jobs N` checked: 1 to [`MAX_JOBS`]; omitted: every core.
fn jobs_arg(jobs: Option<i64>) -> Result<usize, HarnessError> {
    match jobs {
        None => Ok(std::thread::available_parallelism().map_or(1, |n| n.get())),
        Some(j) if (1..=MAX_JOBS).contains(&j) => Ok(j as usize),
        Some(j) => Err(HarnessError::input(format!(
            "--jobs {j}: allowed 1 to {MAX_JOBS} worker threads"
        ))),
    }
}

fn load(path: &Option<PathBuf>) -> Result<LoadedScenario, HarnessError> {
    match path {
        Some(p) => Ok(LoadedScenario::from_file(p)?),
        None => Ok(LoadedScenario::builtin_default()),
    }
}

fn run(cli: Cli) -> Result<ExitCode, HarnessError> {
    match cli.command {
        Command::Run {
            scenario,
            output,
            summary,
            duration,
            every_step,
            set,
        } => {
            let sc = load(&scenario)?.with_overrides(&set)?;
            if let Some(d) = duration {
                if !(d.is_finite() && d > 0.0) {
                    return Err(HarnessError::input(format!(
                        "--duration {d}: must be a positive number of seconds"
                    )));
                }
            }
            // Ctrl-C / SIGTERM: stop stepping, finalise the log, exit 1.
            let _ = ctrlc::set_handler(|| STOP.store(true, Ordering::Relaxed));
            let tty = std::io::stderr().is_terminal();
            let bar = |t: f64, total: f64| {
                let frac = (t / total).clamp(0.0, 1.0);
                let n = (frac * 40.0) as usize;
                eprint!(
                    "\r[{}{}] {:5.1}% t = {t:6.2} s",
                    "#".repeat(n),
                    " ".repeat(40 - n),
                    frac * 100.0
                );
            };
            let opts = RunOptions {
                mcap: Some(output.clone()),
                summary: Some(summary.clone()),
                duration,
                stop: Some(&STOP),
                progress: if tty { Some(&bar) } else { None },
                series_hz: None,
                log_every_step: every_step,
            };
            let outcome = harness::run(&sc, &opts)?;
            if tty {
                eprintln!();
            }
            for w in &outcome.warnings {
                eprintln!("warning: {w}");
            }
            outln!("{}", outcome.paragraph());
            outln!("Wrote {} and {}.", output.display(), summary.display());
            Ok(if outcome.summary.fell || outcome.interrupted {
                ExitCode::from(1)
            } else {
                ExitCode::SUCCESS
            })
        }
        Command::Plan {
            scenario,
            output,
            plot,
            rate,
            set,
        } => {
            let sc = load(&scenario)?.with_overrides(&set)?;
            let report = harness::plan_to_files(&sc, &output, plot.as_deref(), rate)?;
            outln!("{report}");
            Ok(ExitCode::SUCCESS)
        }
        Command::Sweep(args) => {
            if let Some(SweepCommand::Merge { dirs, output }) = args.command {
                outln!("{}", study::merge(&dirs, &output)?);
                return Ok(ExitCode::SUCCESS);
            }
            let Some(file) = args.file else {
                return Err(HarnessError::input(
                    "gaitlab sweep: name a sweep file, e.g. scenarios/sweeps/fig7_foot_clearance.toml",
                ));
            };
            let sweep = study::Sweep::from_file(&file)?;
            let shard = args.shard.as_deref().map(study::Shard::parse).transpose()?;
            let jobs = jobs_arg(args.jobs)?;
            harness::check_folder(&args.output)?;
            // Ctrl-C / SIGTERM: no new case starts, the running ones stop; exit 1, resumable.
            let _ = ctrlc::set_handler(|| STOP.store(true, Ordering::Relaxed));
            let tty = std::io::stderr().is_terminal();
            let bar = |done: usize, total: usize| eprint!("\r{done}/{total} cases");
            let opts = study::SweepOptions {
                jobs,
                shard,
                progress: if tty { Some(&bar) } else { None },
                stop: Some(&STOP),
            };
            let report = study::run_sweep(&sweep, &args.output, &opts)?;
            if tty {
                eprintln!();
            }
            outln!("{report}");
            Ok(ExitCode::SUCCESS)
        }
        Command::Optimize { problem, output } => {
            let p = study::Problem::from_file(&problem)?;
            harness::check_folder(&output)?;
            let _ = ctrlc::set_handler(|| STOP.store(true, Ordering::Relaxed));
            let tty = std::io::stderr().is_terminal();
            let bar = |done: usize, total: usize, best: f64| {
                eprint!("\r{done}/{total} evaluations, best feasible score {best:.4}   ")
            };
            let opts = study::OptimizeOptions {
                progress: if tty { Some(&bar) } else { None },
                stop: Some(&STOP),
            };
            let o = study::optimize(&p, &output, &opts)?;
            if tty {
                eprintln!();
            }
            out!("{}", study::optimize::report(&p, &o));
            outln!(
                "{} evaluations computed in this run, {} read back from {}/evals.",
                o.simulated,
                o.evaluations.len() - o.simulated.min(o.evaluations.len()),
                output.display()
            );
            outln!(
                "Wrote {}/report.md, evaluations.csv, pareto.csv, pareto.svg.",
                output.display()
            );
            Ok(if o.interrupted {
                ExitCode::from(1)
            } else {
                ExitCode::SUCCESS
            })
        }
        Command::Claims { file, output, jobs } => {
            let claims = study::Claims::from_file(&file)?;
            let jobs = jobs_arg(jobs)?;
            harness::check_folder(&output)?;
            // Ctrl-C / SIGTERM: no new case starts, the running ones stop; exit 1, resumable.
            let _ = ctrlc::set_handler(|| STOP.store(true, Ordering::Relaxed));
            let line = |s: &str| eprintln!("{s}");
            let opts = study::ClaimsOptions {
                jobs,
                progress: Some(&line),
                stop: Some(&STOP),
            };
            let report = study::run_claims(&claims, &output, &opts)?;
            out!("{}", study::claims::markdown(&claims, &report));
            outln!(
                "Wrote {}/claims.md, claims.csv, claims.json; the runs are in {}/runs.",
                output.display(),
                output.display()
            );
            Ok(ExitCode::SUCCESS)
        }
        Command::Bench {
            studies,
            scratch,
            jobs,
            repeats,
            only,
        } => {
            let jobs = jobs_arg(jobs)?;
            let repeats = match usize::try_from(repeats) {
                Ok(r) if (1..=1000).contains(&r) => r,
                _ => {
                    return Err(HarnessError::input(format!(
                        "--repeats {repeats}: allowed 1 to 1000"
                    )));
                }
            };
            let optimize = only.iter().any(|o| matches!(o, BenchOnly::Optimize));
            let time_studies =
                only.is_empty() || only.iter().any(|o| matches!(o, BenchOnly::Studies));
            let parts: Vec<harness::BenchPart> = if only.is_empty() {
                harness::BenchPart::ALL.to_vec()
            } else {
                only.iter().filter_map(|o| o.part()).collect()
            };
            // The study files are read first: a missing or bad one fails before any timing.
            let sweeps = if time_studies {
                Some(study::load_studies(studies.as_deref())?)
            } else {
                None
            };
            let mut table = String::from(harness::BENCH_TABLE_HEADER);
            table += &harness::bench(&scratch, repeats, &parts)?;
            if let Some(sweeps) = sweeps {
                table += &study::bench_studies(sweeps, &scratch, jobs, repeats)?;
            }
            if optimize {
                table += &study::optimize::bench_optimize(&scratch)?;
            }
            out!("{table}");
            Ok(ExitCode::SUCCESS)
        }
        Command::Scenario { print_default } => {
            if print_default {
                out!("{}", harness::DEFAULT_SCENARIO_TOML);
                Ok(ExitCode::SUCCESS)
            } else {
                Err(HarnessError::input(
                    "gaitlab scenario: say what to do, e.g. --print-default",
                ))
            }
        }
        Command::Model { urdf } => {
            let m = match urdf {
                Some(p) => model::RobotModel::from_urdf_file(p)?,
                None => model::RobotModel::default_biped(),
            };
            out!("{}", harness::model_summary(&m));
            Ok(ExitCode::SUCCESS)
        }
    }
}
