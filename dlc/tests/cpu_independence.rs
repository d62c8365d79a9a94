//! The two vendored crates' contracts (vendor/README.md): nothing a training sums may depend on the
//! CPU it runs on, among x86-64 CPUs with AVX2 and FMA.
//! * macerator (burn-flex's SIMD kernels) never picks its AVX-512 backend, whose 16-lane sums
//!   round differently from AVX2's 8-lane ones;
//! * gemm's k blocks, which decide where a product's sum is split, have the same depth whatever
//!   L1 cache the machine reports.

/// Without the vendored copy this reads `V4` on any AVX-512 machine.
#[test]
fn burn_flex_simd_never_dispatches_to_avx512() {
    let arch = format!("{:?}", macerator::Arch::detect());
    assert!(
        !arch.starts_with("V4"),
        "macerator dispatches to {arch}: its `avx512` feature is on again (vendor/README.md)"
    );
}

/// The depth `kc` gemm-common gives a large product, for the register blocks of gemm's f32 kernels.
/// Upstream sized it from the detected L1: a 48 KiB 12-way L1 gave 1024 for `mr` = 16 where a
/// 32 KiB 8-way one gives 512. The vendored copy always uses the fixed
/// 32 KiB 8-way geometry, so these are the same numbers on every machine.
#[test]
fn gemm_k_blocks_do_not_depend_on_the_detected_cache() {
    use gemm_common::cache::kernel_params;
    // (mr, nr, kc): the blocks of gemm-f32's AVX2 kernels (8 lanes × 1–3 registers, 4 columns).
    for (mr, nr, kc) in [(8, 4, 1024), (16, 4, 512), (24, 4, 512)] {
        let p = kernel_params(1024, 1024, 4096, mr, nr, size_of::<f32>());
        assert_eq!(
            p.kc, kc,
            "kc for mr {mr}, nr {nr}: the cache-independent sizing is gone (vendor/README.md)"
        );
    }
    // A product no deeper than one block is never split.
    assert_eq!(kernel_params(1024, 1024, 300, 16, 4, 4).kc, 300);
}
