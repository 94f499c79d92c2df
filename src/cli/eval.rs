//! `reel eval …`: evaluations against datasets (owned by the perception work).

use super::{CliError, CmdResult};

#[derive(Debug, clap::Subcommand)]
pub enum EvalCommand {
    /// Thread reconstruction against the published dataset.
    Reconstruct {},
}

pub fn run(_cmd: EvalCommand) -> CmdResult {
    Err(CliError::msg("`reel eval` is being built"))
}
