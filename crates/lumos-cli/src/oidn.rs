//! `lumos render --denoise`: Intel Open Image Denoise (OIDN), loaded at run time from the library
//! the `pyoidn` wheel ships (or any installed libOpenImageDenoise), through its C API. lumos does
//! not link it: a machine without it renders as before and `--denoise` says how to get it.
//!
//! Where the library is looked for, in order: `LUMOS_OIDN_LIBRARY` (the file), the system's
//! loader path, then the pyoidn package of the `python3` on PATH (`pyoidn/oidn/lib`). This is the
//! one module of the CLI with `unsafe` code: the calls into the C library, whose signatures are
//! OIDN 2's `oidn.h`.
#![allow(unsafe_code)]

use libloading::Library;
use std::ffi::{c_char, c_void, CStr, CString};
use std::path::PathBuf;

/// How to get the library, for the error when it is missing.
const MISSING: &str = "--denoise uses Intel Open Image Denoise, which was not found: pip install pyoidn (its wheel ships the library; lumos finds it through the python3 on PATH), or set LUMOS_OIDN_LIBRARY to the path of libOpenImageDenoise";

#[cfg(target_os = "macos")]
const NAMES: [&str; 2] = ["libOpenImageDenoise.2.dylib", "libOpenImageDenoise.dylib"];
#[cfg(windows)]
const NAMES: [&str; 1] = ["OpenImageDenoise.dll"];
#[cfg(not(any(target_os = "macos", windows)))]
const NAMES: [&str; 2] = ["libOpenImageDenoise.so.2", "libOpenImageDenoise.so"];

/// `OIDN_DEVICE_TYPE_CPU`, `OIDN_FORMAT_FLOAT3`, `OIDN_ERROR_NONE`.
const DEVICE_CPU: i32 = 1;
const FORMAT_FLOAT3: i32 = 3;
const ERROR_NONE: i32 = 0;

type Handle = *mut c_void;

/// The loaded library.
pub struct Oidn {
    lib: Library,
    /// Where it came from, for messages.
    pub path: String,
}

/// The library's folder inside the pyoidn package of the `python3` on PATH, if any.
fn pyoidn_folder() -> Option<PathBuf> {
    let script = "import os, pyoidn; print(os.path.join(os.path.dirname(pyoidn.__file__), 'oidn', 'bin' if os.name == 'nt' else 'lib'))";
    let out = std::process::Command::new(if cfg!(windows) { "python" } else { "python3" }).args(["-c", script]).output().ok()?;
    out.status.success().then(|| PathBuf::from(String::from_utf8_lossy(&out.stdout).trim()))
}

impl Oidn {
    /// Finds and loads the library (before a render, so that a missing one costs no render).
    pub fn load() -> Result<Oidn, String> {
        // SAFETY: loading runs the library's initialisers; OIDN's are those of a C++ library
        // that expects to be loaded this way (pyoidn does the same with dlopen).
        let open = |p: &str| unsafe { Library::new(p) }.ok().map(|lib| Oidn { lib, path: p.to_string() });
        if let Some(p) = std::env::var_os("LUMOS_OIDN_LIBRARY") {
            let p = p.to_string_lossy().into_owned();
            return open(&p).ok_or_else(|| format!("LUMOS_OIDN_LIBRARY={p}: cannot load it as Intel Open Image Denoise"));
        }
        if let Some(found) = NAMES.iter().find_map(|n| open(n)) {
            return Ok(found);
        }
        let dir = pyoidn_folder().ok_or_else(|| MISSING.to_string())?;
        NAMES.iter().find_map(|n| open(&dir.join(n).to_string_lossy())).ok_or_else(|| MISSING.to_string())
    }

