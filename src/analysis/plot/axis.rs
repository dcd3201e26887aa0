//! Axis ranges and ticks: round steps, labels with the decimals of the step.

use super::*;

/// A linear axis `lo..hi` with its own tick positions. The ticks are chosen here rather than by
/// `plotters` so that each label can be given exactly the decimals the tick step needs.
#[derive(Clone)]
pub(super) struct Axis {
    pub(super) lo: f64,
    pub(super) hi: f64,
    pub(super) ticks: Vec<f64>,
    pub(super) step: f64,
}

impl Axis {
    /// `lo..hi` with the most "nice" ticks (1, 2 or 5 × 10^k apart) that are at most `max`.
    /// An axis without ticks where the range cannot carry labels (empty, not finite, or too
    /// narrow for its magnitude to tell the ticks apart).
    pub(super) fn new(lo: f64, hi: f64, max: usize) -> Axis {
        let span = hi - lo;
        if !(span > 0.0 && span.is_finite() && lo.abs().max(hi.abs()) / span < 1e12) {
            return Axis {
                lo,
                hi,
                ticks: Vec::new(),
                step: 1.0,
            };
        }
        let max = max.max(2) as i64;
        // Tolerate rounding so that a tick at a range end is kept.
        let count = |step: f64| {
            let slack = step * 1e-9;
            (
                ((lo - slack) / step).ceil() as i64,
                ((hi + slack) / step).floor() as i64,
            )
        };
        let mut decade = 10f64.powf((span / max as f64).log10().floor() - 1.0);
        let step = 'search: loop {
            for m in [1.0, 2.0, 5.0] {
                let (first, last) = count(m * decade);
                if last - first < max {
                    break 'search m * decade;
                }
            }
            decade *= 10.0;
        };
        let (first, last) = count(step);
        let ticks = (first..=last).map(|k| k as f64 * step).collect();
        Axis {
            lo,
            hi,
            ticks,
            step,
        }
    }

    /// Label of tick `v`: as many decimals as the step needs; for very large or very small
    /// magnitudes, scientific notation with the exponent of the largest magnitude on the axis
    /// for every tick, so the labels compare at a glance.
    pub(super) fn label(&self, v: f64) -> String {
        let step_exp = (self.step.log10() + 1e-9).floor() as i32;
        let magnitude = self.lo.abs().max(self.hi.abs());
        // A tick at zero computed as k * step is exactly zero; keep "-0" out.
        let v = if v == 0.0 { 0.0 } else { v };
        if !(1e-3..1e6).contains(&magnitude) {
            if v == 0.0 {
                return "0".to_string();
            }
            let exp = (magnitude.log10() + 1e-9).floor() as i32;
            let decimals = (exp - step_exp).max(0) as usize;
            format!("{:.*}e{exp}", decimals, v / 10f64.powi(exp))
        } else {
            format!("{:.*}", (-step_exp).max(0) as usize, v)
        }
    }
}

impl Ranged for Axis {
    // Labels always come from `Axis::label` through the mesh's label formatters.
    type FormatOption = DefaultFormatting;
    type ValueType = f64;

    fn map(&self, v: &f64, limit: (i32, i32)) -> i32 {
        // Same rounding as plotters' own f64 axes.
        let t = (v - self.lo) / (self.hi - self.lo);
        let len = (limit.1 - limit.0) as f64;
        if len >= 0.0 {
            limit.0 + (len * t + 1e-3).floor() as i32
        } else {
            limit.0 + (len * t - 1e-3).ceil() as i32
        }
    }

    fn key_points<H: KeyPointHint>(&self, hint: H) -> Vec<f64> {
        // Bold (tick) points only: no light grid between the ticks.
        if hint.max_num_points() == 0 || hint.weight().allow_light_points() {
            Vec::new()
        } else {
            self.ticks.clone()
        }
    }

    fn range(&self) -> std::ops::Range<f64> {
        self.lo..self.hi
    }
}
