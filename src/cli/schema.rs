//! `reel schema`.

use super::{CliError, CmdResult};

#[derive(Debug, clap::Args)]
pub struct SchemaArgs {}

pub fn run(_args: SchemaArgs) -> CmdResult {
    Err(CliError::msg("`reel schema` is being built"))
}
