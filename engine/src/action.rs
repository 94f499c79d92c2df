//! Leaves: asynchronous, haltable actions and synchronous conditions.
//!
//! An [`Action`] starts a future when first ticked; the engine polls it in place whenever its
//! waker fires (no busy loop) and reports `Running` until it resolves. Halting drops the future
//! (tokio cancellation) and then awaits the action's cleanup future, bounded by a deadline,
//! while the action keeps its resources, so nothing else commands the same arm until the cleanup
//! (stop at the current setpoint, open the jaw) is done. A [`Condition`] is a cheap synchronous
//! check.

use std::future::Future;
use std::pin::Pin;

use crate::error::ActionError;
use crate::ports::Ports;
use crate::status::Status;

/// The work of an action; resolves to `Success` or `Failure`.
pub type ActionFuture = Pin<Box<dyn Future<Output = Result<Status, ActionError>> + Send>>;
/// The cleanup of a halted action.
pub type HaltFuture = Pin<Box<dyn Future<Output = ()> + Send>>;

/// An asynchronous leaf.
pub trait Action: Send + 'static {
    /// Reads inputs and returns the future doing the work. Keep a clone of `ports` in the future
    /// to write outputs while running.
    fn start(&mut self, ports: Ports) -> ActionFuture;

    /// Cleanup after the work future was dropped by a halt. Default: none.
    fn halt(&mut self) -> Option<HaltFuture> {
        None
    }
}

/// A synchronous leaf: `Ok(true)` is success, `Ok(false)` failure.
pub trait Condition: Send + 'static {
    fn check(&mut self, ports: &Ports) -> Result<bool, ActionError>;
}

impl<F> Condition for F
where
    F: FnMut(&Ports) -> Result<bool, ActionError> + Send + 'static,
{
    fn check(&mut self, ports: &Ports) -> Result<bool, ActionError> {
        self(ports)
    }
}

/// An action made of two closures: the work, and an optional cleanup.
pub struct FnAction<W, H> {
    work: W,
    cleanup: Option<H>,
}

impl<W, Fut> FnAction<W, fn() -> HaltFuture>
where
    W: FnMut(Ports) -> Fut + Send + 'static,
    Fut: Future<Output = Result<Status, ActionError>> + Send + 'static,
{
    /// An action without cleanup.
    pub fn new(work: W) -> Self {
        FnAction { work, cleanup: None }
    }
}

impl<W, H, Fut, HFut> FnAction<W, H>
where
    W: FnMut(Ports) -> Fut + Send + 'static,
    Fut: Future<Output = Result<Status, ActionError>> + Send + 'static,
    H: FnMut() -> HFut + Send + 'static,
    HFut: Future<Output = ()> + Send + 'static,
{
    /// An action with a cleanup run after a halt.
    pub fn with_cleanup(work: W, cleanup: H) -> Self {
        FnAction { work, cleanup: Some(cleanup) }
    }
}

impl<W, H, Fut, HFut> Action for FnAction<W, H>
where
    W: FnMut(Ports) -> Fut + Send + 'static,
    Fut: Future<Output = Result<Status, ActionError>> + Send + 'static,
    H: FnMut() -> HFut + Send + 'static,
    HFut: Future<Output = ()> + Send + 'static,
{
    fn start(&mut self, ports: Ports) -> ActionFuture {
        Box::pin((self.work)(ports))
    }
    fn halt(&mut self) -> Option<HaltFuture> {
        self.cleanup.as_mut().map(|c| Box::pin(c()) as HaltFuture)
    }
}
