//! `lumos._lumos`: the extension module under the `lumos` Python package (`python/lumos/`).
//!
//! The Python layer keeps each scene's description as a dict and hands it here whole: a dict is
//! converted to the JSON value its text would parse to ([`convert`]) and goes through the same
//! loader as a scene file (`lumos_scene::prepare`), so it meets the same validation and the same
//! errors, raised as `lumos.SceneError` with the JSON path ([`errors`]). A [`scene::NativeScene`]
//! holds the built scene; an edited description is built into it, keeping its BVH when the
//! geometry is unchanged. Renders run with the GIL released on a worker thread while the calling
//! thread polls for Ctrl-C, cancellation and progress ([`render`]); images come back as numpy
//! arrays that own the Rust buffers ([`image`]).
//!
//! ```python
//! import lumos
//! scene = lumos.load_dict(lumos.builtin("cornell-box"))
//! image = lumos.render(scene, spp=16)      # numpy float32 (H, W, 3)
//! ```

mod convert;
mod errors;
mod image;
mod partial;
mod photometric;
mod render;
mod scene;

use pyo3::prelude::*;

/// The native part of the lumos package; use it through `lumos` (python/lumos/).
#[pymodule]
mod _lumos {
    use pyo3::prelude::*;

    #[pymodule_export]
    use super::errors::{InternalError, RenderCancelled, SceneError};

    #[pymodule_export]
    use super::scene::NativeScene;

    #[pymodule_export]
    use super::convert::{check_json, import_scene, parse_float, parse_int, ImportedScene};

    #[pymodule_export]
    use super::image::{png_bytes, read_image, srgb8, write_image};

    #[pymodule_export]
    use super::render::render_scene;

    #[pymodule_export]
    use super::photometric::Profile;

    #[pymodule_export]
    use super::partial::NativePartial;

    /// The names of the built-in scenes, in the order `lumos scenes` lists them.
    #[pyfunction]
    fn builtin_names() -> Vec<&'static str> {
        lumos_scene::builtin::names().collect()
    }

    /// The JSON text of built-in scene `name`, or None when there is no such scene.
    #[pyfunction]
    fn builtin_text(name: &str) -> Option<&'static str> {
        lumos_scene::builtin::get(name)
    }

    /// How many BVHs this process has built (lets tests check that parameter edits don't).
    #[pyfunction]
    fn bvh_build_count() -> usize {
        lumos_core::scene::BVH_BUILD_COUNT.load(std::sync::atomic::Ordering::Relaxed)
    }

    /// Sets the memory limit in bytes (None: the memory available), as the CLI's --max-memory:
    /// scenes and renders that need more are refused with `lumos.SceneError`.
    #[pyfunction]
    #[pyo3(signature = (limit))]
    fn set_max_memory(limit: Option<u64>) -> PyResult<()> {
        if limit == Some(0) {
            return Err(pyo3::exceptions::PyValueError::new_err("limit: expected a number of bytes >= 1, or None"));
        }
        lumos_scene::memory::set_limit(limit);
        Ok(())
    }

    /// Panics inside a guarded call, for the tests of `lumos.InternalError` (no input makes
    /// lumos panic).
    #[pyfunction]
    fn _test_panic() -> PyResult<()> {
        super::errors::guard(|| panic!("a test panic"))
    }

    /// The names of the per-term images (AOVs) a render can return.
    #[pyfunction]
    fn aov_names() -> Vec<&'static str> {
        lumos_core::integrator::AOV_NAMES.to_vec()
    }

    #[pymodule_init]
    fn init(m: &Bound<'_, PyModule>) -> PyResult<()> {
        m.add("__version__", env!("CARGO_PKG_VERSION"))
    }
}
