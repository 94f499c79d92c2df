//! `reel`: the command line of the reel behaviour-tree engine.
//!
//! Each subcommand lives in its own file under `src/cli/`.

mod cli;

use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    let args = cli::Cli::parse();
    cli::init_logging(args.verbose);
    match cli::dispatch(args.command) {
        Ok(code) => code,
        Err(err) => {
            eprintln!("{}", cli::render_error(&err));
            ExitCode::from(2)
        }
    }
}
