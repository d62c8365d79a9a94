//! The matrix-product FLOPs of one train step, counted from the networks' shapes
//! (`docs/dlc.md#the-train-steps-flops`): every dense layer, convolution and transposed convolution of
//! the forward pass, and of the backward pass the gradients it needs (a weight's where the weight
//! trains in that pass, an input's where the input depends on a trained parameter). Elementwise work
//! is not counted. This is what PyTorch's `FlopCounterMode` counts over the same step, and the
//! quantity a train step's time is held against: at a machine's GEMM peak it is the step's limit.

use crate::config::{DlcConfig, Method, conv_geometry};
use crate::rssm::ACT;
use serde::Serialize;

/// A train step's FLOPs by part (forward and backward together).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct StepFlops {
    /// Encoder (and `dlc`'s observer) over the batch's images.
    pub encoder: f64,
    /// The RSSM filter over the sequences (prior and posterior steps).
    pub filter: f64,
    /// Decoder and reward head over the posterior features.
    pub heads: f64,
    /// Imagination: the action model and the frozen prior steps over the horizon.
    pub imagination: f64,
    /// Reward and value heads over the imagined features (bootstraps and the value loss).
    pub returns: f64,
    pub total: f64,
}

/// One product's FLOPs in a pass: `fwd` once, plus the input's and the weight's gradient where
/// needed (each costs what the forward product does).
fn pass(fwd: f64, input_grad: bool, weight_grad: bool) -> f64 {
    fwd * (1.0 + f64::from(u8::from(input_grad)) + f64::from(u8::from(weight_grad)))
}

/// A dense layer of `rows` rows, `i` → `o`.
fn dense(rows: usize, i: usize, o: usize, input_grad: bool, weight_grad: bool) -> f64 {
    pass(2.0 * (rows * i * o) as f64, input_grad, weight_grad)
}

/// An MLP with these widths over `rows` rows; the first layer's input gradient only if `input_grad`.
fn mlp(rows: usize, dims: &[usize], input_grad: bool, weight_grad: bool) -> f64 {
    dims.windows(2)
        .enumerate()
        .map(|(k, w)| dense(rows, w[0], w[1], input_grad || k > 0, weight_grad))
        .sum()
}

