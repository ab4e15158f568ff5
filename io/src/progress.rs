//! How a long export or save tells its caller how far it is, and how the caller stops it.

use crate::error::IoError;

/// A progress callback: told the stage (a short lower-case phrase such as "viewer atlas")
/// and the fraction of it done (0 to 1); returning `false` stops the operation, which then
/// fails with [`IoError::Cancelled`].
pub struct Progress<'a> {
    report: Box<Report<'a>>,
    cancelled: bool,
}

/// The callback: (stage, fraction) -> go on.
type Report<'a> = dyn FnMut(&str, f64) -> bool + 'a;

impl<'a> Progress<'a> {
    /// Reports to `report`.
    pub fn new(report: impl FnMut(&str, f64) -> bool + 'a) -> Self {
        Self { report: Box::new(report), cancelled: false }
    }

    /// Reports to nobody and never stops.
    pub fn none() -> Self {
        Self::new(|_, _| true)
    }

    /// Reports `fraction` of `stage`; [`IoError::Cancelled`] when the callback says stop.
    pub fn at(&mut self, stage: &str, fraction: f64) -> Result<(), IoError> {
        if self.keep_going(stage, fraction) { Ok(()) } else { Err(IoError::Cancelled) }
    }

    /// Reports `fraction` of `stage`; `false` once the callback has said stop (for the
    /// core's callbacks, which return whether to go on).
    pub fn keep_going(&mut self, stage: &str, fraction: f64) -> bool {
        if !self.cancelled && !(self.report)(stage, fraction.clamp(0.0, 1.0)) {
            self.cancelled = true;
        }
        !self.cancelled
    }
}

impl std::fmt::Debug for Progress<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Progress").field("cancelled", &self.cancelled).finish_non_exhaustive()
    }
}
