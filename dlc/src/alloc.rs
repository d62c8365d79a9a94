//! Allocator tuning for training: keep freed memory for reuse instead of giving it back to the OS.
//!
//! A train step allocates and frees the same tensor sizes thousands of times (activations, their
//! gradients, the zero-filled gradients of every `narrow`). glibc's default serves each block over its
//! adaptive mmap threshold with a fresh `mmap` and trims the heap top on free, so the kernel zeroes
//! new pages again and again; the thresholds below keep that memory for reuse
//! (`docs/experiments.md#allocator`).
//!
//! Only the allocator's bookkeeping changes: no number a run computes depends on it.

use std::alloc::{GlobalAlloc, Layout, System};
use std::collections::BTreeMap;
use std::sync::Mutex;

/// Largest block glibc serves from its heaps (its own cap, `HEAP_MAX_SIZE / 2` on 64-bit).
const MMAP_THRESHOLD: i32 = 32 << 20;
/// Freed memory at the heap top kept before trimming: a `quick` step's working set fits many times.
const TRIM_THRESHOLD: i32 = 256 << 20;
/// Extra memory requested on each heap growth, so growing in small steps does not fault each time.
const TOP_PAD: i32 = 64 << 20;

/// The global allocator of the training binaries: the system allocator, plus a cache of freed
/// blocks of at least [`LARGE`] bytes for reuse by the next request of the same size class.
///
/// *Why:* glibc serves every block over its mmap threshold (at most 32 MiB, [`MMAP_THRESHOLD`]) with
/// a fresh `mmap` and unmaps it on free, and a thread's arena does so for any block too large for
/// its 64 MiB heap whatever the settings. At `paper` a train step allocates and frees gigabytes of
/// such blocks, so the kernel would fault in and zero every page again on every step
/// (`docs/experiments.md#allocator`). The step reuses the same shapes every time, so a freed block is
/// nearly always wanted again.
///
/// **Memory bound (large blocks):** cached plus live large blocks never exceed the largest amount
/// of live large blocks seen so far. A request the cache cannot serve first returns the oldest
/// cached blocks to the system until the fresh block fits under that mark. The cache gives memory
/// back only then: after a phase of large blocks, a phase of small ones (or evaluation after
/// training) runs beside what the cache holds. Sizes round up to [`CLASS`].
///
/// No system call runs under the cache's lock (a fresh block is reserved in the counters, then
/// allocated unlocked), and a fresh zeroed block comes from `calloc` (16-byte alignment keeps std on
/// that path), whose mmap'd pages are zero without a memset.
///
/// Smaller blocks go straight to the system allocator (glibc's per-thread arenas already reuse
/// them, with [`keep_freed_memory`]'s thresholds). No number a run computes depends on any of this.
pub struct CachingAllocator;

/// Blocks from this size up are cached: glibc's mmap threshold as [`keep_freed_memory`] sets it,
/// below which its arenas keep freed memory themselves.
pub const LARGE: usize = MMAP_THRESHOLD as usize;
/// Size classes of cached blocks: sizes round up to a multiple of this (at most 0.2 % more).
pub const CLASS: usize = 64 << 10;
/// Alignment of every cached block: glibc's own (std's `MIN_ALIGN` on x86-64 and aarch64 Linux),
/// so `System.alloc_zeroed` is `calloc`. Tensors are `Vec`s of ≤ 16-byte elements; a request
/// aligned wider goes to the system allocator.
const BLOCK_ALIGN: usize = 16;

/// The cache: free blocks by class (newest last, reused first) and by age (oldest returned first).
struct Cache {
    by_class: BTreeMap<usize, Vec<(u64, usize)>>,
    by_age: BTreeMap<u64, (usize, usize)>,
    next_age: u64,
    cached: usize,
    live: usize,
    peak: usize,
}

static CACHE: Mutex<Cache> = Mutex::new(Cache {
    by_class: BTreeMap::new(),
    by_age: BTreeMap::new(),
    next_age: 0,
    cached: 0,
    live: 0,
    peak: 0,
});

/// Bytes in large blocks: `(live, cached, peak live)`; for tests and benchmarks.
pub fn large_block_bytes() -> (usize, usize, usize) {
    let c = lock();
    (c.live, c.cached, c.peak)
}

fn lock() -> std::sync::MutexGuard<'static, Cache> {
    // Nothing panics while the lock is held (see the GlobalAlloc impl), so a poisoned lock would
    // still hold a consistent cache.
    CACHE.lock().unwrap_or_else(|e| e.into_inner())
}

/// The class of a cached request, or `None` for the system allocator (small, aligned wider than
/// [`BLOCK_ALIGN`], or too large to round up to a valid layout: the system allocator then fails it).
fn class(layout: Layout) -> Option<usize> {
    if layout.size() < LARGE || layout.align() > BLOCK_ALIGN {
        return None;
    }
    let class = layout.size().checked_next_multiple_of(CLASS)?;
    Layout::from_size_align(class, BLOCK_ALIGN)
        .is_ok()
        .then_some(class)
}

