//! The GIF replay of `harness race --gif`: each frame the top-down view beside every car's own
//! view, with a legend of the cars and the step.

use anyhow::{Context, Result, bail};
use arena::race::{FrameSink, topdown_of_track};
use env::MultiCarRacing;
use std::path::Path;

/// Collects GIF frames: the top-down track view on the left, each car's 96×96 view
/// stacked on the right, and under them a legend (each car's colour and agent) and the step.
/// Every `every`-th env step becomes a frame.
pub struct GifRecorder {
    frames: Vec<(usize, usize, Vec<u8>)>,
    every: usize,
    count: usize,
    /// The agent driving each car, for the legend.
    labels: Vec<String>,
    pub topdown: usize,
}

impl GifRecorder {
    pub fn new(every: usize, labels: Vec<String>) -> Self {
        Self {
            frames: Vec::new(),
            every: every.max(1),
            count: 0,
            labels,
            topdown: 360,
        }
    }

    /// Encodes the frames as an animated GIF (looping, 50 fps / `every`) and writes it atomically.
    pub fn write(&self, path: &Path) -> Result<()> {
        let Some((w, h, _)) = self.frames.first() else {
            bail!("no frames recorded")
        };
        let mut bytes = Vec::new();
        {
            let mut enc =
                gif::Encoder::new(&mut bytes, *w as u16, *h as u16, &[]).context("encoding GIF")?;
            enc.set_repeat(gif::Repeat::Infinite)
                .context("encoding GIF")?;
            let delay = ((self.every as f64 * 2.0).round() as u16).max(2); // centiseconds at 50 fps
            let mut prev: Option<&Vec<u8>> = None;
            for (fw, fh, rgb) in &self.frames {
                // Pixels unchanged since the last frame are transparent over it: most of a frame
                // (the track) stays, which keeps a 1000-step race's GIF small.
                let mut rgba: Vec<u8> = Vec::with_capacity(rgb.len() / 3 * 4);
                for (i, px) in rgb.chunks_exact(3).enumerate() {
                    let same = prev.is_some_and(|p| p[i * 3..i * 3 + 3] == *px);
                    rgba.extend_from_slice(px);
                    rgba.push(if same { 0 } else { 255 });
                }
                let mut f = gif::Frame::from_rgba_speed(*fw as u16, *fh as u16, &mut rgba, 10);
                f.delay = delay;
                f.dispose = gif::DisposalMethod::Keep;
                enc.write_frame(&f).context("encoding GIF")?;
                prev = Some(rgb);
            }
        }
        foundation::files::write_atomic(path, &bytes)
    }
}

impl FrameSink for GifRecorder {
    fn frame(&mut self, env: &MultiCarRacing) -> Result<()> {
        let k = self.count;
        self.count += 1;
        if !k.is_multiple_of(self.every) && !env.is_over() {
            return Ok(());
        }
        let td = topdown_of_track(env, self.topdown);
        let n = env.num_agents();
        let scale = 1;
        let view = env::OBS_W * scale;
        let pad = 4;
        let rows_per_col = (td.height / (view + pad)).max(1);
        let cols = n.div_ceil(rows_per_col);
        let w = td.width + pad + cols * (view + pad);
        let h = td.height.max(rows_per_col.min(n) * (view + pad));
        let mut rgb = vec![30u8; w * h * 3];
        for y in 0..td.height {
            let src = &td.data[y * td.width * 3..(y + 1) * td.width * 3];
            rgb[y * w * 3..y * w * 3 + td.width * 3].copy_from_slice(src);
        }
        for i in 0..n {
            let o = env.observation(i);
            if o.len() != env::OBS_LEN {
                continue;
            }
            let (c, r) = (i / rows_per_col, i % rows_per_col);
            let x0 = td.width + pad + c * (view + pad);
            let y0 = r * (view + pad);
            for y in 0..view {
                for x in 0..view {
                    let s = ((y / scale) * env::OBS_W + x / scale) * 3;
                    let d = ((y0 + y) * w + x0 + x) * 3;
                    rgb[d..d + 3].copy_from_slice(&o[s..s + 3]);
                }
            }
        }
        let frame = crate::figures::Rgb {
            width: w,
            height: h,
            data: rgb,
        };
        let st = env.state();
        let mut labels: Vec<crate::figures::Label> = st
            .cars
            .iter()
            .enumerate()
            .map(|(i, c)| crate::figures::Label {
                x: 8 + (i as i32 % 2) * (w as i32 / 2 - 50),
                y: h as i32 + 6 + (i as i32 / 2) * 20,
                text: format!(
                    "car {i}: {}",
                    crate::figures::short_label(self.labels.get(i).map_or("", |s| s), 40)
                ),
                size: 15,
                ink: [235, 235, 235],
                swatch: Some(c.color.map(|v| (v.clamp(0.0, 1.0) * 255.0).round() as u8)),
            })
            .collect();
        labels.push(crate::figures::Label {
            x: w as i32 - 100,
            y: h as i32 + 6,
            text: format!("step {}", st.step),
            size: 15,
            ink: [255, 255, 255],
            swatch: None,
        });
        let legend_h = 12 + n.div_ceil(2) * 20;
        let out = crate::figures::annotate(&frame, (0, 0), (0, legend_h), [30, 30, 30], &labels)?;
        self.frames.push((out.width, out.height, out.data));
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use arena::race::{
        DirectionChoice, RaceSetup, StartChoice, agent_seed, default_registry, run_race,
    };
    use baselines::AgentSpec;

    #[test]
    fn race_is_reproducible_and_gif_has_every_frame() {
        let reg = default_registry();
        let agents: Vec<(String, AgentSpec)> = baselines::parse_agent_list("racer,random:seed=4")
            .unwrap()
            .into_iter()
            .map(|s| (s.to_string(), s))
            .collect();
        let setup = RaceSetup {
            track_seed: 3,
            direction: DirectionChoice::Random,
            start_order: StartChoice::Identity,
            agent_seeds: vec![agent_seed(0, 0, 0, 0), agent_seed(0, 0, 0, 1)],
            max_steps: 20,
        };
        let a = run_race(&reg, &agents, &setup, None).unwrap();
        let mut rec = GifRecorder::new(4, vec!["racer".into(), "random".into()]);
        let b = run_race(&reg, &agents, &setup, Some(&mut rec)).unwrap();
        // Rendering observations for the GIF does not change the race.
        assert_eq!(a, b);
        assert_eq!(a.steps, 20);
        assert_eq!(a.cars[0].agent, "racer");
        // Frames at steps 0, 4, …, 20 (the reset frame included, the last step always).
        assert_eq!(rec.frames.len(), 6);
        let (w, h, rgb) = &rec.frames[0];
        assert_eq!(rgb.len(), w * h * 3);
        assert!(*w >= rec.topdown + env::OBS_W);
        let path = std::env::temp_dir().join(format!("mcr-race-{}.gif", std::process::id()));
        rec.write(&path).unwrap();
        assert_eq!(&std::fs::read(&path).unwrap()[..6], b"GIF89a");
        std::fs::remove_file(path).unwrap();
    }
}
