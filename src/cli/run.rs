//! `reel run`.

use super::{CliError, CmdResult};

#[derive(Debug, clap::Args)]
pub struct RunArgs {}

pub fn run(_args: RunArgs) -> CmdResult {
    Err(CliError::msg("`reel run` is being built"))
}
