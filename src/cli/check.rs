//! `reel check FILE...`: load every tree of each file (and what it includes) and report every
//! problem with file:line:col, the source line and "did you mean"; non-zero exit on errors.

use std::path::PathBuf;
use std::process::ExitCode;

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
    // Each file is checked on its own, with what it includes: its `main:`, `blackboard:` and
    // `library:` are its own, as when it is run.
    let registry = super::registry();
    let (mut errors, mut warnings, mut trees) = (0, 0, 0);
    let mut seen = std::collections::HashSet::new();
    for file in &args.files {
        let lib = Library::load_files(&[file]);
        trees += lib.trees.values().filter(|t| Some(t.file) == lib.roots.first().copied()).count();
        let mut diags = reel_engine::check(&lib, &registry, &BuildOptions::default());
        // A file included by several of the checked files reports its problems once.
        diags.retain(|d| seen.insert((d.file.map(|f| lib.sources.location(f, d.span)), d.message.clone())));
        errors += diags.iter().filter(|d| d.severity == Severity::Error).count();
        warnings += diags.iter().filter(|d| d.severity == Severity::Warning).count();
        for d in &diags {
            eprintln!("{}", d.render(&lib.sources));
        }
    }
    if errors + warnings > 0 {
        eprintln!("{errors} error(s), {warnings} warning(s)");
    }
    if errors > 0 || (args.deny_warnings && warnings > 0) {
        return Err(CliError::Rendered(String::new()));
    }
    outln!("ok: {trees} tree(s) in {} file(s){}", args.files.len(), if warnings > 0 { format!(", {warnings} warning(s)") } else { String::new() });
    Ok(ExitCode::SUCCESS)
}
