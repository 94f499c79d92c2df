//! `reel sim …`: the simulated dVRK from the command line (owned by the simulated-dVRK work).

use super::{CliError, CmdResult};

#[derive(Debug, clap::Subcommand)]
pub enum SimCommand {
    /// Render a scene's stereo pair.
    Render {},
}

pub fn run(_cmd: SimCommand) -> CmdResult {
    Err(CliError::msg("`reel sim` is being built"))
}
