//! What the tick loop steps: the [`Physics`] trait.
//!
//! Owns only that boundary: a `Copy` input read from the input mailbox, a step of `dt` at the
//! tick's time, a `Copy` output published after it. It must not know of the plant, CAN,
//! codecs or mailboxes: the plant node's core (`PlantCore`, above this layer) implements it, and
//! `rt::schedule` calls [`Physics::step`].

use crate::time::MonoTime;

/// Something stepped once per tick with the latest input.
pub trait Physics: Send {
    /// What the I/O side writes (a fixed-size `Copy` value).
    type Input: Copy + Send + 'static;
    /// What the I/O side reads after each tick.
    type Output: Copy + Send + 'static;

    /// Advances by `dt` [s] with `input` held over the step; `now` is the tick's time on the
    /// loop's clock (`CLOCK_MONOTONIC` in real time, the deadline in virtual time), the clock
    /// that stamped the inputs.
    fn step(&mut self, input: &Self::Input, now: MonoTime, dt: f64);

    /// The output after the last step.
    fn output(&self) -> Self::Output;
}
