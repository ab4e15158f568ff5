//! Pen input beyond what egui reports: pressure, tilt, the pointer's kind and the coalesced
//! samples of fast moves.
//!
//! eframe's web backend keeps only a pointer event's button and position, so the page
//! (`index.html`) listens to the canvas's pointer events itself and hands every sample
//! (`getCoalescedEvents()` included) to [`PenInput::push`]; the app drains them once per
//! frame and strokes through each one. Positions are in egui points relative to the canvas
//! (CSS pixels), pressure in [0, 1] as the Pointer Events spec gives it (a mouse reports 0.5
//! while a button is down, so only pens and touches count), tilt in degrees.

/// What kind of pointer a sample came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PointerKind {
    /// A mouse (its pressure says nothing).
    Mouse,
    /// A pen or stylus.
    Pen,
    /// A finger.
    Touch,
}

impl PointerKind {
    /// From the Pointer Events `pointerType` string ("mouse" for anything unknown).
    pub fn parse(s: &str) -> Self {
        match s {
            "pen" => Self::Pen,
            "touch" => Self::Touch,
            _ => Self::Mouse,
        }
    }
}

/// One pointer sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PenSample {
    /// Position in egui points from the canvas's top-left corner (egui's screen coordinates).
    pub pos: [f32; 2],
    /// Pressure in [0, 1].
    pub pressure: f32,
    /// Tilt from the vertical, degrees, along x and y (`tiltX`, `tiltY`).
    pub tilt: [f32; 2],
    /// The pointer's kind.
    pub kind: PointerKind,
    /// The primary button (or the pen's tip) is down.
    pub down: bool,
}

impl PenSample {
    /// The pressure a stroke should use: the sample's for a pen or a touch, full for a mouse.
    pub fn stroke_pressure(&self) -> f32 {
        match self.kind {
            PointerKind::Mouse => 1.0,
            PointerKind::Pen | PointerKind::Touch => self.pressure.clamp(0.0, 1.0),
        }
    }
}

/// The samples received since the app last drained them, and the latest one.
#[derive(Debug, Clone, Default)]
pub struct PenInput {
    queue: Vec<PenSample>,
    latest: Option<PenSample>,
}

/// At most this many samples wait between two frames (a stalled frame drops the oldest).
const MAX_QUEUED: usize = 4096;

impl PenInput {
    /// Adds a sample; non-finite positions are dropped and pressure and tilt are clamped.
    pub fn push(&mut self, mut s: PenSample) {
        if !(s.pos[0].is_finite() && s.pos[1].is_finite()) {
            return;
        }
        s.pressure = if s.pressure.is_finite() { s.pressure.clamp(0.0, 1.0) } else { 1.0 };
        s.tilt = s.tilt.map(|t| if t.is_finite() { t.clamp(-90.0, 90.0) } else { 0.0 });
        if self.queue.len() >= MAX_QUEUED {
            self.queue.remove(0);
        }
        self.queue.push(s);
        self.latest = Some(s);
    }

    /// The samples since the last call, oldest first.
    pub fn drain(&mut self) -> Vec<PenSample> {
        std::mem::take(&mut self.queue)
    }

    /// The latest sample ever received.
    pub fn latest(&self) -> Option<PenSample> {
        self.latest
    }

    /// True once a sample arrived: the page forwards pointer events, and painting follows
    /// them instead of egui's pointer.
    pub fn active(&self) -> bool {
        self.latest.is_some()
    }
}

/// A pressure curve: `pressure^gamma` (gamma < 1 makes light strokes heavier, > 1 lighter),
/// never below 2 % so that the lightest touch still paints.
pub fn pressure_curve(pressure: f32, gamma: f32) -> f32 {
    let gamma = if gamma.is_finite() { gamma.clamp(0.1, 10.0) } else { 1.0 };
    let p = if pressure.is_finite() { pressure.clamp(0.0, 1.0) } else { 1.0 };
    p.powf(gamma).max(0.02)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(pressure: f32, kind: PointerKind) -> PenSample {
        PenSample { pos: [1.0, 2.0], pressure, tilt: [0.0, 0.0], kind, down: true }
    }

    #[test]
    fn a_mouse_paints_at_full_pressure_and_a_pen_at_its_own() {
        assert_eq!(sample(0.5, PointerKind::Mouse).stroke_pressure(), 1.0);
        assert_eq!(sample(0.3, PointerKind::Pen).stroke_pressure(), 0.3);
        assert_eq!(PointerKind::parse("pen"), PointerKind::Pen);
        assert_eq!(PointerKind::parse("touch"), PointerKind::Touch);
        assert_eq!(PointerKind::parse("whatever"), PointerKind::Mouse);
    }

    #[test]
    fn the_queue_drains_in_order_and_drops_bad_samples() {
        let mut input = PenInput::default();
        input.push(sample(0.2, PointerKind::Pen));
        input.push(PenSample { pos: [f32::NAN, 0.0], ..sample(0.4, PointerKind::Pen) });
        input.push(PenSample { pressure: 7.0, tilt: [f32::NAN, 120.0], ..sample(0.0, PointerKind::Pen) });
        let got = input.drain();
        assert_eq!(got.len(), 2);
        assert_eq!(got[0].pressure, 0.2);
        assert_eq!((got[1].pressure, got[1].tilt), (1.0, [0.0, 90.0]));
        assert!(input.drain().is_empty());
        assert_eq!(input.latest().map(|s| s.pressure), Some(1.0));
    }

    #[test]
    fn the_pressure_curve_bends_and_keeps_a_floor() {
        assert!((pressure_curve(0.25, 1.0) - 0.25).abs() < 1e-6);
        assert!((pressure_curve(0.25, 0.5) - 0.5).abs() < 1e-6);
        assert!((pressure_curve(0.5, 2.0) - 0.25).abs() < 1e-6);
        assert_eq!(pressure_curve(0.0, 1.0), 0.02);
        assert_eq!(pressure_curve(1.0, 3.0), 1.0);
        assert_eq!(pressure_curve(f32::NAN, 1.0), 1.0);
    }
}
