//! `dlc::alloc::CachingAllocator` as this test binary's global allocator: freed large blocks are
//! reused by the next request of their size class, contents survive `realloc`, zeroed requests
//! come back zeroed, and cached plus live large bytes never exceed the largest live amount.
//!
//! One test function: the allocator's counters are process-wide, and tests in one binary run on
//! parallel threads.

use dlc::alloc::{CLASS, CachingAllocator, LARGE, large_block_bytes};

#[global_allocator]
static ALLOC: CachingAllocator = CachingAllocator;

/// Live + cached large bytes stay under the peak of live ones.
fn assert_bounded(what: &str) {
    let (live, cached, peak) = large_block_bytes();
    assert!(
        live + cached <= peak,
        "{what}: live {live} + cached {cached} > peak {peak}"
    );
}

#[test]
fn large_blocks_are_reused_zeroed_where_asked_and_bounded_by_the_peak() {
    let n = LARGE / 4 + 1000; // f32s: just over the threshold
    // A freed block is the next same-class block (LIFO reuse), at page alignment.
    let a = vec![1.5f32; n];
    let pa = a.as_ptr() as usize;
    assert!(pa.is_multiple_of(16), "large blocks are 16-byte aligned");
    drop(a);
    let (_, cached, _) = large_block_bytes();
    assert!(
        cached >= n * 4,
        "the freed block is cached ({cached} bytes)"
    );
    let b: Vec<f32> = vec![0.0; n + 10]; // same class (sizes round up to CLASS)
    assert_eq!(b.as_ptr() as usize, pa, "the cached block is reused");
    // alloc_zeroed on a reused block that held 1.5s: every value is 0.
    assert!(b.iter().all(|&v| v == 0.0), "a reused zeroed block is zero");
    assert_bounded("after reuse");

    // A different class does not take the cached block; a miss returns old blocks first so the
    // total stays under the peak.
    drop(b);
    let big = vec![2u8; 3 * LARGE];
    assert_bounded("after a miss");
    let (_, cached, _) = large_block_bytes();
    assert_eq!(cached, 0, "the miss returned the smaller cached block");
    drop(big);

    // realloc keeps the contents, across classes and from small to large.
    let mut v: Vec<u32> = (0..1000).collect();
    v.reserve_exact(LARGE / 4); // small → large
    v.extend(1000..(LARGE / 4) as u32);
    v.reserve_exact(LARGE); // large → larger class
    assert!(v.iter().enumerate().all(|(i, &x)| x == i as u32));
    v.truncate(10);
    v.shrink_to_fit(); // large → small
    assert_eq!(v, (0..10).collect::<Vec<u32>>());
    assert_bounded("after reallocs");

    // Many sizes, freed and asked again in another order: always bounded, values intact.
    let mut blocks: Vec<Vec<u8>> = (1..6u8)
        .map(|k| vec![k; LARGE + usize::from(k) * CLASS])
        .collect();
    blocks.reverse();
    for (i, b) in blocks.iter().enumerate() {
        assert!(b.iter().all(|&x| usize::from(x) == 5 - i));
    }
    blocks.truncate(2);
    let again: Vec<Vec<u8>> = (1..4u8).map(|k| vec![k; LARGE + 2 * CLASS]).collect();
    assert!(
        again
            .iter()
            .zip(1..)
            .all(|(b, k)| b.iter().all(|&x| x == k))
    );
    assert_bounded("after mixed sizes");
    drop((blocks, again));

    // A fresh zeroed block (a class never seen) is zero; so is a reused one of another content.
    let fresh = vec![0u16; 7 * LARGE / 2 + 3];
    assert!(fresh.iter().all(|&x| x == 0));
    drop(fresh);

    // Wider alignment is the system allocator's: honoured, and not counted.
    let before = large_block_bytes();
    let wide = std::alloc::Layout::from_size_align(LARGE, 64 << 10).unwrap();
    // SAFETY: a valid non-zero layout, freed with the same layout.
    unsafe {
        let p = std::alloc::alloc(wide);
        assert!(!p.is_null() && (p as usize).is_multiple_of(64 << 10));
        std::alloc::dealloc(p, wide);
    }
    assert_eq!(
        large_block_bytes(),
        before,
        "a 64 KiB-aligned block is not cached"
    );

    // A request too large to round up to a class fails as an error, not a panic in the allocator.
    let mut huge: Vec<u8> = Vec::new();
    assert!(huge.try_reserve_exact(isize::MAX as usize).is_err());
    assert!(
        huge.try_reserve_exact(isize::MAX as usize - CLASS / 2)
            .is_err()
    );
    assert_bounded("after failed requests");
}
