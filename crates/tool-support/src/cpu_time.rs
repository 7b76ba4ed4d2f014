//! CPU time of this process: what the benchmarks divide by on a shared machine, where the
//! wall time measures the other jobs too.

/// CPU seconds (user and system, all threads) this process has used so far, to the nanosecond
/// (`CLOCK_PROCESS_CPUTIME_ID`; the 100 Hz ticks of `/proc/self/stat` were 10% of a 0.1 s
/// measurement). None where the clock is missing.
pub fn cpu_seconds() -> Option<f64> {
    #[cfg(unix)]
    {
        let mut ts = libc::timespec {
            tv_sec: 0,
            tv_nsec: 0,
        };
        // SAFETY: clock_gettime writes only the timespec it is given.
        let r = unsafe { libc::clock_gettime(libc::CLOCK_PROCESS_CPUTIME_ID, &mut ts) };
        (r == 0).then_some(ts.tv_sec as f64 + ts.tv_nsec as f64 * 1e-9)
    }
    #[cfg(not(unix))]
    {
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::{Duration, Instant};

    /// Work moves the clock by far less than a 100 Hz tick can show, and never backwards.
    #[test]
    fn cpu_time_advances_finely_with_work() {
        let Some(start) = cpu_seconds() else {
            return;
        };
        let wall = Instant::now();
        let mut last = start;
        let mut x = 1u64;
        while last - start < 1e-4 {
            for _ in 0..1000 {
                x = x.wrapping_mul(6364136223846793005).wrapping_add(1);
            }
            let now = cpu_seconds().unwrap();
            assert!(now >= last, "went back from {last} to {now}");
            last = now;
            assert!(
                wall.elapsed() < Duration::from_secs(5),
                "the clock did not move"
            );
        }
        std::hint::black_box(x);
        // A tick-based clock could only have moved by a whole tick (0.01 s).
        assert!(last - start < 5e-3, "moved by {} s", last - start);
    }
}
