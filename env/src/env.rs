//! `MultiCarRacing`: reset and step with the original's event timing (docs/env.md#reset-and-step),
//! PettingZoo-parallel results per agent, and the privileged state scripted agents read.
//!
//! Per env step: controls → wheel forces from the previous step's tile sets → tile overlaps at the
//! pre-integration pose (rewards, tile colours) → rapier integration → observations → step rewards.

use crate::car::{self, CAR_COM, Kinematics, WHEEL_POS, Wheel};
use crate::config::{Direction, EnvConfig, StartOrder};
use crate::contact::TileGrid;
use crate::error::EnvError;
use crate::physics::Physics;
use crate::render::scene::{
    Camera, CarDrawing, Hud, STATE_H, STATE_W, Scene, View, WheelPose, draw_observation,
};
use crate::render::{Canvas, font};
use crate::seeding::GymRng;
use crate::track::{PLAYFIELD, Track, TrackPoint};
use rand_chacha::ChaCha8Rng;
use rand_core::{RngCore, SeedableRng};
use serde::Serialize;
use std::f64::consts::PI;

pub const OBS_W: usize = STATE_W;
pub const OBS_H: usize = STATE_H;
pub const OBS_C: usize = 3;
pub const OBS_LEN: usize = OBS_W * OBS_H * OBS_C;
/// Steps per second (docs/env.md#constants).
pub const FPS: f64 = 50.0;
/// Car colours by car id mod 8 (docs/env.md#constants).
pub const CAR_COLORS: [[f64; 3]; 8] = [
    [0.8, 0.0, 0.0],
    [0.0, 0.0, 0.8],
    [0.0, 0.8, 0.0],
    [0.0, 0.8, 0.8],
    [0.8, 0.8, 0.8],
    [0.0, 0.0, 0.0],
    [0.8, 0.0, 0.8],
    [0.8, 0.8, 0.0],
];
const EGO_COLOR: [f64; 3] = [0.8, 0.0, 0.0];
const OTHER_COLOR: [f64; 3] = [0.0, 0.0, 0.8];

/// One car's controls. Steer in [−1, 1] (+1 turns right), gas and brake in [0, 1]; `step` refuses
/// anything outside that box (docs/env.md#deviations). Inside it the original's mapping holds
/// (docs/env.md#control-mapping): |steer| ≳ 0.42 is full lock, brake ≥ 0.9 locks the wheels.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, serde::Deserialize)]
pub struct Action {
    pub steer: f64,
    pub gas: f64,
    pub brake: f64,
}

impl Action {
    pub const fn new(steer: f64, gas: f64, brake: f64) -> Self {
        Action { steer, gas, brake }
    }

    /// Splits a flat 3N vector (the original accepts one, docs/env.md#step) into actions.
    pub fn from_flat(v: &[f64]) -> Result<Vec<Action>, EnvError> {
        if !v.len().is_multiple_of(3) {
            return Err(EnvError::InvalidConfig(format!(
                "a flat action vector needs 3 values per car (steer, gas, brake), got {}",
                v.len()
            )));
        }
        Ok(v.chunks_exact(3)
            .map(|c| Action::new(c[0], c[1], c[2]))
            .collect())
    }
}

/// Per-agent action space: Box((3,), low [−1, 0, 0], high [1, 1, 1]) (declared per agent here,
/// docs/env.md#spaces-and-options).
pub const ACTION_LOW: [f64; 3] = [-1.0, 0.0, 0.0];
pub const ACTION_HIGH: [f64; 3] = [1.0, 1.0, 1.0];
/// Per-agent observation space: Box(96×96×3, u8).
pub const OBS_SHAPE: [usize; 3] = [OBS_H, OBS_W, OBS_C];

