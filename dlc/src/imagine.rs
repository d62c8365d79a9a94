//! The paper's open-loop prediction figure (`harness imagine`): a race on a given track with both
//! cars driven by the checkpoint's policy; the world model filters the first `context` frames from car
//! 1's point of view and then imagines `horizon` steps open loop (prior only) with the recorded
//! actions of both cars.
//!
//! Rows of the returned image, left to right in time: (1) car 1's true frames, (2) car 1's
//! reconstruction (posterior during the context, open-loop prediction after), (3) car 2's true frames,
//! (4) car 2's view as predicted inside car 1's model (`joint`/`dlc`: the opponent half of the joint
//! state; `individual` has no opponent in its model, so row 4 is its own prediction for car 2 from car
//! 2's frames). A red bar marks where open-loop prediction starts.

use crate::agent::{Policy, Racer};
use crate::config::Method;
use crate::nets::{tensor2, to_vec};
use crate::replay::push_chw;
use crate::rng::Rng;
use crate::rssm::{ACT, State};
use crate::train_loop::{Driver, RaceEnv, run_race};
use anyhow::{Result, bail};
use burn::tensor::Tensor;

/// The figure as an RGB image (row-major HWC) and what its rows and columns are, for labels.
pub struct Image {
    pub width: usize,
    pub height: usize,
    pub rgb: Vec<u8>,
    /// Each row's top pixel and what it shows.
    pub rows: Vec<(usize, String)>,
    /// Side of one frame tile, and the first open-loop column's left pixel.
    pub tile: usize,
    pub open_loop_x: usize,
}

fn to_u8(chw: &[f32], s: usize) -> Vec<u8> {
    let mut out = vec![0u8; s * s * 3];
    for c in 0..3 {
        for p in 0..s * s {
            out[p * 3 + c] = ((chw[c * s * s + p] + 0.5) * 255.0)
                .round()
                .clamp(0.0, 255.0) as u8;
        }
    }
    out
}

/// Runs the figure's race and model; `envr` must be a two-car env.
pub fn imagine(
    policy: &Policy,
    envr: &mut dyn RaceEnv,
    track_seed: u64,
    context: usize,
    horizon: usize,
) -> Result<Image> {
    if context == 0 || horizon == 0 {
        bail!("--context and --horizon must be at least 1");
    }
    let c = &policy.cfg;
    let d = &policy.device;
    let s = c.image_size;
    let steps = context + horizon;
    let mut racer = Racer::new(policy.clone(), 2, false);
    let mut cfg = c.clone();
    cfg.race_steps = (steps * c.action_repeat) as u32;
    let (ep, _, _) = run_race(
        &cfg,
        envr,
        Driver::Learner(&mut racer),
        track_seed,
        &mut Rng::new(track_seed),
    )?;
    if ep.len() < steps {
        bail!(
            "the race ended after {} steps, before context + horizon = {steps}",
            ep.len()
        );
    }
    let w = &policy.world;
    let rssm = &w.rssm;
    let n = rssm.agents;
    let img = |car: usize, t: usize| {
        let mut v = vec![];
        push_chw(&ep.obs[car][t], s, &mut v);
        crate::nets::tensor4(v, [1, 3, s, s], d)
    };
    // Cell rows: joint → 1 row (car 1 ego); individual → 2 rows (car 1, car 2 each alone).
    let mut st: State = rssm.initial(if n == 2 { 1 } else { 2 }, d);
    let mut recon: [Vec<Vec<u8>>; 2] = [vec![], vec![]];
    for t in 0..steps {
        let a = ep.actions[t];
        let act = if n == 2 {
            tensor2(
                vec![a[0][0], a[0][1], a[0][2], a[1][0], a[1][1], a[1][2]],
                [1, 2 * ACT],
                d,
            )
        } else {
            tensor2(a.iter().flatten().copied().collect(), [2, ACT], d)
        };
        let (h, pm, ps) = rssm.prior_params(st.stoch.clone(), act, st.deter.clone());
        st = if t < context {
            let z1 = w.encoder.forward(img(0, t));
            let emb = match c.method {
                Method::Individual => Tensor::cat(vec![z1, w.encoder.forward(img(1, t))], 0),
                Method::Joint => Tensor::cat(vec![z1, w.encoder.forward(img(1, t))], 1),
                Method::Dlc => {
                    Tensor::cat(vec![z1, w.observer.as_ref().unwrap().forward(img(0, t))], 1)
                }
            };
            let (qm, qs) = rssm.post_params(h.clone(), emb);
            State {
                deter: h,
                stoch: qm.clone(),
                mean: qm,
                std: qs,
            }
        } else {
            State {
                deter: h,
                stoch: pm.clone(),
                mean: pm,
                std: ps,
            }
        };
        let dec = to_vec(w.decoder.forward(rssm.agent_feats(&st)));
        let x = 3 * s * s;
        recon[0].push(to_u8(&dec[..x], s));
        recon[1].push(to_u8(&dec[x..2 * x], s));
    }
    Ok(compose(
        [&ep.obs[0], &ep.obs[1]],
        &recon,
        s,
        context,
        c.method,
    ))
}

/// The figure: 4 rows (car 1's true frames and its model's, then car 2's) × the steps, each tile
/// scaled to about 64 px, with a red bar over the open-loop columns after `context`.
fn compose(
    truth: [&[Vec<u8>]; 2],
    recon: &[Vec<Vec<u8>>; 2],
    s: usize,
    context: usize,
    method: Method,
) -> Image {
    let steps = recon[0].len();
    // Compose: 4 rows × steps columns, each tile s×s scaled to 64 px-ish, 2 px gaps.
    let scale = (64 / s).max(1);
    let tile = s * scale;
    let gap = 2;
    let width = steps * (tile + gap) + gap;
    let height = 4 * (tile + gap) + gap + 4;
    let mut rgb = vec![255u8; width * height * 3];
    let rows: [&dyn Fn(usize) -> Vec<u8>; 4] = [
        &|t| truth[0][t].clone(),
        &|t| recon[0][t].clone(),
        &|t| truth[1][t].clone(),
        &|t| recon[1][t].clone(),
    ];
    for (r, f) in rows.iter().enumerate() {
        for t in 0..steps {
            let im = f(t);
            let (x0, y0) = (gap + t * (tile + gap), 4 + gap + r * (tile + gap));
            for y in 0..tile {
                for x in 0..tile {
                    let src = ((y / scale) * s + x / scale) * 3;
                    let dst = ((y0 + y) * width + x0 + x) * 3;
                    rgb[dst..dst + 3].copy_from_slice(&im[src..src + 3]);
                }
            }
        }
    }
    // Red bar over the open-loop columns.
    let x_open = gap + context * (tile + gap);
    for y in 0..3 {
        for x in x_open..width {
            rgb[(y * width + x) * 3..(y * width + x) * 3 + 3].copy_from_slice(&[220, 30, 30]);
        }
    }
    let opponent = match method {
        Method::Individual => "car 2 as its own model predicts it",
        Method::Joint | Method::Dlc => "car 2 as car 1's model predicts it",
    };
    let rows = [
        "car 1: true frames",
        "car 1: reconstruction, then prediction",
        "car 2: true frames",
        opponent,
    ]
    .iter()
    .enumerate()
    .map(|(r, l)| (4 + gap + r * (tile + gap), l.to_string()))
    .collect();
    Image {
        width,
        height,
        rgb,
        rows,
        tile,
        open_loop_x: x_open,
    }
}
