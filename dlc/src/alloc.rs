//! Allocator tuning for training: keep freed memory for reuse instead of giving it back to the OS.
//!
//! A train step allocates and frees the same tensor sizes thousands of times (activations, their
//! gradients, the zero-filled gradients of every `narrow`). glibc's default serves each block over its
//! adaptive mmap threshold with a fresh `mmap` and trims the heap top on free, so the kernel zeroes
//! new pages again and again: `clear_page_erms` was 4–8 % of a `quick` `dlc` step under perf, and the
//! process took 228k page faults in 6 steps. With the thresholds below it took 57k, and a `quick`
//! `individual` step was about 7 % faster (interleaved A/B, one thread).
//!
//! Only the allocator's bookkeeping changes: no number a run computes depends on it.

/// Largest block glibc serves from its heaps (its own cap, `HEAP_MAX_SIZE / 2` on 64-bit).
const MMAP_THRESHOLD: i32 = 32 << 20;
/// Freed memory at the heap top kept before trimming: a `quick` step's working set fits many times.
const TRIM_THRESHOLD: i32 = 256 << 20;
/// Extra memory requested on each heap growth, so growing in small steps does not fault each time.
const TOP_PAD: i32 = 64 << 20;

/// Sets glibc's malloc thresholds for a training process. Call once at the start of `main`; a no-op
/// where the C library is not glibc. Returns whether every setting was accepted.
pub fn keep_freed_memory() -> bool {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    {
        // SAFETY: mallopt takes plain integers, only changes allocator parameters and locks the
        // arenas itself (thread-safe in glibc).
        unsafe {
            libc::mallopt(libc::M_MMAP_THRESHOLD, MMAP_THRESHOLD) == 1
                && libc::mallopt(libc::M_TRIM_THRESHOLD, TRIM_THRESHOLD) == 1
                && libc::mallopt(libc::M_TOP_PAD, TOP_PAD) == 1
        }
    }
    #[cfg(not(all(target_os = "linux", target_env = "gnu")))]
    {
        false
    }
}

#[cfg(test)]
mod tests {
    #[test]
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    fn glibc_accepts_the_thresholds() {
        assert!(super::keep_freed_memory());
        // Allocation still works under the new thresholds, on both sides of the mmap threshold.
        let small = vec![1u8; 1 << 20];
        let large = vec![2u8; 64 << 20];
        assert_eq!(
            small[small.len() - 1] as usize + large[large.len() - 1] as usize,
            3
        );
    }
}