/// Extra per-step information.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StepInfo {
    /// Steps taken since reset (1 after the first `step`).
    pub step: u32,
    pub tiles_visited: Vec<usize>,
    pub left_playfield: Vec<bool>,
    /// The env's running score per car (what the HUD shows, without any −100).
    pub total_rewards: Vec<f64>,
    /// The sum of the step rewards returned so far (the protocol's race score, −100 included).
    pub returns: Vec<f64>,
}

/// What `step` returns, one entry per agent.
#[derive(Debug, Clone, PartialEq)]
pub struct StepResult {
    pub observations: Vec<Vec<u8>>,
    pub rewards: Vec<f64>,
    pub terminated: Vec<bool>,
    pub truncated: Vec<bool>,
    pub info: StepInfo,
}

/// Privileged state of one car (scripted agents, the `joint` baseline, traces).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CarState {
    /// Hull body origin.
    pub position: [f64; 2],
    /// Unwrapped hull angle; the car faces (−sin a, cos a).
    pub angle: f64,
    /// Velocity of the centre of mass.
    pub velocity: [f64; 2],
    pub angular_velocity: f64,
    pub speed: f64,
    pub wheel_omega: [f64; 4],
    pub joint_angles: [f64; 4],
    pub wheel_on_road: [bool; 4],
    pub tiles_visited: usize,
    pub total_reward: f64,
    pub returns: f64,
    pub driving_backward: bool,
    pub left_playfield: bool,
    pub color: [f64; 3],
    /// Grid slot this car started in.
    pub start_slot: usize,
}

/// Privileged state of the whole race.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RaceState {
    pub cars: Vec<CarState>,
    pub step: u32,
    pub n_tiles: usize,
    pub direction: Direction,
    pub t: f64,
}

/// What the car stands on in the calibration setting (`--flat`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Flat {
    Road,
    Grass,
}

#[derive(Debug, Clone)]
struct CarSim {
    kin: Kinematics,
    wheels: [Wheel; 4],
    color: [f64; 3],
    slot: usize,
    tiles_visited: usize,
    reward: f64,
    prev_reward: f64,
    returns: f64,
    driving_backward: bool,
    left_playfield: bool,
}

/// The MultiCarRacing-v0 environment.
pub struct MultiCarRacing {
    config: EnvConfig,
    gym_rng: GymRng,
    rng: ChaCha8Rng,
    track: Track,
    grid: TileGrid,
    physics: Physics,
    cars: Vec<CarSim>,
    /// Tile colour reset by any contact (docs/env.md#tile-visits).
    touched: Vec<bool>,
    /// `visited[tile * N + car]`.
    visited: Vec<bool>,
    visitors: Vec<u32>,
    t: f64,
    steps: u32,
    direction: Direction,
    started: bool,
    over: Option<&'static str>,
    flat: Option<Flat>,
    canvases: Vec<Canvas>,
    scratch: Vec<u32>,
}

impl MultiCarRacing {
    /// Builds an env. Nothing random happens until `reset`.
    pub fn new(config: EnvConfig) -> Result<Self, EnvError> {
        config.validate()?;
        let mut gym_rng = GymRng::new(0);
        let track = Track::generate(&mut gym_rng);
        let grid = TileGrid::new(&track);
        let n = config.num_agents;
        Ok(MultiCarRacing {
            direction: config.direction,
            canvases: (0..n).map(|_| Canvas::new(OBS_W, OBS_H)).collect(),
            config,
            gym_rng: GymRng::new(0),
            rng: ChaCha8Rng::seed_from_u64(0),
            track,
            grid,
            physics: Physics::new(1.0 / FPS),
            cars: Vec::new(),
            touched: Vec::new(),
            visited: Vec::new(),
            visitors: Vec::new(),
            t: 0.0,
            steps: 0,
            started: false,
            over: None,
            flat: None,
            scratch: Vec::new(),
        })
    }

