//! `reel scene …`: simulated scene generation (owned by the simulated-dVRK work).

use super::{CliError, CmdResult};

#[derive(Debug, clap::Subcommand)]
pub enum SceneCommand {
    /// Generate a scene of one of the paper's setups.
    Generate {},
}

pub fn run(_cmd: SceneCommand) -> CmdResult {
    Err(CliError::msg("`reel scene` is being built"))
}
