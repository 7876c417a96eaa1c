//! [`Progress`]: how a long bake tells its caller how far it has come, and hears it ask to
//! stop. The library never prints; a caller that wants a bar or a Ctrl-C (the Python module)
//! gives its [`crate::Baker`] a hook, which the passes call as each unit of work is submitted:
//! each tile of the core bake, each AO slice, each batch of the height solve's iterations.

use crate::error::{Error, Result};

/// How far a pass has come: `done` of `total` units of `pass` (`"bake"`, `"ao"`,
/// `"curvature"`, `"height"`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Step {
    /// The pass.
    pub pass: &'static str,
    /// Units submitted so far.
    pub done: u64,
    /// Units in all.
    pub total: u64,
}

/// A caller's hook: hears each [`Step`], and returns `false` to stop the bake, which then
/// fails with [`Error::Interrupted`] and writes nothing.
pub type Progress = Box<dyn FnMut(Step) -> bool + Send>;

/// Tells `hook` (where there is one) of `done` of `total` units of `pass`; the caller's stop
/// as an error.
pub(in crate::bake) fn report(hook: &mut Option<Progress>, pass: &'static str, done: u64, total: u64) -> Result<()> {
    let Some(hear) = hook else { return Ok(()) };
    if hear(Step { pass, done, total }) {
        return Ok(());
    }
    Err(Error::Interrupted(format!("the {pass} stopped at its caller's request ({done} of {total}); nothing was written")))
}
