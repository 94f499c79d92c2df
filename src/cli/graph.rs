//! `reel graph FILE`: the instantiated tree as Graphviz dot, and SVG where `dot` exists.

use std::path::PathBuf;
use std::process::ExitCode;

use reel_engine::{BuildOptions, Library};

use super::{CliError, CmdResult};

#[derive(Debug, clap::Args)]
pub struct GraphArgs {
    /// Tree file.
    pub file: PathBuf,
    /// Tree to draw (default: the file's main tree).
    #[arg(long)]
    pub tree: Option<String>,
    /// Output file: `.dot` writes dot; `.svg` also runs Graphviz. Default: dot on stdout.
    #[arg(long, short)]
    pub out: Option<PathBuf>,
}

pub fn run(args: GraphArgs) -> CmdResult {
    let lib = Library::load_files(&[&args.file]);
    let opts = BuildOptions { tree: args.tree.clone(), ..Default::default() };
    let (tree, _) = reel_engine::build(&lib, &super::registry(), &opts).map_err(|e| CliError::Rendered(e.to_string()))?;
    let dot = reel_engine::graph::to_dot(&tree);
    let Some(out) = args.out else {
        print!("{dot}");
        return Ok(ExitCode::SUCCESS);
    };
    let write = |p: &PathBuf, data: &[u8]| std::fs::write(p, data).map_err(|source| CliError::Write { path: p.display().to_string(), source });
    if out.extension().is_some_and(|e| e == "svg") {
        let dot_path = out.with_extension("dot");
        write(&dot_path, dot.as_bytes())?;
        let status = std::process::Command::new("dot").arg("-Tsvg").arg(&dot_path).arg("-o").arg(&out).status();
        match status {
            Ok(s) if s.success() => eprintln!("wrote {} and {}", dot_path.display(), out.display()),
            Ok(s) => return Err(CliError::msg(format!("`dot` failed ({s}); the dot file is at {}", dot_path.display()))),
            Err(e) => return Err(CliError::msg(format!("Graphviz `dot` not found ({e}); the dot file is at {}", dot_path.display()))),
        }
    } else {
        write(&out, dot.as_bytes())?;
        eprintln!("wrote {}", out.display());
    }
    Ok(ExitCode::SUCCESS)
}
