//! Backing the photon array with huge pages (Linux's transparent huge pages, on request):
//! the heap layout's permutation reads photons all over the array, and with 4 KiB pages
//! nearly every read also misses the TLB, whose page walks (a couple at a time) then bound the
//! speed; with 2 MiB pages the TLB covers the whole array. A hint only: where the kernel
//! declines (huge pages off, another system), nothing changes but the speed.

/// Asks for huge pages under the whole capacity of `v` (its unused part too, so that photons
/// read into it later land on huge pages). Call it after reserving, before filling: pages
/// already touched keep their size.
pub fn advise_huge_pages<T>(v: &mut Vec<T>) {
    #[cfg(target_os = "linux")]
    {
        const HUGE: usize = 2 << 20;
        let start = v.as_mut_ptr() as usize;
        let end = start + v.capacity() * std::mem::size_of::<T>();
        // The whole huge pages inside the allocation.
        let (lo, hi) = (start.next_multiple_of(HUGE), end / HUGE * HUGE);
        if hi > lo {
            // SAFETY: [lo, hi) lies inside v's allocation; MADV_HUGEPAGE changes no content
            // and no permission, only how the kernel backs the pages (the result is ignored:
            // it is a hint).
            unsafe {
                libc::madvise(lo as *mut libc::c_void, hi - lo, libc::MADV_HUGEPAGE);
            }
        }
    }
    #[cfg(not(target_os = "linux"))]
    let _ = v;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn advising_keeps_the_contents_and_tolerates_any_size() {
        for n in [0usize, 1, 1000, 3 << 20] {
            let mut v: Vec<u32> = Vec::with_capacity(n);
            advise_huge_pages(&mut v);
            v.extend((0..n as u32).map(|i| i.wrapping_mul(2_654_435_761)));
            advise_huge_pages(&mut v);
            assert!(
                v.iter()
                    .enumerate()
                    .all(|(i, &x)| x == (i as u32).wrapping_mul(2_654_435_761))
            );
        }
    }
}
