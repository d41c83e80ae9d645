//! The command line: clap definitions and the dispatch to each job.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{Args, Parser, Subcommand};

use crate::params::{GenArgs, ParamError, RealKind};
use crate::simulate;

/// Generates IEC 61131-3 Structured Text and C function blocks that monitor electric-cam servo
/// mechanisms from their torque, and verifies them bit for bit against a native implementation.
#[derive(Debug, Parser)]
#[command(name = "camgen", version, args_conflicts_with_subcommands = true)]
pub struct Cli {
    /// What to do; with none, generate code.
    #[command(subcommand)]
    pub command: Option<Command>,
    /// Generation parameters.
    #[command(flatten)]
    pub generate: GenerateArgs,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run the paper's simulation (SPEC.md section 5) through the native implementation.
    Simulate(SimulateArgs),
}

/// `camgen [parameters] [-o FILE]`.
#[derive(Debug, Args)]
pub struct GenerateArgs {
    /// The generation parameters.
    #[command(flatten)]
    pub params: GenArgs,
    /// Write to this file instead of stdout (atomically: the file appears complete or not at all).
    #[arg(short = 'o', long, value_name = "FILE")]
    pub output: Option<PathBuf>,
}

/// `camgen simulate`.
#[derive(Debug, Args)]
pub struct SimulateArgs {
    /// The paper's simulation: cam of example (1), AR(2) theta = [1.058, 0.81], n = 2, q = 2, D = 4.
    #[arg(long, required = true)]
    pub paper: bool,
    /// Run this one seed.
    #[arg(long, conflicts_with = "seeds", value_name = "K")]
    pub seed: Option<u64>,
    /// Run seeds 0..K and report the median [default 20].
    #[arg(long, value_name = "K", value_parser = clap::value_parser!(u64).range(1..=10_000))]
    pub seeds: Option<u64>,
    /// Float type of the native implementation [default lreal].
    #[arg(long, value_enum, default_value = "lreal")]
    pub real: RealKind,
    /// Initial covariance psi (default as for generation).
    #[arg(long, value_name = "PSI")]
    pub psi: Option<f64>,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// A failure the user can act on: exit code 2 and one line on stderr.
#[derive(Debug)]
pub struct UsageError(pub String);

impl From<ParamError> for UsageError {
    fn from(e: ParamError) -> Self {
        UsageError(e.to_string())
    }
}

/// Runs the parsed command line.
pub fn run(cli: Cli) -> ExitCode {
    let result = match cli.command {
        Some(Command::Simulate(a)) => simulate::run_paper(&a),
        None => Err(UsageError(
            "code generation is not available yet; try `camgen simulate --paper`".into(),
        )),
    };
    match result {
        Ok(text) => {
            let mut out = std::io::stdout().lock();
            if out
                .write_all(text.as_bytes())
                .and_then(|_| out.flush())
                .is_err()
            {
                return ExitCode::from(1);
            }
            ExitCode::SUCCESS
        }
        Err(UsageError(msg)) => {
            eprintln!("camgen: error: {msg}");
            ExitCode::from(2)
        }
    }
}

/// Writes `text` to `path` atomically: a temporary file beside it, then a rename.
pub fn write_atomic(path: &Path, text: &[u8]) -> Result<(), UsageError> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    if !dir.is_dir() {
        return Err(UsageError(format!(
            "-o {}: the directory {} does not exist",
            path.display(),
            dir.display()
        )));
    }
    let name = path
        .file_name()
        .ok_or_else(|| UsageError(format!("-o {}: not a file name", path.display())))?;
    let tmp = dir.join(format!(".{}.camgen-tmp", name.to_string_lossy()));
    let result = std::fs::write(&tmp, text).and_then(|_| std::fs::rename(&tmp, path));
    if let Err(e) = result {
        let _ = std::fs::remove_file(&tmp);
        return Err(UsageError(format!("-o {}: {e}", path.display())));
    }
    Ok(())
}
