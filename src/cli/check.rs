//! `reel check FILE...`: load every tree of the files and report every problem with
//! file:line:col, the source line and "did you mean"; non-zero exit on errors.

use std::path::PathBuf;
use std::process::ExitCode;

use reel_engine::diagnostic::render_all;
use reel_engine::{BuildOptions, Library, Severity};

use super::{CliError, CmdResult};

#[derive(Debug, clap::Args)]
pub struct CheckArgs {
    /// Tree files to check.
    #[arg(required = true)]
    pub files: Vec<PathBuf>,
    /// Treat warnings as errors.
    #[arg(long)]
    pub deny_warnings: bool,
}

pub fn run(args: CheckArgs) -> CmdResult {
    let lib = Library::load_files(&args.files);
    let diags = reel_engine::check(&lib, &super::registry(), &BuildOptions::default());
    let errors = diags.iter().filter(|d| d.severity == Severity::Error).count();
    let warnings = diags.len() - errors;
    if !diags.is_empty() {
        eprint!("{}", render_all(&diags, &lib.sources));
    }
    if errors > 0 || (args.deny_warnings && warnings > 0) {
        return Err(CliError::Rendered(String::new()));
    }
    println!("ok: {} tree(s) in {} file(s){}", lib.trees.len(), args.files.len(), if warnings > 0 { format!(", {warnings} warning(s)") } else { String::new() });
    Ok(ExitCode::SUCCESS)
}
