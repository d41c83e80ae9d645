use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    camgen::cli::run(camgen::cli::Cli::parse())
}
