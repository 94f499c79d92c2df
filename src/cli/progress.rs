//! Progress of long commands (`reel trials`, `reel eval …`, `reel scene stats`): one bar with its
//! count, elapsed time and ETA, drawn only on a terminal; where stderr is not one, the commands
//! that run for minutes print plain progress lines instead.

use indicatif::{ProgressBar, ProgressStyle};

/// A bar of `total` `unit`s (`trials`, `scenes`, `pairs`) on a terminal; `None` when `quiet`
/// or stderr is not a terminal.
pub fn terminal_bar(total: u64, unit: &str, quiet: bool) -> Option<ProgressBar> {
    (!quiet && std::io::IsTerminal::is_terminal(&std::io::stderr())).then(|| {
        let b = ProgressBar::new(total);
        if let Ok(style) = ProgressStyle::with_template(&format!("{{bar:40}} {{pos}}/{{len}} {unit}, {{elapsed}} elapsed, ETA {{eta}} {{msg}}")) {
            b.set_style(style);
        }
        b
    })
}

/// A bar as [`terminal_bar`], or a hidden one (for commands that print no plain lines).
pub fn bar_or_hidden(total: u64, unit: &str, quiet: bool) -> ProgressBar {
    terminal_bar(total, unit, quiet).unwrap_or_else(ProgressBar::hidden)
}
