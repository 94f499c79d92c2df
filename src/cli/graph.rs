//! `reel graph`.

use super::{CliError, CmdResult};

#[derive(Debug, clap::Args)]
pub struct GraphArgs {}

pub fn run(_args: GraphArgs) -> CmdResult {
    Err(CliError::msg("`reel graph` is being built"))
}