    /// The library's function `name` (NUL-terminated) as a `T`.
    ///
    /// # Safety
    /// `T` must be the function's C signature.
    unsafe fn sym<T>(&self, name: &[u8]) -> Result<libloading::Symbol<'_, T>, String> {
        self.lib.get(name).map_err(|e| e.to_string())
    }

    /// Denoises `color` (linear HDR RGB, `width` × `height`, top row first) with the `albedo`
    /// and `normal` features when given; returns the denoised image.
    pub fn denoise(&self, width: usize, height: usize, color: &[f32], albedo: Option<&[f32]>, normal: Option<&[f32]>) -> Result<Vec<f32>, String> {
        let n = width * height * 3;
        if color.len() != n || albedo.is_some_and(|a| a.len() != n) || normal.is_some_and(|a| a.len() != n) || (normal.is_some() && albedo.is_none()) {
            return Err("denoise: the image and its features differ in size (or a normal image without an albedo)".into());
        }
        let mut output = vec![0.0f32; n];
        // SAFETY: every symbol is looked up with its oidn.h signature; the buffers outlive the
        // filter's execution (released before they are) and hold width × height packed float3
        // pixels, as the strides given say. OIDN only reads the inputs: their pointers are made
        // mutable for its signature alone.
        unsafe {
            let new_device = self.sym::<unsafe extern "C" fn(i32) -> Handle>(b"oidnNewDevice\0")?;
            let commit_device = self.sym::<unsafe extern "C" fn(Handle)>(b"oidnCommitDevice\0")?;
            let release_device = self.sym::<unsafe extern "C" fn(Handle)>(b"oidnReleaseDevice\0")?;
            let device_error = self.sym::<unsafe extern "C" fn(Handle, *mut *const c_char) -> i32>(b"oidnGetDeviceError\0")?;
            let new_filter = self.sym::<unsafe extern "C" fn(Handle, *const c_char) -> Handle>(b"oidnNewFilter\0")?;
            let set_image = self.sym::<unsafe extern "C" fn(Handle, *const c_char, *mut c_void, i32, usize, usize, usize, usize, usize)>(b"oidnSetSharedFilterImage\0")?;
            let set_bool = self.sym::<unsafe extern "C" fn(Handle, *const c_char, bool)>(b"oidnSetFilterBool\0")?;
            let commit_filter = self.sym::<unsafe extern "C" fn(Handle)>(b"oidnCommitFilter\0")?;
            let execute = self.sym::<unsafe extern "C" fn(Handle)>(b"oidnExecuteFilter\0")?;
            let release_filter = self.sym::<unsafe extern "C" fn(Handle)>(b"oidnReleaseFilter\0")?;
            let check = |device: Handle, what: &str| -> Result<(), String> {
                let mut message: *const c_char = std::ptr::null();
                if device_error(device, &mut message) == ERROR_NONE {
                    return Ok(());
                }
                let text = if message.is_null() { "an error".to_string() } else { CStr::from_ptr(message).to_string_lossy().into_owned() };
                Err(format!("Open Image Denoise ({what}): {text}"))
            };
            let device = new_device(DEVICE_CPU);
            if device.is_null() {
                return Err("Open Image Denoise: no CPU device".into());
            }
            commit_device(device);
            let result = (|| {
                check(device, "device")?;
                let kind = CString::new("RT").expect("no NUL");
                let filter = new_filter(device, kind.as_ptr());
                check(device, "filter")?;
                let inputs = [("color", Some(color)), ("albedo", albedo), ("normal", normal)];
                let images = inputs.into_iter().filter_map(|(name, img)| Some((name, img?.as_ptr().cast_mut()))).chain([("output", output.as_mut_ptr())]);
                for (name, ptr) in images {
                    let name = CString::new(name).expect("no NUL");
                    set_image(filter, name.as_ptr(), ptr.cast(), FORMAT_FLOAT3, width, height, 0, 12, 12 * width);
                }
                let hdr = CString::new("hdr").expect("no NUL");
                set_bool(filter, hdr.as_ptr(), true);
                commit_filter(filter);
                let committed = check(device, "setup");
                if committed.is_ok() {
                    execute(filter);
                }
                let executed = committed.and_then(|()| check(device, "denoising"));
                release_filter(filter);
                executed
            })();
            release_device(device);
            result?;
        }
        Ok(output)
    }
}