/// The layout of a class's blocks (valid: `class` checked it; called outside the lock).
fn block_layout(class: usize) -> Layout {
    Layout::from_size_align(class, BLOCK_ALIGN).expect("`class` returns only valid sizes")
}

impl Cache {
    /// A cached block of `class`, newest first.
    fn take(&mut self, class: usize) -> Option<*mut u8> {
        let blocks = self.by_class.get_mut(&class)?;
        let (age, ptr) = blocks.pop()?;
        if blocks.is_empty() {
            self.by_class.remove(&class);
        }
        self.by_age.remove(&age);
        self.cached -= class;
        Some(ptr as *mut u8)
    }

    /// The oldest cached block, taken out of the cache, while `class` more bytes would not fit under
    /// the peak; the caller returns it to the system after unlocking.
    fn evict_one(&mut self, class: usize) -> Option<(usize, usize)> {
        if self.cached == 0 || self.live + self.cached + class <= self.peak {
            return None;
        }
        let (age, (c, ptr)) = self.by_age.pop_first()?;
        if let Some(blocks) = self.by_class.get_mut(&c) {
            blocks.retain(|&(a, _)| a != age);
            if blocks.is_empty() {
                self.by_class.remove(&c);
            }
        }
        self.cached -= c;
        Some((c, ptr))
    }

    fn put(&mut self, class: usize, ptr: *mut u8) {
        let age = self.next_age;
        self.next_age += 1;
        self.by_class
            .entry(class)
            .or_default()
            .push((age, ptr as usize));
        self.by_age.insert(age, (class, ptr as usize));
        self.cached += class;
    }
}

// SAFETY: small requests are System's own; a large one gets a block of at least its size at
// BLOCK_ALIGN (≥ its alignment), owned by the caller until `dealloc` hands it back to the cache.
// The cache's own bookkeeping (BTreeMap nodes, the per-class Vecs) allocates only small blocks,
// which never take the lock, so the lock is never taken twice on one thread; nothing under the
// lock panics (counters move by amounts they hold, layouts were validated by `class`).
unsafe impl GlobalAlloc for CachingAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        match class(layout) {
            // SAFETY: the caller's layout, as GlobalAlloc requires.
            None => unsafe { System.alloc(layout) },
            Some(c) => large(c, None),
        }
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        match class(layout) {
            // SAFETY: as above.
            None => unsafe { System.alloc_zeroed(layout) },
            Some(c) => large(c, Some(layout.size())),
        }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        match class(layout) {
            // SAFETY: `ptr` came from System.alloc with this layout (same `class` test).
            None => unsafe { System.dealloc(ptr, layout) },
            Some(c) => {
                let mut cache = lock();
                cache.live -= c;
                cache.put(c, ptr);
            }
        }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let new = Layout::from_size_align(new_size, layout.align()).expect("GlobalAlloc contract");
        match (class(layout), class(new)) {
            // SAFETY: both small: System's own realloc of its own block.
            (None, None) => unsafe { System.realloc(ptr, layout, new_size) },
            // Same class: the block already has room.
            (Some(a), Some(b)) if a == b => ptr,
            _ => {
                // SAFETY: a fresh block of `new`, the old one's bytes copied (the smaller size),
                // then the old one released; the GlobalAlloc contract of `realloc`.
                unsafe {
                    let fresh = self.alloc(new);
                    if !fresh.is_null() {
                        std::ptr::copy_nonoverlapping(ptr, fresh, layout.size().min(new_size));
                        self.dealloc(ptr, layout);
                    }
                    fresh
                }
            }
        }
    }
}

/// A block of `class` bytes: a cached one (its first `zeroed` bytes zeroed, if given), else a fresh
/// one from the system, after returning the oldest cached blocks that would not fit under the peak.
fn large(class: usize, zeroed: Option<usize>) -> *mut u8 {
    loop {
        let mut cache = lock();
        if let Some(ptr) = cache.take(class) {
            cache.live += class;
            drop(cache);
            if let Some(n) = zeroed {
                // SAFETY: the block holds `class` ≥ n bytes, now owned by this request.
                unsafe { std::ptr::write_bytes(ptr, 0, n) };
            }
            return ptr;
        }
        if let Some((c, ptr)) = cache.evict_one(class) {
            drop(cache);
            // SAFETY: the block came from System with this class's layout and is no one's now.
            unsafe { System.dealloc(ptr as *mut u8, block_layout(c)) };
            continue; // and look again: another thread may have freed a block of this class
        }
        // Reserved before the system call, so the bound holds while the lock is released.
        cache.live += class;
        cache.peak = cache.peak.max(cache.live);
        drop(cache);
        let layout = block_layout(class);
        // SAFETY: a valid, non-zero layout.
        let ptr = unsafe {
            if zeroed.is_some() {
                System.alloc_zeroed(layout)
            } else {
                System.alloc(layout)
            }
        };
        if ptr.is_null() {
            lock().live -= class;
        }
        return ptr;
    }
}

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
