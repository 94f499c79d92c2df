//! `reel schema`: a JSON Schema of the tree format built from the node registry (built-ins
//! and skills), for editor completion.

use std::process::ExitCode;

use super::{CliError, CmdResult};

#[derive(Debug, clap::Args)]
pub struct SchemaArgs {
    /// Write to this file instead of stdout.
    #[arg(long, short)]
    pub out: Option<std::path::PathBuf>,
}

pub fn run(args: SchemaArgs) -> CmdResult {
    let schema = reel_engine::schema::json_schema(&super::registry());
    let text = serde_json::to_string_pretty(&schema).map_err(|e| CliError::msg(e.to_string()))?;
    match args.out {
        Some(p) => std::fs::write(&p, text + "\n").map_err(|source| CliError::Write { path: p.display().to_string(), source })?,
        None => println!("{text}"),
    }
    Ok(ExitCode::SUCCESS)
}