    /// The calibration setting of `dynamics.json` (`env_prestep`): no track, one car at the origin,
    /// angle 0, at rest, on an unbounded road or grass surface it knows from step 1.
    pub fn new_flat(surface: Flat) -> Self {
        let mut env = MultiCarRacing::new(EnvConfig {
            num_agents: 1,
            render_observations: false,
            ..Default::default()
        })
        .expect("default config is valid");
        env.flat = Some(surface);
        env.start_race(vec![0], vec![CAR_COLORS[0]], Some(([0.0, 0.0], 0.0)));
        env
    }

    pub fn config(&self) -> &EnvConfig {
        &self.config
    }

    pub fn num_agents(&self) -> usize {
        self.config.num_agents
    }

    pub fn track(&self) -> &Track {
        &self.track
    }

    /// Tiles whose colour a contact has reset (docs/env.md#tile-visits).
    pub fn touched_tiles(&self) -> &[bool] {
        &self.touched
    }

    /// gym semantics: `reset(Some(s))` seeds the track stream (SHA-512 → MT19937) and the env's own
    /// ChaCha8 generator (direction, start order, colours) from `s`; `reset(None)` continues both, so a
    /// second reset gives a new track. An env never seeded behaves as seeded with 0 (the original
    /// would use OS entropy; a benchmark must not).
    pub fn reset(&mut self, seed: Option<u64>) -> Result<Vec<Vec<u8>>, EnvError> {
        if let Some(s) = seed {
            self.gym_rng = GymRng::new(s);
            self.rng = ChaCha8Rng::seed_from_u64(s);
        }
        let n = self.config.num_agents;
        // Random draws in order: direction, permutation, colours, then the track from its own
        // stream (docs/env.md#seeding-and-rng).
        self.direction = if self.config.use_random_direction {
            if self.rng.next_u32() & 1 == 0 {
                Direction::Cw
            } else {
                Direction::Ccw
            }
        } else {
            self.config.direction
        };
        let mut order: Vec<usize> = (0..n).collect();
        if self.config.start_order == StartOrder::Random {
            shuffle(&mut order, &mut self.rng);
        }
        let mut colors: Vec<[f64; 3]> = (0..n).map(|i| CAR_COLORS[i % 8]).collect();
        if self.config.randomize_colors {
            shuffle(&mut colors, &mut self.rng);
        }
        self.track = Track::generate(&mut self.gym_rng);
        self.grid = TileGrid::new(&self.track);
        self.start_race(order, colors, None);
        Ok(self.observations())
    }

    /// Spawns the cars and runs the reset step (the original's `step(None)`, docs/env.md#reset).
    fn start_race(
        &mut self,
        order: Vec<usize>,
        colors: Vec<[f64; 3]>,
        at: Option<([f64; 2], f64)>,
    ) {
        let n = order.len();
        let n_tiles = self.track.n_tiles();
        self.touched = vec![false; n_tiles];
        self.visited = vec![false; n_tiles * n];
        self.visitors = vec![0; n_tiles];
        self.t = 0.0;
        self.steps = 0;
        self.over = None;
        self.started = true;
        self.physics = Physics::new(1.0 / FPS);
        self.cars.clear();
        for (i, &slot) in order.iter().enumerate() {
            let (pos, theta) = at.unwrap_or_else(|| self.grid_pose(slot));
            self.physics.add_car(pos, theta);
            self.cars.push(CarSim {
                kin: Kinematics {
                    position: pos,
                    angle: theta,
                    velocity: [0.0; 2],
                    angvel: 0.0,
                    prev_angle: theta,
                },
                wheels: Default::default(),
                color: colors[i],
                slot,
                tiles_visited: 0,
                reward: 0.0,
                prev_reward: 0.0,
                returns: 0.0,
                driving_backward: false,
                left_playfield: false,
            });
        }
        // The reset step's overlap test sees each wheel at its unrotated spawn offset
        // (docs/env.md#spawn-snap).
        if self.flat.is_none() {
            for c in (0..n).rev() {
                let k = self.cars[c].kin;
                let wheel_boxes: [Vec<[f64; 2]>; 4] = std::array::from_fn(|w| {
                    let center = [
                        k.position[0] + WHEEL_POS[w][0],
                        k.position[1] + WHEEL_POS[w][1],
                    ];
                    wheel_box(center, k.angle)
                });
                self.fire_contacts(c, &wheel_boxes);
            }
        } else {
            self.set_flat_surface();
        }
        // The joint snap of the reset step: the hull turns by Δ(θ) about the car's centre of mass and
        // every joint is left at −Δ (docs/env.md#spawn-snap).
        for (c, car) in self.cars.iter_mut().enumerate() {
            let theta = car.kin.angle;
            let delta = car::spawn_snap(theta);
            let com = car::add(car.kin.position, car::rotate(theta, CAR_COM));
            let rel = car::sub(car.kin.position, com);
            car.kin.position = car::add(com, car::rotate(delta, rel));
            car.kin.angle = theta + delta;
            car.kin.prev_angle = theta;
            for w in car.wheels.iter_mut() {
                w.joint_angle = -delta;
            }
            self.physics.set_pose(c, car.kin.position, car.kin.angle);
        }
        self.t += 1.0 / FPS;
        self.render_all();
    }

