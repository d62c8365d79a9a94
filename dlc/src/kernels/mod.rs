//! Faster CPU forms of burn ops, with burn's maths and parameters: the first encoder and last
//! decoder layers as space-to-depth / sub-pixel convs (`conv`), every conv as im2col + GEMM in one
//! autodiff node (`conv_gemm`, config `gemm_convs`), and ELU and the GRU gates as single autodiff
//! nodes with a hand-written backward (`fused`, config `fused_gru`; design in
//! `dlc/docs/fused-ops.md`), whose exponentials can run eight lanes at a time (`vmath`, config
//! `simd_math`). Each runs on burn-flex only and falls back to burn's composition on
//! any other device.

pub mod conv;
pub mod conv_gemm;
pub mod fused;
pub mod vmath;

use burn::tensor::Tensor;

/// A tensor's values on the host, in row-major order.
pub fn to_vec<const D: usize>(t: Tensor<D>) -> Vec<f32> {
    t.into_data().try_into_vec_as::<f32>().expect("f32 tensor")
}
