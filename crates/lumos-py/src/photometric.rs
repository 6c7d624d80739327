//! `lumos.Profile`: an IES or EULUMDAT profile read as the `photometric` light reads it, to
//! compute with (candela toward (C, γ), flux) — e.g. the illuminance a floor point receives.

use pyo3::prelude::*;
use std::path::PathBuf;

use crate::errors::{guard, scene_error};
use lumos_scene::photometric::Photometry;

/// A goniometric profile in type C photometry, symmetries expanded (docs/photometric.md).
/// `Profile(path)` reads `path` (`.ies`, `.ldt`, or `builtin:NAME`) as a scene's `profile` is
/// read; it raises `lumos.SceneError` naming the file and line of what is wrong.
#[pyclass(module = "lumos", name = "Profile", frozen)]
pub struct Profile {
    photometry: Photometry,
    name: String,
}

#[pymethods]
impl Profile {
    #[new]
    fn new(py: Python<'_>, path: PathBuf) -> PyResult<Profile> {
        guard(|| {
            let name = path.to_string_lossy().into_owned();
            let photometry = lumos_scene::photometric::read_profile(&name, std::path::Path::new("."), "").map_err(|e| scene_error(py, &e))?;
            Ok(Profile { photometry, name })
        })
    }

    /// Candela toward (C, γ) in degrees: linear in γ and in C between the file's angles, 0
    /// outside its γ range (the `photometric` light's I_L for intensity 1).
    fn candela(&self, c: f64, gamma: f64) -> PyResult<f64> {
        if !(c.is_finite() && gamma.is_finite()) {
            return Err(pyo3::exceptions::PyValueError::new_err("c and gamma must be finite angles in degrees"));
        }
        Ok(self.photometry.candela(c, gamma))
    }

    /// Luminous flux in lumens: the exact integral of the interpolated distribution.
    #[getter]
    fn flux_lm(&self) -> f64 {
        self.photometry.flux_lm()
    }

    /// The greatest candela value.
    #[getter]
    fn peak(&self) -> f64 {
        self.photometry.peak()
    }

    /// The C-plane angles (degrees, 0 to 360 after expansion, or [0] for axial symmetry).
    #[getter]
    fn c(&self) -> Vec<f64> {
        self.photometry.c.clone()
    }

    /// The γ angles (degrees from the nadir).
    #[getter]
    fn gamma(&self) -> Vec<f64> {
        self.photometry.gamma.clone()
    }

    /// Candela per C plane (rows) and γ angle (columns).
    #[getter]
    fn table(&self) -> Vec<Vec<f64>> {
        self.photometry.candela.clone()
    }

    fn __repr__(&self) -> String {
        format!("<lumos.Profile {}: {} C planes × {} γ angles, {:.1} lm, peak {:.1} cd>", self.name, self.photometry.c.len(), self.photometry.gamma.len(), self.photometry.flux_lm(), self.photometry.peak())
    }
}