impl StepFlops {
    pub fn of(c: &DlcConfig) -> Self {
        let (enc, dec) = conv_geometry(c.image_size).expect("validated image size");
        let (l, b, h) = (c.seq_len, c.batch, c.horizon);
        let n = c.method.cell_agents();
        let (dd, z, hid, u, e) = (
            c.deter,
            c.stoch,
            c.rssm_hidden,
            c.head_units,
            c.embed_size(),
        );
        let feat = c.feat_size();
        let sym = if n == 2 && c.symmetrize { 2 } else { 1 };
        let combos = if c.method == Method::Dlc { 3 } else { 1 };

        // Encoder: 2·L·B images; every weight trains, the images need no gradient.
        let images = 2 * l * b;
        let ch = [
            3,
            c.cnn_depth,
            2 * c.cnn_depth,
            4 * c.cnn_depth,
            8 * c.cnn_depth,
        ];
        let mut side = c.image_size;
        let mut one_encoder = 0.0;
        for (i, layer) in enc.iter().enumerate() {
            side = (side - layer.kernel) / layer.stride + 1;
            let fwd = 2.0 * (images * side * side * ch[i + 1] * ch[i] * layer.kernel.pow(2)) as f64;
            one_encoder += pass(fwd, i > 0, true);
        }
        let encoder = one_encoder * if c.method == Method::Dlc { 2.0 } else { 1.0 };

        // A prior step over `rows` cells (the symmetrised cell runs 2× the rows): img_in, the GRU's
        // two products, the prior head. `state_grad`: the previous state depends on a trained
        // parameter; `act_grad`: so does the action; `train`: the RSSM's weights train.
        let prior = |rows: usize, state_grad: bool, act_grad: bool, train: bool| -> f64 {
            let r = rows * sym;
            dense(r, n * (z + ACT), n * hid, state_grad || act_grad, train)
                + dense(r, n * hid, 3 * n * dd, true, train)
                + dense(r, n * dd, 3 * n * dd, state_grad, train)
                + mlp(r, &[n * dd, n * hid, 2 * n * z], true, train)
        };
        // Filter: M cells per step, every weight trains; the zero initial state needs no gradient.
        let m = if n == 2 { combos * b } else { 2 * b };
        let posterior = mlp(m * sym, &[n * dd + n * e, n * hid, 2 * n * z], true, true);
        let filter: f64 = (0..l)
            .map(|t| prior(m, t > 0, false, true) + posterior)
            .sum();

        // Decoder and reward head over every agent's posterior feature.
        let rows = 2 * l * b * combos;
        let width = 32 * c.cnn_depth;
        let dch = [width, 4 * c.cnn_depth, 2 * c.cnn_depth, c.cnn_depth, 3];
        let mut side = 1;
        let mut decoder = dense(rows, feat, width, true, true);
        for (i, layer) in dec.iter().enumerate() {
            let fwd = 2.0 * (rows * side * side * dch[i] * dch[i + 1] * layer.kernel.pow(2)) as f64;
            decoder += pass(fwd, true, true);
            side = (side - 1) * layer.stride + layer.kernel + layer.out_pad;
        }
        let heads = decoder + mlp(rows, &[feat, u, u, 1], true, true);

        // Imagination from the detached posterior states (combination (z¹, z²)): per step the action
        // model on every agent row, then a frozen prior step on the cells.
        let cells = if n == 2 { l * b } else { 2 * l * b };
        let agent_rows = 2 * l * b;
        let imagination: f64 = (0..h)
            .map(|k| {
                mlp(agent_rows, &[feat, u, u, u, u, 2 * ACT], k > 0, true)
                    + prior(cells, k > 0, true, false)
            })
            .sum();

        // Over the H·2LB imagined features: the frozen reward and value heads (their gradients flow
        // into the actions), and the live value model on the detached features (its own loss).
        let all = h * agent_rows;
        let returns = mlp(all, &[feat, u, u, 1], true, false)
            + mlp(all, &[feat, u, u, u, 1], true, false)
            + mlp(all, &[feat, u, u, u, 1], false, true);

        let total = encoder + filter + heads + imagination + returns;
        Self {
            encoder,
            filter,
            heads,
            imagination,
            returns,
            total,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// PyTorch's `FlopCounterMode` over one step of `scripts/reference/torch_train_step.py` (torch
    /// 2.16; `paper` at batch 2, since every product's rows scale with the batch):
    /// `docs/experiments.md#the-train-steps-flops-and-this-machines-limit`.
    const TORCH: [(Method, &str, usize, f64); 6] = [
        (Method::Individual, "quick", 12, 2_777_029_632.0),
        (Method::Joint, "quick", 12, 4_509_904_896.0),
        (Method::Dlc, "quick", 12, 7_238_258_688.0),
        (Method::Individual, "paper", 2, 77_350_645_600.0),
        (Method::Joint, "paper", 2, 93_951_088_000.0),
        (Method::Dlc, "paper", 2, 177_629_660_800.0),
    ];

    #[test]
    fn the_count_from_shapes_is_pytorchs_exactly() {
        for (method, preset, batch, torch) in TORCH {
            let mut c = DlcConfig::preset(preset, method, 0).unwrap();
            c.batch = batch;
            let f = StepFlops::of(&c);
            let parts = f.encoder + f.filter + f.heads + f.imagination + f.returns;
            assert_eq!(parts, f.total);
            // Within the 2 % the count must hold to; it is exact here (the same products).
            assert_eq!(f.total, torch, "{method} {preset}: counted vs PyTorch's");
        }
    }

    #[test]
    fn the_count_scales_with_the_batch() {
        let mut c = DlcConfig::quick(Method::Dlc, 0);
        let one = StepFlops::of(&c).total;
        c.batch *= 3;
        assert_eq!(StepFlops::of(&c).total, 3.0 * one);
    }
}
