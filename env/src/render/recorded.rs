//! Scenes recorded from the original env (the golden `index.json` format): redraw any recorded frame
//! from its state alone, with the env's own renderer. Used by `harness render` and the golden test.

use super::scene::{Camera, CarDrawing, Hud, View};
use crate::seeding::GymRng;
use crate::track::Track;
use serde_json::Value;

/// Everything needed to draw each car's view of one recorded frame.
pub struct RecordedFrame {
    pub track: Track,
    pub touched: Vec<bool>,
    pub cars: Vec<CarDrawing>,
    pub views: Vec<View>,
}

fn err(what: &str) -> String {
    format!("scene JSON: missing or malformed {what}")
}

fn pt(v: &Value, what: &str) -> Result<[f64; 2], String> {
    let a = v.as_array().ok_or_else(|| err(what))?;
    match (
        a.first().and_then(Value::as_f64),
        a.get(1).and_then(Value::as_f64),
    ) {
        (Some(x), Some(y)) if a.len() == 2 => Ok([x, y]),
        _ => Err(err(what)),
    }
}

fn pts(v: &Value, what: &str) -> Result<Vec<[f64; 2]>, String> {
    v.as_array()
        .ok_or_else(|| err(what))?
        .iter()
        .map(|p| pt(p, what))
        .collect()
}

fn quad(v: &Value, what: &str) -> Result<[[f64; 2]; 4], String> {
    let p = pts(v, what)?;
    p.try_into()
        .map_err(|_| err(&format!("{what} (needs 4 vertices)")))
}

fn num(v: &Value, what: &str) -> Result<f64, String> {
    v.as_f64().ok_or_else(|| err(what))
}

/// Parses `{"seed": S, "constructor_args": {…}, "frame": {…}}` (a frame of an index.json case).
pub fn from_json(scene: &Value) -> Result<RecordedFrame, String> {
    let seed = scene["seed"]
        .as_u64()
        .ok_or_else(|| err("seed (a non-negative integer)"))?;
    let frame = &scene["frame"];
    if !frame.is_object() {
        return Err(err("frame (an element of a case's frame_data)"));
    }
    // Tracks depend only on the seed: one seed() then one reset (docs/env.md#seeding-and-rng).
    let track = Track::generate(&mut GymRng::new(seed));
    let mut touched = vec![false; track.n_tiles()];
    for t in frame["touched_tiles"]
        .as_array()
        .ok_or_else(|| err("frame.touched_tiles"))?
    {
        let i = t.as_u64().ok_or_else(|| err("frame.touched_tiles"))? as usize;
        if i >= touched.len() {
            return Err(format!(
                "scene JSON: touched tile {i} but seed {seed}'s track has {} tiles",
                touched.len()
            ));
        }
        touched[i] = true;
    }
    let cars_json = frame["cars"].as_array().ok_or_else(|| err("frame.cars"))?;
    let mut cars = Vec::new();
    let mut views = Vec::new();
    for c in cars_json {
        let hull_v = c["hull_polygons"]
            .as_array()
            .ok_or_else(|| err("cars[].hull_polygons"))?;
        if hull_v.len() != 4 {
            return Err(err("cars[].hull_polygons (needs 4 polygons)"));
        }
        let hull: [Vec<[f64; 2]>; 4] = [
            pts(&hull_v[0], "hull polygon")?,
            pts(&hull_v[1], "hull polygon")?,
            pts(&hull_v[2], "hull polygon")?,
            pts(&hull_v[3], "hull polygon")?,
        ];
        let wheels_v = c["wheels"].as_array().ok_or_else(|| err("cars[].wheels"))?;
        if wheels_v.len() != 4 {
            return Err(err("cars[].wheels (needs 4)"));
        }
        let mut wheels = [[[0.0; 2]; 4]; 4];
        let mut stripes = [None; 4];
        for (w, wv) in wheels_v.iter().enumerate() {
            wheels[w] = quad(&wv["box"], "wheels[].box")?;
            if !wv["tread_stripe"].is_null() {
                stripes[w] = Some(quad(&wv["tread_stripe"], "wheels[].tread_stripe")?);
            }
        }
        cars.push(CarDrawing {
            hull,
            wheels,
            stripes,
        });
        let r = &c["render"];
        let cam = &r["camera"];
        let hv = &c["hud_values"];
        let abs = hv["abs_bars"]
            .as_array()
            .ok_or_else(|| err("hud_values.abs_bars"))?;
        if abs.len() != 4 {
            return Err(err("hud_values.abs_bars (needs 4)"));
        }
        views.push(View {
            camera: Camera {
                zoom: num(&cam["zoom"], "render.camera.zoom")?,
                angle: num(&cam["rotation_rad"], "render.camera.rotation_rad")?,
                translation: pt(&cam["translation"], "render.camera.translation")?,
            },
            hud: Hud {
                speed: num(&hv["speed_bar"], "hud_values.speed_bar")?,
                abs: [
                    num(&abs[0], "abs")?,
                    num(&abs[1], "abs")?,
                    num(&abs[2], "abs")?,
                    num(&abs[3], "abs")?,
                ],
                steer: num(&hv["steer_bar"], "hud_values.steer_bar")?,
                gyro: num(&hv["gyro_bar"], "hud_values.gyro_bar")?,
            },
            score_text: r["score_text"]
                .as_str()
                .ok_or_else(|| err("render.score_text"))?
                .to_string(),
            backwards: r["backwards_flag_drawn"].as_bool().unwrap_or(false)
                && scene["constructor_args"]["backwards_flag"]
                    .as_bool()
                    .unwrap_or(true),
            hull_colors: r["hull_colors_drawn"]
                .as_array()
                .ok_or_else(|| err("render.hull_colors_drawn"))?
                .iter()
                .map(|col| {
                    let a = col.as_array().ok_or_else(|| err("hull colour"))?;
                    Ok([
                        num(&a[0], "colour")?,
                        num(&a[1], "colour")?,
                        num(&a[2], "colour")?,
                    ])
                })
                .collect::<Result<_, String>>()?,
        });
    }
    Ok(RecordedFrame {
        track,
        touched,
        cars,
        views,
    })
}

impl RecordedFrame {
    /// Car `car`'s 96×96 observation of this frame.
    pub fn draw(&self, car: usize) -> Result<super::Canvas, String> {
        let view = self.views.get(car).ok_or_else(|| {
            format!(
                "car {car} is not in this frame (it has {} cars)",
                self.views.len()
            )
        })?;
        let scene = super::Scene {
            track: &self.track,
            touched: &self.touched,
            cars: &self.cars,
        };
        let mut canvas = super::Canvas::new(super::scene::STATE_W, super::scene::STATE_H);
        super::scene::draw_observation(&mut canvas, &scene, view);
        Ok(canvas)
    }
}
