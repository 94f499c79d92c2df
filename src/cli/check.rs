//! `reel check`.

use super::{CliError, CmdResult};

#[derive(Debug, clap::Args)]
pub struct CheckArgs {}

pub fn run(_args: CheckArgs) -> CmdResult {
    Err(CliError::msg("`reel check` is being built"))
}
