//! `reel`: the command line of the reel behaviour-tree engine.
//!
//! Each subcommand lives in its own file under `src/cli/`.

mod cli;

use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    let args = cli::Cli::parse();
    // `reel test` and `reel trials` keep the trees' `log` lines out of their reports unless
    // asked (-v).
    let quiet_logs = matches!(args.command, cli::Command::Test(_) | cli::Command::Trials(_));
    cli::init_logging(args.verbose, quiet_logs);
    match cli::dispatch(args.command) {
        Ok(code) => code,
        Err(err) => {
            eprintln!("{}", cli::render_error(&err));
            ExitCode::from(2)
        }
    }
}