    fn set_flat_surface(&mut self) {
        let on_road = self.flat == Some(Flat::Road);
        for car in &mut self.cars {
            for w in car.wheels.iter_mut() {
                w.tiles = if on_road { vec![0] } else { Vec::new() };
            }
        }
    }

    /// Grid slot → (body origin, angle), skewed offset kept (docs/env.md#start-grid).
    fn grid_pose(&self, slot: usize) -> ([f64; 2], f64) {
        let n = self.track.points.len() as isize;
        let line = (slot / 2) as isize;
        let side = 2.0 * (slot % 2) as f64 - 1.0;
        let p = self.track.points[(-5 * line).rem_euclid(n) as usize];
        let mut theta = p.beta;
        if self.direction == Direction::Cw {
            theta -= PI;
        }
        let pos = [
            p.x + 3.0 * side * (theta - PI / 2.0).sin(),
            p.y + 3.0 * side * (theta - PI / 2.0).cos(),
        ];
        (pos, theta)
    }

    /// Begin/End logic of the contact listener for car `c` (docs/env.md#tile-visits): wheel tile
    /// sets, first-visit rewards, tile colours. Hull fixtures only recolour tiles.
    fn fire_contacts(&mut self, c: usize, wheel_boxes: &[Vec<[f64; 2]>; 4]) {
        let n = self.config.num_agents;
        let n_tiles = self.track.n_tiles();
        for (w, bx) in wheel_boxes.iter().enumerate() {
            self.scratch.clear();
            self.grid.overlaps(&self.track, bx, &mut self.scratch);
            let old = std::mem::take(&mut self.cars[c].wheels[w].tiles);
            for &t in old.iter().chain(self.scratch.iter()) {
                self.touched[t as usize] = true;
            }
            for &t in &self.scratch {
                if old.contains(&t) {
                    continue;
                }
                let idx = t as usize * n + c;
                if !self.visited[idx] {
                    self.visited[idx] = true;
                    self.visitors[t as usize] += 1;
                    self.cars[c].tiles_visited += 1;
                    let past = (self.visitors[t as usize] - 1) as f64;
                    let factor = 1.0 - past / n as f64;
                    self.cars[c].reward += factor * 1000.0 / n_tiles as f64;
                }
            }
            // Reuse the old set's allocation (this runs for every wheel of every car each step).
            let mut tiles = old;
            tiles.clear();
            tiles.extend_from_slice(&self.scratch);
            self.cars[c].wheels[w].tiles = tiles;
        }
        let k = self.cars[c].kin;
        for poly in car::HULL_POLYS {
            let world: Vec<[f64; 2]> = poly
                .iter()
                .map(|v| car::add(k.position, car::rotate(k.angle, *v)))
                .collect();
            self.scratch.clear();
            self.grid.overlaps(&self.track, &world, &mut self.scratch);
            for &t in &self.scratch {
                self.touched[t as usize] = true;
            }
        }
    }

