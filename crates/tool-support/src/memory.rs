//! Peak memory, as the tools report it.

/// Peak resident set size of this process (VmHWM), in bytes; None where /proc is absent.
pub fn peak_rss_bytes() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

#[cfg(test)]
mod tests {
    #[test]
    #[cfg(target_os = "linux")]
    fn peak_rss_is_known_and_plausible() {
        let rss = super::peak_rss_bytes().unwrap();
        assert!(rss > 100_000 && rss < 1 << 40, "{rss}");
    }
}
