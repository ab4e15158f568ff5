//! Strokes: starting, walking the pointer path with the stabilizer and the stamp spacing,
//! single stamps and ending a stroke (one undo step).

use crate::error::PaintError;
use crate::paint::brush::Brush;
use crate::paint::history::Snapshot;
use glam::DVec3;
use std::collections::HashMap;

use super::{Canvas, Edit, StrokeState};

impl Canvas {
    /// Starts a stroke (ending an unfinished one first). `stabilizer` is the lazy-mouse
    /// string length in world units (0: off); a negative or non-finite one is an error.
    pub fn begin_stroke(&mut self, brush: Brush, stabilizer: f64) -> Result<Edit, PaintError> {
        self.check_not_optimising()?;
        brush.validate()?;
        if !(stabilizer.is_finite() && stabilizer >= 0.0) {
            return Err(PaintError::InvalidInput("the stabilizer must be a finite length of at least 0"));
        }
        if let Some(layers) = self.layers.as_deref()
            && let Some(id) = self.settings.paint_mask
        {
            if !(0.0..=1.0).contains(&self.settings.mask_value) {
                return Err(PaintError::InvalidInput("the mask value must be a number from 0 to 1"));
            }
            if layers.stack.layer(id)?.mask.is_none() {
                return Err(PaintError::Layers("the layer has no mask to paint: add one first"));
            }
        }
        let previous = self.end_stroke()?;
        self.stroke = Some(StrokeState {
            brush,
            touched: HashMap::new(),
            layer_before: HashMap::new(),
            mask_before: HashMap::new(),
            before: Snapshot::default(),
            last: None,
            carry: 0.0,
            smudge: Vec::new(),
            stabilized: None,
            stabilizer,
        });
        Ok(previous)
    }

    /// Moves the stroke to `position` on the surface (normal `normal`, pen `pressure` in
    /// [0, 1]), placing stamps every `spacing * radius` along the way.
    pub fn stroke_to(&mut self, position: DVec3, normal: DVec3, pressure: f64) -> Result<Edit, PaintError> {
        let pressure = pen_input(position, normal, pressure, "a non-finite stroke position or normal")?;
        let mut st = self.stroke.take().ok_or(PaintError::NoStroke)?;
        // Lazy mouse: the brush follows the pointer on a string of length `stabilizer`.
        let target = match st.stabilized {
            None => position,
            Some(b) => {
                let d = position.distance(b);
                if d > st.stabilizer { b + (position - b) * (1.0 - st.stabilizer / d) } else { b }
            }
        };
        st.stabilized = Some(target);
        let result = self.walk(&mut st, target, normal, pressure);
        self.stroke = Some(st);
        result
    }

    pub(super) fn walk(
        &mut self,
        st: &mut StrokeState,
        target: DVec3,
        normal: DVec3,
        pressure: f64,
    ) -> Result<Edit, PaintError> {
        let radius = st.brush.radius * if st.brush.pressure_size { pressure.max(1e-3) } else { 1.0 };
        let step = (st.brush.spacing * radius).max(1e-12);
        let mut edit = Edit::default();
        let Some(from) = st.last else {
            st.last = Some(target);
            edit.merge(self.apply_stamp(st, target, normal, pressure)?);
            return Ok(edit);
        };
        let total = from.distance(target);
        let mut walked = 0.0;
        // Stamps at every `step` of distance since the last stamp.
        while total - walked >= step - st.carry {
            let advance = step - st.carry;
            walked += advance;
            st.carry = 0.0;
            let p = from.lerp(target, walked / total);
            edit.merge(self.apply_stamp(st, p, normal, pressure)?);
        }
        st.carry += total - walked;
        st.last = Some(target);
        Ok(edit)
    }

    /// Finishes the stroke: records it in the history. Returns what its last stamps changed
    /// (nothing new: every stamp already reported its edit).
    pub fn end_stroke(&mut self) -> Result<Edit, PaintError> {
        if let Some(st) = self.stroke.take() {
            self.history.push("stroke", st.before);
            return Ok(self.compact_atlas());
        }
        Ok(Edit::default())
    }

    /// One stamp at `center` within the current stroke (also how a click paints).
    pub fn stamp(&mut self, center: DVec3, normal: DVec3, pressure: f64) -> Result<Edit, PaintError> {
        self.check_not_optimising()?;
        let pressure = pen_input(center, normal, pressure, "a non-finite stamp position or normal")?;
        let mut st = self.stroke.take().ok_or(PaintError::NoStroke)?;
        let result = self.apply_stamp(&mut st, center, normal, pressure);
        self.stroke = Some(st);
        result
    }
}

/// A pen sample's check: a finite point and normal (else `point_error`) and a finite pressure,
/// which comes back clamped to [0, 1].
fn pen_input(point: DVec3, normal: DVec3, pressure: f64, point_error: &'static str) -> Result<f64, PaintError> {
    if !(point.is_finite() && normal.is_finite()) {
        return Err(PaintError::InvalidInput(point_error));
    }
    if !pressure.is_finite() {
        return Err(PaintError::InvalidInput("a non-finite pen pressure"));
    }
    Ok(pressure.clamp(0.0, 1.0))
}
