//! `NativePartial`: a partial film (the exact sums of a range of sample indices) from Python,
//! the object `lumos.render(..., samples=(a, b))` returns and `lumos.cluster` sends between Ray
//! workers as the bytes of its OpenEXR file (`lumos_scene::partial`).

use crate::errors::image_error;
use crate::image::array_from_colors;
use lumos_core::integrator::AOV_NAMES;
use lumos_scene::partial::{partial_bytes, partial_from_bytes, read_partial, write_partial, Partial};
use pyo3::exceptions::{PyMemoryError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict};
use std::path::{Path, PathBuf};

/// A partial film: the fixed-point sums of some sample indices of one render.
#[pyclass(module = "lumos._lumos")]
pub struct NativePartial {
    /// The film and what it was rendered from.
    pub partial: Partial,
}

#[pymethods]
impl NativePartial {
    /// The partial film in `data`, the bytes of its OpenEXR file.
    #[staticmethod]
    fn from_bytes(py: Python<'_>, data: Vec<u8>) -> PyResult<NativePartial> {
        let partial = py.detach(|| partial_from_bytes(Path::new("<bytes>.exr"), data)).map_err(image_error)?;
        Ok(NativePartial { partial })
    }

    /// The partial film in the OpenEXR file `path`.
    #[staticmethod]
    fn load(py: Python<'_>, path: PathBuf) -> PyResult<NativePartial> {
        let partial = py.detach(|| read_partial(&path)).map_err(image_error)?;
        Ok(NativePartial { partial })
    }

    /// The bytes of its OpenEXR file.
    fn to_bytes<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyBytes>> {
        let p = &self.partial;
        let bytes = py.detach(|| partial_bytes(Path::new("<bytes>.exr"), &p.film, &p.render, &p.scene)).map_err(image_error)?;
        Ok(PyBytes::new(py, &bytes))
    }

    /// Writes it to the OpenEXR file `path`, atomically.
    fn save(&self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        let p = &self.partial;
        py.detach(|| write_partial(&path, &p.film, &p.render, &p.scene)).map_err(image_error)
    }

    /// Adds the samples of `other`, a partial film of the same render holding other indices of
    /// the same pixels, or the same indices of a tile beside this one's; ValueError otherwise
    /// (and this one is unchanged).
    fn merge(&mut self, py: Python<'_>, other: &NativePartial) -> PyResult<()> {
        let (this, other) = (&mut self.partial, &other.partial);
        py.detach(|| this.add("this film", other, "the other")).map_err(PyValueError::new_err)
    }

    /// The developed layer `layer` ("image" or an AOV name) as a float32 (H, W, 3) array over
    /// the film's window (the image for a film of the whole image).
    fn layer<'py>(&self, py: Python<'py>, layer: &str) -> PyResult<Bound<'py, PyAny>> {
        let film = &self.partial.film;
        let names: Vec<&str> = std::iter::once("image").chain(AOV_NAMES).take(film.layers()).collect();
        let i = names.iter().position(|n| *n == layer).ok_or_else(|| PyValueError::new_err(format!("layer: this film holds {}; found {layer:?}", names.join(", "))))?;
        let pixels = film.layer(i).map_err(|e| PyMemoryError::new_err(e.to_string()))?;
        Ok(array_from_colors(py, film.window.width(), film.window.height(), &pixels)?.into_any())
    }

    /// Facts: width, height (the image's), region and window ((x0, y0, x1, y1): the pixels
    /// whose samples it holds, and those its layers cover), spp, samples (list of (start, end)),
    /// count, scene, render, layers, variance.
    fn info<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let film = &self.partial.film;
        let d = PyDict::new(py);
        d.set_item("width", film.width)?;
        d.set_item("height", film.height)?;
        let w = |w: &lumos_core::film::Window| (w.x0, w.y0, w.x1, w.y1);
        d.set_item("region", w(&film.region))?;
        d.set_item("window", w(&film.window))?;
        d.set_item("spp", film.spp)?;
        d.set_item("samples", film.samples.ranges().iter().map(|r| (r.start, r.end)).collect::<Vec<_>>())?;
        d.set_item("count", film.samples.count())?;
        d.set_item("scene", &self.partial.scene)?;
        d.set_item("render", &self.partial.render)?;
        d.set_item("layers", std::iter::once("image").chain(AOV_NAMES).take(film.layers()).collect::<Vec<_>>())?;
        d.set_item("variance", film.has_variance())?;
        Ok(d)
    }

    /// A copy.
    fn copy(&self) -> NativePartial {
        NativePartial { partial: self.partial.clone() }
    }

    /// Whether both hold the same film bit for bit.
    fn equals(&self, other: &NativePartial) -> bool {
        self.partial == other.partial
    }
}
