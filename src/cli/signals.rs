//! The signals `reel run` answers: SIGINT (Ctrl-C), SIGTERM and SIGHUP all halt the tree,
//! run the cleanups under their deadlines, write the end of the trace and the statistics, and
//! exit with the conventional code (128 + the signal: 130, 143, 129). A second signal, while
//! the cleanups run, exits at once with its own code.
//!
//! The handlers are installed before the backend starts (the simulator settles its scene
//! first), so a signal that early is not lost: the run starts, sees it, and halts at once.

use std::sync::{Arc, OnceLock};

use tokio::signal::unix::{Signal, SignalKind, signal};

/// One of the signals that halt a run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stop {
    Interrupt,
    Terminate,
    Hangup,
}

impl Stop {
    pub fn name(self) -> &'static str {
        match self {
            Stop::Interrupt => "SIGINT",
            Stop::Terminate => "SIGTERM",
            Stop::Hangup => "SIGHUP",
        }
    }

    /// The exit code of a run it stopped: 128 + the signal number.
    pub fn exit_code(self) -> u8 {
        match self {
            Stop::Interrupt => 130,
            Stop::Terminate => 143,
            Stop::Hangup => 129,
        }
    }
}

/// The installed handlers.
pub struct Signals {
    int: Signal,
    term: Signal,
    hup: Signal,
    /// The first signal received, once there is one.
    pub got: Arc<OnceLock<Stop>>,
}

impl Signals {
    /// Installs the handlers (inside a tokio runtime).
    pub fn install() -> std::io::Result<Signals> {
        Ok(Signals { int: signal(SignalKind::interrupt())?, term: signal(SignalKind::terminate())?, hup: signal(SignalKind::hangup())?, got: Arc::default() })
    }

    async fn next(&mut self) -> Stop {
        tokio::select! {
            _ = self.int.recv() => Stop::Interrupt,
            _ = self.term.recv() => Stop::Terminate,
            _ = self.hup.recv() => Stop::Hangup,
        }
    }

    /// The shutdown of a run: completes at the first signal (recorded in [`Signals::got`]);
    /// from then on a second signal exits the process at once.
    pub async fn first(mut self) {
        let stop = self.next().await;
        let _ = self.got.set(stop);
        eprintln!("\n{}: halting the tree (cleanup runs; a second signal aborts)", stop.name());
        tokio::spawn(async move {
            let again = self.next().await;
            eprintln!("{}: aborted during cleanup", again.name());
            std::process::exit(again.exit_code().into());
        });
    }
}