    /// Advances the race by one step. Errors leave the env as it was.
    pub fn step(&mut self, actions: &[Action]) -> Result<StepResult, EnvError> {
        let n = self.config.num_agents;
        if !self.started {
            return Err(EnvError::NotReset);
        }
        if let Some(reason) = self.over {
            return Err(EnvError::EpisodeOver(reason));
        }
        check_actions(actions, n)?;
        let dt = 1.0 / FPS;
        // (1) controls, (2) wheel forces with the previous step's tile sets.
        let mut motion = Vec::with_capacity(n);
        for (car, a) in self.cars.iter_mut().zip(actions) {
            car::apply_controls(&mut car.wheels, a.steer, a.gas, a.brake);
            let forces = car::wheel_forces(&car.kin, &mut car.wheels, dt);
            let (v, w) = car::integrate_velocity(&car.kin, &forces, dt);
            motion.push((v, w, forces.map(|f| f.motor_speed)));
        }
        // (3) overlaps at the pre-integration pose, highest car id first
        // (docs/env.md#event-timing).
        if self.flat.is_none() {
            for c in (0..n).rev() {
                let boxes = self.wheel_boxes(c);
                self.fire_contacts(c, &boxes);
            }
        }
        // (4) integrate: rapier resolves car–car contacts and moves the bodies.
        for (c, (v, w, _)) in motion.iter().enumerate() {
            let ja = [
                self.cars[c].wheels[0].joint_angle,
                self.cars[c].wheels[1].joint_angle,
            ];
            self.physics.set_motion(c, *v, *w, ja);
        }
        self.physics.step();
        for (c, (_, _, motor)) in motion.iter().enumerate() {
            let car = &mut self.cars[c];
            let mut prev = car.kin;
            prev.prev_angle = car.kin.angle;
            car.kin = self.physics.kinematics(c, &prev);
            for (w, ms) in car.wheels.iter_mut().zip(motor) {
                w.joint_angle = car::advance_joint(w.joint_angle, *ms, dt);
            }
        }
        self.t += dt;
        // (5) observations: previous step's backwards flags, score before this step's −0.1.
        self.render_all();
        // (6) rewards and termination.
        let mut rewards = vec![0.0; n];
        let mut done = false;
        for (c, car) in self.cars.iter_mut().enumerate() {
            car.reward -= 0.1;
            rewards[c] = car.reward - car.prev_reward;
            car.prev_reward = car.reward;
        }
        if self.flat.is_none() {
            for c in 0..n {
                let backward = self.is_backward(c);
                self.cars[c].driving_backward = backward;
            }
            let n_tiles = self.track.n_tiles();
            if self.cars.iter().any(|c| c.tiles_visited == n_tiles) {
                done = true;
            }
            for (c, car) in self.cars.iter_mut().enumerate() {
                let [x, y] = car.kin.position;
                if x.abs() > PLAYFIELD || y.abs() > PLAYFIELD {
                    done = true;
                    rewards[c] = -100.0;
                    car.left_playfield = true;
                }
            }
        }
        for (car, r) in self.cars.iter_mut().zip(&rewards) {
            car.returns += r;
        }
        self.steps += 1;
        let truncated = !done && self.steps >= self.config.max_episode_steps;
        if done {
            self.over = Some("a car finished every tile or left the playfield");
        } else if truncated {
            self.over = Some("the time limit was reached");
        }
        Ok(StepResult {
            observations: self.observations(),
            rewards,
            terminated: vec![done; n],
            truncated: vec![truncated; n],
            info: StepInfo {
                step: self.steps,
                tiles_visited: self.cars.iter().map(|c| c.tiles_visited).collect(),
                left_playfield: self.cars.iter().map(|c| c.left_playfield).collect(),
                total_rewards: self.cars.iter().map(|c| c.reward).collect(),
                returns: self.cars.iter().map(|c| c.returns).collect(),
            },
        })
    }

