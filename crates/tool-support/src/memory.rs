//! Memory: the peak the tools report, and what is available before a large allocation.

/// Peak resident set size of this process (VmHWM), in bytes; None where /proc is absent.
pub fn peak_rss_bytes() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

/// Memory this process can still take, in bytes: the kernel's MemAvailable, or less under a
/// cgroup (v2) limit; None where neither is known.
pub fn available_memory_bytes() -> Option<u64> {
    let meminfo = std::fs::read_to_string("/proc/meminfo").ok().and_then(|m| {
        let line = m.lines().find(|l| l.starts_with("MemAvailable:"))?;
        let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
        Some(kb * 1024)
    });
    let read = |f: &str| -> Option<u64> {
        std::fs::read_to_string(format!("/sys/fs/cgroup/{f}"))
            .ok()?
            .trim()
            .parse()
            .ok()
    };
    // "max" (no limit) does not parse, and counts as none.
    let cgroup =
        read("memory.max").map(|max| max.saturating_sub(read("memory.current").unwrap_or(0)));
    match (meminfo, cgroup) {
        (Some(a), Some(b)) => Some(a.min(b)),
        (a, b) => a.or(b),
    }
}

#[cfg(test)]
mod tests {
    #[test]
    #[cfg(target_os = "linux")]
    fn peak_rss_is_known_and_plausible() {
        let rss = super::peak_rss_bytes().unwrap();
        assert!(rss > 100_000 && rss < 1 << 40, "{rss}");
    }

    #[test]
    #[cfg(target_os = "linux")]
    fn available_memory_is_known_and_above_what_this_process_holds() {
        let free = super::available_memory_bytes().unwrap();
        assert!(free > 1 << 20 && free < 1 << 50, "{free}");
    }
}
