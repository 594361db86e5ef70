//! Plots with plotters: top view and altitude/thrust against time.

use crate::control::SimError;
use crate::run::SimResult;
use crate::scenario::Scenario;
use std::path::Path;

/// Draw the run: SVG, or PNG when the path ends in `.png`.
pub fn plot(_sc: &Scenario, _res: &SimResult, path: &Path) -> Result<(), SimError> {
    Err(SimError::Plot {
        path: path.display().to_string(),
        message: "not yet".into(),
    })
}