    /// True once the episode ended (terminated or truncated).
    pub fn is_over(&self) -> bool {
        self.over.is_some()
    }

    fn wheel_boxes(&self, c: usize) -> [Vec<[f64; 2]>; 4] {
        let car = &self.cars[c];
        std::array::from_fn(|w| {
            let center = car::add(car.kin.position, car::rotate(car.kin.angle, WHEEL_POS[w]));
            wheel_box(center, car.kin.angle + car.wheels[w].joint_angle)
        })
    }

    /// Heading against the nearest centreline point's direction by more than π/2
    /// (docs/env.md#step item 6).
    fn is_backward(&self, c: usize) -> bool {
        let k = &self.cars[c].kin;
        let [vx, vy] = k.velocity;
        let two_pi = 2.0 * PI;
        let heading = if (vx * vx + vy * vy).sqrt() > 0.5 {
            -vx.atan2(vy)
        } else {
            k.angle
        }
        .rem_euclid(two_pi);
        let i = self.track.nearest_point(k.position);
        let mut desired = self.track.points[i].beta;
        if self.direction == Direction::Cw {
            desired += PI;
        }
        let desired = desired.rem_euclid(two_pi);
        let d = (desired - heading).abs();
        let diff = d.min(two_pi - d);
        diff > PI / 2.0
    }

    fn car_drawings(&self) -> Vec<CarDrawing> {
        self.cars
            .iter()
            .map(|car| {
                let k = &car.kin;
                let poses: [WheelPose; 4] = std::array::from_fn(|w| WheelPose {
                    position: car::add(k.position, car::rotate(k.angle, WHEEL_POS[w])),
                    angle: k.angle + car.wheels[w].joint_angle,
                    phase: car.wheels[w].phase,
                });
                CarDrawing::from_poses(k.position, k.angle, &poses)
            })
            .collect()
    }

    /// The view of car `i` at the current state (camera, HUD, score, flag, colours).
    pub fn view(&self, i: usize) -> View {
        let car = &self.cars[i];
        let k = &car.kin;
        let v = k.velocity;
        View {
            camera: Camera::follow(self.t, k.position, k.angle, v, self.config.h_ratio),
            hud: Hud {
                speed: 0.02 * (v[0] * v[0] + v[1] * v[1]).sqrt(),
                abs: std::array::from_fn(|w| 0.01 * car.wheels[w].omega),
                steer: -10.0 * car.wheels[0].joint_angle,
                gyro: -0.8 * k.angvel,
            },
            score_text: font::score_text(car.reward),
            backwards: self.config.backwards_flag && car.driving_backward,
            hull_colors: (0..self.cars.len())
                .map(|j| {
                    if self.config.use_ego_color {
                        if j == i { EGO_COLOR } else { OTHER_COLOR }
                    } else {
                        self.cars[j].color
                    }
                })
                .collect(),
        }
    }

    fn render_all(&mut self) {
        if !self.config.render_observations {
            return;
        }
        let drawings = self.car_drawings();
        let views: Vec<View> = (0..self.cars.len()).map(|i| self.view(i)).collect();
        let scene = Scene {
            track: &self.track,
            touched: &self.touched,
            cars: &drawings,
        };
        for (canvas, view) in self.canvases.iter_mut().zip(&views) {
            draw_observation(canvas, &scene, view);
        }
    }

    fn observations(&self) -> Vec<Vec<u8>> {
        if !self.config.render_observations {
            return vec![Vec::new(); self.cars.len()];
        }
        self.canvases.iter().map(|c| c.data.clone()).collect()
    }

