//! Images between numpy and lumos: float32 (H, W, 3) arrays, linear RGB, top row first — the
//! layout of `lumos_scene::image_io::Image` — read and written through the CLI's image code.

use crate::errors::{guard, image_error};
use lumos_core::Color;
use lumos_scene::image_io::{self, Display, Image, Tonemap};
use numpy::{PyArray1, PyArray3, PyArrayMethods, PyReadonlyArrayDyn, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyBytes;
use std::path::PathBuf;

/// An (H, W, 3) float32 array that owns `data` (no copy into numpy).
pub fn array_from_vec(py: Python<'_>, width: usize, height: usize, data: Vec<f32>) -> PyResult<Bound<'_, PyArray3<f32>>> {
    PyArray1::from_vec(py, data).reshape([height, width, 3])
}

/// An (H, W, 3) float32 array of colours (one copy, into a buffer numpy then owns).
pub fn array_from_colors<'py>(py: Python<'py>, width: usize, height: usize, pixels: &[Color]) -> PyResult<Bound<'py, PyArray3<f32>>> {
    array_from_vec(py, width, height, pixels.iter().flat_map(|c| c.to_array()).collect())
}

/// The image in a C-contiguous float32 array of shape (H, W, 3).
fn image_from_array(array: &PyReadonlyArrayDyn<'_, f32>) -> PyResult<Image> {
    let shape = array.shape();
    let [height, width, 3] = *shape else {
        return Err(PyValueError::new_err(format!("expected an image of shape (height, width, 3), found shape {shape:?}")));
    };
    let data = array.as_slice().map_err(|_| PyValueError::new_err("expected a C-contiguous image array"))?.to_vec();
    Ok(Image { width, height, data })
}

/// How 8-bit output shows the image: `exposure` stops (refused unless finite, as the CLI's
/// `--exposure`) and the display transform named `tonemap` (as `--tonemap`).
fn display(exposure: f32, tonemap: &str) -> PyResult<Display> {
    if !exposure.is_finite() {
        return Err(PyValueError::new_err(format!("exposure: expected a finite number of stops, found {exposure}")));
    }
    let tonemap = Tonemap::from_name(tonemap).ok_or_else(|| PyValueError::new_err(format!("tone_mapping: expected one of {}, found {tonemap:?}", Tonemap::ALL.map(|t| format!("'{}'", t.name())).join(", "))))?;
    Ok(Display { exposure, tonemap })
}

/// Reads an image file (.exr, .pfm, .hdr, .png; PNG decoded from sRGB to linear) as a float32
/// array of shape (H, W, 3), top row first.
#[pyfunction]
pub fn read_image(py: Python<'_>, path: PathBuf) -> PyResult<Bound<'_, PyArray3<f32>>> {
    let image = guard(|| py.detach(|| image_io::read_image(&path)).map_err(image_error))?;
    array_from_vec(py, image.width, image.height, image.data)
}

/// Writes a C-contiguous float32 (H, W, 3) array atomically, the format by the extension;
/// `exposure` (stops) and the display transform `tonemap` apply to PNG only.
#[pyfunction]
#[pyo3(signature = (path, image, exposure, tonemap = "clamp"))]
pub fn write_image(py: Python<'_>, path: PathBuf, image: PyReadonlyArrayDyn<'_, f32>, exposure: f32, tonemap: &str) -> PyResult<()> {
    let display = display(exposure, tonemap)?;
    let image = image_from_array(&image)?;
    guard(|| py.detach(|| image_io::write_image(&path, &image, display)).map_err(image_error))
}

/// The bytes of the PNG file `write_image` would write for the array.
#[pyfunction]
#[pyo3(signature = (image, exposure, tonemap = "clamp"))]
pub fn png_bytes<'py>(py: Python<'py>, image: PyReadonlyArrayDyn<'py, f32>, exposure: f32, tonemap: &str) -> PyResult<Bound<'py, PyBytes>> {
    let display = display(exposure, tonemap)?;
    let image = image_from_array(&image)?;
    let bytes = py.detach(|| image_io::png_bytes(&image, display)).map_err(image_error)?;
    Ok(PyBytes::new(py, &bytes))
}

/// The 8-bit sRGB values the PNG writer stores for the array, as a uint8 (H, W, 3) array.
#[pyfunction]
#[pyo3(signature = (image, exposure, tonemap = "clamp"))]
pub fn srgb8<'py>(py: Python<'py>, image: PyReadonlyArrayDyn<'py, f32>, exposure: f32, tonemap: &str) -> PyResult<Bound<'py, PyArray3<u8>>> {
    let display = display(exposure, tonemap)?;
    let image = image_from_array(&image)?;
    let bytes: Vec<u8> = py.detach(|| image_io::srgb8(&image, display));
    PyArray1::from_vec(py, bytes).reshape([image.height, image.width, 3])
}
