//! The encoder's and decoder's conv layers for each image size.

use serde::{Deserialize, Serialize};

/// One conv / transposed-conv layer: kernel, stride, output padding (transposed only).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct ConvLayer {
    pub kernel: usize,
    pub stride: usize,
    #[serde(default)]
    pub out_pad: usize,
}

const fn cl(kernel: usize, stride: usize, out_pad: usize) -> ConvLayer {
    ConvLayer {
        kernel,
        stride,
        out_pad,
    }
}

/// Encoder and decoder layer geometry for an image size.
///
/// * 96 (paper, `docs/dlc.md#networks`): encoder k4 s3, k4 s2 ×3 → 31, 14, 6, 2 (2×2×8d = 1024 for
///   d = 32); decoder 1 → k5 s2 → 5 → k5 s2 → 13 → k6 s2 (+output_padding 1 **[choice]**: the table's
///   31 is unreachable otherwise) → 31 → k6 s3 → 96.
/// * 32 (`quick`, `smoke`: the env's 96×96 frame block-averaged 3×3) **[choice]**: encoder k4 s2 ×3 then
///   k2 s1 → 15, 6, 2, 1 (1×1×8d); decoder 1 → k2 s1 → 2 → k4 s2 → 6 → k4 s2 → 14 → k6 s2 → 32. Same
///   number of layers as the paper so the code path is the same; this decoder costs about a third of
///   Dreamer's 64 px stack adapted to 32 (`docs/experiments.md#the-32-px-decoder`).
pub fn conv_geometry(image_size: usize) -> Option<([ConvLayer; 4], [ConvLayer; 4])> {
    match image_size {
        96 => Some((
            [cl(4, 3, 0), cl(4, 2, 0), cl(4, 2, 0), cl(4, 2, 0)],
            [cl(5, 2, 0), cl(5, 2, 0), cl(6, 2, 1), cl(6, 3, 0)],
        )),
        32 => Some((
            [cl(4, 2, 0), cl(4, 2, 0), cl(4, 2, 0), cl(2, 1, 0)],
            [cl(2, 1, 0), cl(4, 2, 0), cl(4, 2, 0), cl(6, 2, 0)],
        )),
        _ => None,
    }
}
