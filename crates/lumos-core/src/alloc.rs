//! Fallible allocation for the buffers whose size comes from input (films, meshes, images):
//! a request the allocator cannot meet becomes an [`OutOfMemory`] error instead of an abort.
//! Small, bounded allocations stay ordinary `Vec`s.

use std::collections::TryReserveError;

/// An allocation of `bytes` bytes that could not be made.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct OutOfMemory {
    /// The size asked for, in bytes (saturated at `u64::MAX` when it overflows).
    pub bytes: u64,
}

impl std::fmt::Display for OutOfMemory {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "out of memory: could not allocate {}", human_bytes(self.bytes))
    }
}

impl std::error::Error for OutOfMemory {}

fn out_of_memory<T>(n: usize) -> OutOfMemory {
    OutOfMemory { bytes: (n as u64).saturating_mul(std::mem::size_of::<T>() as u64) }
}

/// An empty `Vec` with room for `n` elements, or the error when that memory is not there.
pub fn try_with_capacity<T>(n: usize) -> Result<Vec<T>, OutOfMemory> {
    let mut v = Vec::new();
    v.try_reserve_exact(n).map_err(|_: TryReserveError| out_of_memory::<T>(n))?;
    Ok(v)
}

/// `vec![value; n]`, or the error when that memory is not there.
pub fn try_filled<T: Clone>(n: usize, value: T) -> Result<Vec<T>, OutOfMemory> {
    let mut v = try_with_capacity(n)?;
    v.resize(n, value);
    Ok(v)
}

/// Makes room for `extra` more elements in `v`, or the error.
pub fn try_reserve<T>(v: &mut Vec<T>, extra: usize) -> Result<(), OutOfMemory> {
    v.try_reserve(extra).map_err(|_| out_of_memory::<T>(v.len().saturating_add(extra)))
}

/// A byte count for people: `512 B`, `3.2 MiB`, `48 GiB` (binary units; three significant
/// digits at most, whole numbers from 10 up).
pub fn human_bytes(bytes: u64) -> String {
    const UNITS: [&str; 7] = ["B", "KiB", "MiB", "GiB", "TiB", "PiB", "EiB"];
    let mut value = bytes as f64;
    let mut unit = 0;
    while value >= 1024.0 && unit + 1 < UNITS.len() {
        value /= 1024.0;
        unit += 1;
    }
    if unit == 0 || value >= 10.0 {
        format!("{value:.0} {}", UNITS[unit])
    } else {
        format!("{value:.1} {}", UNITS[unit])
    }
}

/// Buffers smaller than this are left to ordinary pages.
const HUGE_PAGE_MIN_BYTES: usize = 4 << 20;

/// Asks the kernel to back the buffer of `v` (its capacity, before it is written) with huge
/// pages where it can (Linux's transparent huge pages, 2 MiB on x86-64, where they are enabled
/// "always" or, as by default, on request). The BVH's nodes and triangle blocks are read at
/// random by incoherent rays and its build records are written once each: with 4 KiB pages
/// they cost a TLB miss per visit and a page fault per 4 KiB (1M triangles, 2 threads: build
/// −12 %, incoherent rays +7 %; bench/profile.md). A hint: nothing changes but the page size,
/// and where it is refused nothing changes at all. Buffers under 4 MiB are left alone.
#[allow(unsafe_code)]
pub fn advise_huge_pages<T>(v: &Vec<T>) {
    let bytes = v.capacity().saturating_mul(std::mem::size_of::<T>());
    if bytes < HUGE_PAGE_MIN_BYTES {
        return;
    }
    #[cfg(target_os = "linux")]
    {
        const PAGE: usize = 4096;
        let start = (v.as_ptr() as usize).next_multiple_of(PAGE);
        let end = (v.as_ptr() as usize + bytes) / PAGE * PAGE;
        if end > start {
            // SAFETY: the range lies inside `v`'s allocation, on page boundaries; MADV_HUGEPAGE
            // only changes how the kernel backs those pages (it reads and writes nothing and
            // keeps their contents), and a refusal (EINVAL where huge pages are off) is ignored.
            unsafe {
                libc::madvise(start as *mut libc::c_void, end - start, libc::MADV_HUGEPAGE);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn human_bytes_picks_binary_units() {
        assert_eq!(human_bytes(512), "512 B");
        assert_eq!(human_bytes(3 * 1024 * 1024 + 200 * 1024), "3.2 MiB");
        assert_eq!(human_bytes(48 << 30), "48 GiB");
        assert_eq!(human_bytes(u64::MAX), "16 EiB");
    }

    #[test]
    fn an_impossible_allocation_is_an_error() {
        // isize::MAX bytes and more can never be allocated: try_reserve says so without aborting.
        let e = try_filled(usize::MAX / 8, 0u64).unwrap_err();
        assert_eq!(e.bytes, (usize::MAX / 8) as u64 * 8);
        assert!(try_filled(16, 1u8).unwrap().iter().all(|&b| b == 1));
    }
}
