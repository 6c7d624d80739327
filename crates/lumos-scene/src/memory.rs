//! The memory budget: every size read from input (film, mesh counts, decoded images, glTF
//! buffers) is turned into bytes and checked against it before the memory is taken, so that an
//! absurd size is an error that names the key and both figures, never an allocator abort:
//!
//! ```text
//! film.width: a 65536×65536 film needs 236 GiB for its image buffers; 23 GiB are available
//! ```
//!
//! The budget is the memory available now (Linux: `MemAvailable` of /proc/meminfo, lowered to
//! what the cgroup still allows), or the limit set by [`set_limit`] (`--max-memory`,
//! `lumos.set_max_memory`) when that is lower. Where neither is known, nothing is refused here
//! and the fallible allocations ([`lumos_core::alloc`]) still turn a failure into an error.

use crate::error::{Result, SceneError};
use lumos_core::alloc::human_bytes;
use std::sync::atomic::{AtomicU64, Ordering};

/// The limit set by [`set_limit`]; `u64::MAX` when none is set.
static LIMIT: AtomicU64 = AtomicU64::new(u64::MAX);

/// Sets (or with `None` clears) the process's memory limit in bytes.
pub fn set_limit(bytes: Option<u64>) {
    LIMIT.store(bytes.unwrap_or(u64::MAX), Ordering::Relaxed);
}

/// The limit set by [`set_limit`], if any.
pub fn limit() -> Option<u64> {
    Some(LIMIT.load(Ordering::Relaxed)).filter(|&b| b != u64::MAX)
}

/// How many bytes a request may take, and where that figure comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Budget {
    /// Bytes.
    pub bytes: u64,
    /// Whether the figure is the limit set by [`set_limit`] (else the memory available).
    pub from_limit: bool,
}

impl Budget {
    /// The budget now: the lower of the limit and the memory available; `None` when neither is
    /// known.
    pub fn now() -> Option<Budget> {
        let available = available_bytes();
        match (limit(), available) {
            (Some(l), Some(a)) if l <= a => Some(Budget { bytes: l, from_limit: true }),
            (Some(l), None) => Some(Budget { bytes: l, from_limit: true }),
            (_, Some(a)) => Some(Budget { bytes: a, from_limit: false }),
            (None, None) => None,
        }
    }

    fn describe(&self) -> String {
        if self.from_limit {
            format!("the memory limit (--max-memory) is {}", human_bytes(self.bytes))
        } else {
            format!("{} {} available", human_bytes(self.bytes), if self.bytes == 1 { "is" } else { "are" })
        }
    }
}

/// Refuses a request of `bytes` that the budget cannot hold: the error is at JSON path `path`
/// and reads "`what` needs N for `purpose`; M are available" (`what`: e.g. "a 65536×65536
/// film", `purpose`: "its image buffers").
pub fn check(path: &str, bytes: u64, what: impl FnOnce() -> String, purpose: &str) -> Result<()> {
    match refusal(bytes, what, purpose) {
        Some(message) => Err(SceneError::at(path, message)),
        None => Ok(()),
    }
}

/// The message refusing `bytes` (as [`check`] words it), or `None` when the budget holds them.
pub fn refusal(bytes: u64, what: impl FnOnce() -> String, purpose: &str) -> Option<String> {
    let budget = Budget::now()?;
    (bytes > budget.bytes).then(|| format!("{} needs {} for {purpose}; {}", what(), human_bytes(bytes), budget.describe()))
}

/// Parses a memory size: bytes (`1000000`) or a number with a unit, binary (`KiB`, `MiB`, `GiB`,
/// `TiB`) or the customary one-letter forms read as binary (`K`, `M`, `G`, `T`, also `KB` …):
/// `512M`, `1.5GiB`, `8g`.
pub fn parse_size(text: &str) -> std::result::Result<u64, String> {
    let t = text.trim();
    let split = t.find(|c: char| !(c.is_ascii_digit() || c == '.')).unwrap_or(t.len());
    let (number, unit) = (&t[..split], t[split..].trim());
    let value: f64 = number.parse().map_err(|_| format!("expected a size such as 512M or 4GiB, found `{text}`"))?;
    let shift = match unit.to_ascii_lowercase().as_str() {
        "" | "b" => 0,
        "k" | "kb" | "kib" => 10,
        "m" | "mb" | "mib" => 20,
        "g" | "gb" | "gib" => 30,
        "t" | "tb" | "tib" => 40,
        _ => return Err(format!("unknown unit `{unit}` in `{text}`; expected B, K, M, G or T (binary: KiB, MiB, GiB, TiB)")),
    };
    let bytes = value * (1u64 << shift) as f64;
    if !(bytes.is_finite() && bytes >= 1.0 && bytes < u64::MAX as f64) {
        return Err(format!("expected a size of at least one byte, found `{text}`"));
    }
    Ok(bytes as u64)
}

/// The memory available to this process now, where the system says (Linux).
pub fn available_bytes() -> Option<u64> {
    let meminfo = std::fs::read_to_string("/proc/meminfo").ok()?;
    let kib = |key: &str| {
        meminfo.lines().find_map(|l| l.strip_prefix(key)?.trim().strip_suffix("kB")?.trim().parse::<u64>().ok())
    };
    let available = kib("MemAvailable:").or_else(|| kib("MemFree:"))?.saturating_mul(1024);
    Some(match cgroup_room() {
        Some(room) => available.min(room),
        None => available,
    })
}

/// What the process's cgroup (v2, else v1) still allows: its limit minus its current use.
fn cgroup_room() -> Option<u64> {
    let read = |p: &str| std::fs::read_to_string(p).ok().and_then(|s| s.trim().parse::<u64>().ok());
    let own = std::fs::read_to_string("/proc/self/cgroup").ok()?;
    // cgroup v2: the line `0::/path`.
    if let Some(path) = own.lines().find_map(|l| l.strip_prefix("0::")) {
        let dir = format!("/sys/fs/cgroup{}", path.trim_end_matches('/'));
        if let (Some(max), current) = (read(&format!("{dir}/memory.max")), read(&format!("{dir}/memory.current"))) {
            return Some(max.saturating_sub(current.unwrap_or(0)));
        }
    }
    // cgroup v1: a limit near u64::MAX means none.
    let max = read("/sys/fs/cgroup/memory/memory.limit_in_bytes").filter(|&m| m < 1 << 60)?;
    Some(max.saturating_sub(read("/sys/fs/cgroup/memory/memory.usage_in_bytes").unwrap_or(0)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_parse_in_binary_units() {
        assert_eq!(parse_size("1000"), Ok(1000));
        assert_eq!(parse_size("512M"), Ok(512 << 20));
        assert_eq!(parse_size("1.5GiB"), Ok(3 << 29));
        assert_eq!(parse_size(" 8g "), Ok(8 << 30));
        assert!(parse_size("12 parsecs").unwrap_err().contains("unknown unit"));
        assert!(parse_size("-1G").is_err());
        assert!(parse_size("0").is_err());
        assert!(parse_size("G").is_err());
    }

    #[test]
    fn this_machine_reports_its_memory() {
        // Linux (every machine these tests run on) has /proc/meminfo; the figure is plausible.
        let a = available_bytes().expect("MemAvailable");
        assert!(a > 16 << 20 && a < 1 << 50, "{a}");
    }
}
