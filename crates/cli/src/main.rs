//! `gaitlab`: plan biped walking patterns (Huang et al. 2001) and prove them in simulation.
//!
//! A thin front end: argument parsing, then a call into the harness; errors are mapped to
//! exit codes (0 success, 2 bad input, 1 a run that started and then failed).

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

#[derive(Debug, Parser)]
#[command(name = "gaitlab", version, about = "Plan biped walking patterns (Huang et al. 2001) and prove them in a dynamic simulation")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Print a summary of the robot model (default: the shipped Table I biped).
    Model {
        /// URDF file to read instead of the shipped one.
        urdf: Option<PathBuf>,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(2)
        }
    }
}

fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Model { urdf } => {
            let m = match urdf {
                Some(p) => model::RobotModel::from_urdf_file(p)?,
                None => model::RobotModel::default_biped(),
            };
            print!("{}", harness::model_summary(&m));
            Ok(())
        }
    }
}
