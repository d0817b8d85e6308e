//! `armsim.FuzzyGain`: one joint's fuzzy gain in one rotation sense (Tables I-II, Eqs. 9-11) behind
//! the guards the run uses, configured as the experiment configures it, to adapt from Python.

use armsim_control::{FuzzyTable, GuardedGain, WindowQuality};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

/// A fuzzy gain and its guards' memory.
#[pyclass(module = "armsim._native")]
pub struct FuzzyGain {
    pub(crate) table: FuzzyTable,
    pub(crate) gain: GuardedGain,
}

#[pymethods]
impl FuzzyGain {
    /// The gain applied now (g, multiplying the network's estimate in Eq. 12).
    #[getter]
    fn gain(&self) -> f64 {
        self.gain.gain
    }

    /// What the last update did: initial, adapting, in_dead_band, saturated, not_improving,
    /// at_bound, unsettled, hunting or approaching (docs/reference/outputs.md).
    #[getter]
    fn status(&self) -> PyResult<String> {
        let v = serde_json::to_value(self.gain.status)
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
        Ok(v.as_str().unwrap_or_default().to_string())
    }

    /// Which windows it learns from: "paper" (settled ones only) or "evidence" (every one: the
    /// arm's default; docs/guide/experiments.md).
    #[getter]
    fn rule(&self) -> PyResult<String> {
        let v = serde_json::to_value(self.gain.rule)
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
        Ok(v.as_str().unwrap_or_default().to_string())
    }

    /// The table's breakpoints e1..e5 \[deg\] (Table I) and factors w1..w5 (Table II).
    #[getter]
    fn table(&self) -> ([f64; 5], [f64; 5]) {
        (self.table.error_deg, self.table.factors)
    }

    /// The defuzzified factor ŵ for a signed error \[deg\] after a move of sign `move_sign`
    /// (mirrored, 2 − w, where the joint passed the reference: Eq. 9).
    fn factor(&self, error_deg: f64, move_sign: f64) -> f64 {
        self.table.factor(error_deg, move_sign)
    }

    /// One evaluation at the end of a hold: from its e_ss \[deg\] (q_ref − q), the move's sign
    /// (+1/−1) and the window's quality (the torque saturated in it; the joint was at rest over
    /// it; it hunted, with half its peak-to-peak swing \[deg\]). Returns the new gain.
    #[pyo3(signature = (error_deg, move_sign, settled = true, saturated = false, hunting = false, swing_deg = 0.0))]
    fn update(
        &mut self,
        error_deg: f64,
        move_sign: f64,
        settled: bool,
        saturated: bool,
        hunting: bool,
        swing_deg: f64,
    ) -> PyResult<f64> {
        if move_sign != 1.0 && move_sign != -1.0 {
            return Err(PyValueError::new_err(format!(
                "move_sign = {move_sign}: expected +1 or -1, sign(θ_fin − θ_ini)"
            )));
        }
        if !swing_deg.is_finite() || swing_deg < 0.0 {
            return Err(PyValueError::new_err(format!(
                "swing_deg = {swing_deg}: expected a finite, non-negative angle in degrees"
            )));
        }
        let window = WindowQuality {
            saturated,
            settled,
            hunting,
            swing_deg,
        };
        Ok(self.gain.update(&self.table, error_deg, move_sign, window))
    }

    fn __repr__(&self) -> String {
        format!(
            "FuzzyGain(gain={}, status={:?})",
            self.gain.gain, self.gain.status
        )
    }
}