    /// The current observation of car `i` (empty when rendering is off).
    pub fn observation(&self, i: usize) -> &[u8] {
        if self.config.render_observations {
            &self.canvases[i].data
        } else {
            &[]
        }
    }

    /// A top-down picture of the race at `size × size` pixels.
    pub fn render_topdown(&self, size: usize) -> Canvas {
        let drawings = self.car_drawings();
        let scene = Scene {
            track: &self.track,
            touched: &self.touched,
            cars: &drawings,
        };
        let colors: Vec<[f64; 3]> = self.cars.iter().map(|c| c.color).collect();
        crate::render::topdown::topdown(&scene, &colors, size)
    }

    /// Privileged state of every car.
    pub fn state(&self) -> RaceState {
        RaceState {
            cars: self
                .cars
                .iter()
                .map(|c| {
                    let v = c.kin.velocity;
                    CarState {
                        position: c.kin.position,
                        angle: c.kin.angle,
                        velocity: v,
                        angular_velocity: c.kin.angvel,
                        speed: (v[0] * v[0] + v[1] * v[1]).sqrt(),
                        wheel_omega: std::array::from_fn(|w| c.wheels[w].omega),
                        joint_angles: std::array::from_fn(|w| c.wheels[w].joint_angle),
                        wheel_on_road: std::array::from_fn(|w| !c.wheels[w].tiles.is_empty()),
                        tiles_visited: c.tiles_visited,
                        total_reward: c.reward,
                        returns: c.returns,
                        driving_backward: c.driving_backward,
                        left_playfield: c.left_playfield,
                        color: c.color,
                        start_slot: c.slot,
                    }
                })
                .collect(),
            step: self.steps,
            n_tiles: self.track.n_tiles(),
            direction: self.direction,
            t: self.t,
        }
    }

    /// Centreline points (alpha, beta, x, y).
    pub fn centreline(&self) -> &[TrackPoint] {
        &self.track.points
    }
}

fn wheel_box(center: [f64; 2], angle: f64) -> Vec<[f64; 2]> {
    let [hx, hy] = car::WHEEL_HALF;
    [[hx, -hy], [hx, hy], [-hx, hy], [-hx, -hy]]
        .iter()
        .map(|v| car::add(center, car::rotate(angle, *v)))
        .collect()
}

/// Fisher–Yates with the env's generator (unbiased bounded draws by rejection).
fn shuffle<T>(v: &mut [T], rng: &mut ChaCha8Rng) {
    for i in (1..v.len()).rev() {
        let bound = (i + 1) as u64;
        let zone = u64::MAX - (u64::MAX % bound);
        let j = loop {
            let x = rng.next_u64();
            if x < zone {
                break (x % bound) as usize;
            }
        };
        v.swap(i, j);
    }
}

/// Refuses an action list the env cannot step: the wrong count, a non-finite value or one outside
/// the action box (docs/env.md#deviations).
fn check_actions(actions: &[Action], n: usize) -> Result<(), EnvError> {
    if actions.len() != n {
        return Err(EnvError::WrongActionCount {
            expected: n,
            got: actions.len(),
        });
    }
    // The action box is a contract here (docs/env.md#deviations): the original clips gas and
    // hands steer and brake to the physics as given.
    for (car, a) in actions.iter().enumerate() {
        for (i, (field, value)) in [("steer", a.steer), ("gas", a.gas), ("brake", a.brake)]
            .into_iter()
            .enumerate()
        {
            if !value.is_finite() {
                return Err(EnvError::NonFiniteAction { car, field, value });
            }
            let (low, high) = (ACTION_LOW[i], ACTION_HIGH[i]);
            if !(low..=high).contains(&value) {
                return Err(EnvError::ActionOutOfRange {
                    car,
                    field,
                    value,
                    low,
                    high,
                });
            }
        }
    }
    Ok(())
}
