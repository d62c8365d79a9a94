//! `racer`: a scripted agent that actually races, built on the privileged state.
//!
//! At reset it plans a speed profile for the whole lap from the centreline:
//! 1. curvature κᵢ at each point, from the turn between the chords to points i ± `w` over their
//!    length (smoothing over ±w points hides the track's 3.5 m polyline steps);
//! 2. a corner speed vᵢ = min(vmax, √(lat / κᵢ)) for a lateral grip budget `lat`;
//! 3. a braking pass against the driving direction, vᵢ = min(vᵢ, √(vᵢ₊₁² + 2·brake_decel·dsᵢ)),
//!    run twice round the loop so the seam does not matter — the car brakes *before* corners.
//!
//! Each step it steers pure-pursuit style at a point a speed-dependent distance ahead, offset
//! towards the inside of the coming corner by up to `line` metres (cutting the apex a little, but
//! staying well within the 6.67 m half-width so every tile is still touched), and damps yaw rate.
//! Gas is eased off while steering hard (the gym car is rear-wheel driven and spins), and braking
//! stays below 0.9, where the gym car locks its wheels.

use crate::geometry::{heading_to, loop_index, wrap_diff};
use crate::{Agent, AgentKind, Observation, RaceInfo};
use env::{Action, Direction, Track};
use std::sync::Arc;

/// Tunable constants (the `racer:` agent-spec parameters of the same names).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RacerParams {
    /// Top speed on straights (m/s).
    pub vmax: f64,
    /// Lateral acceleration budget in corners (m/s²).
    pub lat: f64,
    /// Deceleration assumed when planning braking (m/s²).
    pub decel: f64,
    /// Steering gain on the heading error (per radian).
    pub gain: f64,
    /// Look-ahead distance: `look + look_per_speed · speed` metres.
    pub look: f64,
    pub look_per_speed: f64,
    /// How far (m) the aim point moves to the inside of a corner at full curvature.
    pub line: f64,
    /// Yaw-rate damping (steer per rad/s).
    pub damp: f64,
}

impl Default for RacerParams {
    fn default() -> Self {
        Self {
            vmax: 100.0,
            lat: 120.0,
            decel: 40.0,
            gain: 2.0,
            look: 6.0,
            look_per_speed: 0.25,
            line: 2.5,
            damp: 0.1,
        }
    }
}

pub struct Racer {
    pub params: RacerParams,
    car: usize,
    /// +1 when driving in index order (CCW), −1 for CW.
    dir: i64,
    /// Planned speed at each centreline point.
    profile: Vec<f64>,
    /// Signed curvature at each point, positive = the road turns left in the driving direction.
    curvature: Vec<f64>,
    /// Last nearest point: the search starts there (the car moves < 1 point per step).
    last_k: Option<usize>,
    /// Current lateral offset of the aim point (m, + = left), moved smoothly towards its target.
    offset: f64,
}

impl Racer {
    pub fn new(params: RacerParams) -> Self {
        Self {
            params,
            car: 0,
            dir: 1,
            profile: Vec::new(),
            curvature: Vec::new(),
            last_k: None,
            offset: 0.0,
        }
    }

    /// Signed curvature in the driving direction (left turn positive), smoothed over ±w points.
    fn plan(&mut self, track: &Track) {
        let pts: Vec<[f64; 2]> = track.points.iter().map(|p| [p.x, p.y]).collect();
        let n = pts.len();
        let w = 3i64;
        let d = self.dir;
        let mut curv = vec![0.0; n];
        for i in 0..n {
            let a = pts[loop_index(i, -w * d, n)];
            let b = pts[i];
            let c = pts[loop_index(i, w * d, n)];
            let h1 = heading_to(a, b);
            let h2 = heading_to(b, c);
            let turn = wrap_diff(h2, h1); // > 0: heading increases = turning left
            let len = dist(a, b) + dist(b, c);
            curv[i] = if len > 1e-9 { turn / (0.5 * len) } else { 0.0 };
        }
        let p = self.params;
        let mut v: Vec<f64> = curv
            .iter()
            .map(|k| (p.lat / k.abs().max(1e-6)).sqrt().min(p.vmax))
            .collect();
        // Braking pass: from each point, the speed must be low enough to reach the next one's.
        for _ in 0..2 {
            for step in 0..n {
                // Walk against the driving direction.
                let i = loop_index(0, -(step as i64) * d, n);
                let next = loop_index(i, d, n);
                let ds = dist(pts[i], pts[next]);
                let reach = (v[next] * v[next] + 2.0 * p.decel * ds).sqrt();
                if reach < v[i] {
                    v[i] = reach;
                }
            }
        }
        self.curvature = curv;
        self.profile = v;
    }

    fn nearest(&mut self, track: &Track, p: [f64; 2]) -> usize {
        let n = track.points.len();
        let k = match self.last_k {
            // Local search ±12 points; fall back to a full search if the car is far from it.
            Some(last) => {
                let mut best = last;
                let mut bd = f64::INFINITY;
                for s in -12..=12 {
                    let i = loop_index(last, s, n);
                    let q = &track.points[i];
                    let dd = (q.x - p[0]).powi(2) + (q.y - p[1]).powi(2);
                    if dd < bd {
                        bd = dd;
                        best = i;
                    }
                }
                if bd > 20.0f64.powi(2) {
                    track.nearest_point(p)
                } else {
                    best
                }
            }
            None => track.nearest_point(p),
        };
        self.last_k = Some(k);
        k
    }

    /// The action for car `car` of `state`.
    pub fn control(&mut self, state: &env::RaceState, track: &Track) -> Action {
        let c = &state.cars[self.car];
        let p = c.position;
        let n = track.points.len();
        let k = self.nearest(track, p);
        let pr = self.params;
        // Aim point: walk `look` metres ahead along the centreline.
        let look = pr.look + pr.look_per_speed * c.speed;
        let mut i = k;
        let mut walked = 0.0;
        while walked < look {
            let j = loop_index(i, self.dir, n);
            walked += dist(pt(track, i), pt(track, j));
            i = j;
            if i == k {
                break;
            }
        }
        let aim = pt(track, i);
        // Inside offset: the road's left normal in the driving direction is heading + π/2.
        let tangent = heading_to(
            pt(track, loop_index(i, -self.dir, n)),
            pt(track, loop_index(i, self.dir, n)),
        );
        let kappa = self.curvature[i];
        let mut want = (kappa * 40.0).clamp(-1.0, 1.0) * pr.line; // > 0: left turn, move left
        // Overtaking: a car alongside or up to 30 m ahead pushes the line to the roomier side.
        let mut gap_ahead = f64::INFINITY;
        for (j, o) in state.cars.iter().enumerate() {
            if j == self.car {
                continue;
            }
            let ko = track.nearest_point(o.position);
            let mut di = (ko as i64 - k as i64) * self.dir;
            let half = n as i64 / 2;
            di = (di + half).rem_euclid(n as i64) - half;
            let along = di as f64 * env::track::TRACK_DETAIL_STEP;
            if !(-4.0..=30.0).contains(&along) {
                continue;
            }
            let lat_o = self.lateral(track, ko, o.position);
            let pass_left = (lat_o - 3.5).abs() < (lat_o + 3.5).abs();
            let side = if lat_o < 0.0 || (lat_o.abs() < 0.5 && pass_left) {
                lat_o + 3.5
            } else {
                lat_o - 3.5
            };
            want = side.clamp(-4.5, 4.5);
            if along > 0.0 && (self.lateral(track, k, p) - lat_o).abs() < 2.5 {
                gap_ahead = gap_ahead.min(along);
            }
        }
        self.offset += (want - self.offset).clamp(-0.25, 0.25);
        let shift = self.offset;
        let left = [
            -(tangent + std::f64::consts::FRAC_PI_2).sin(),
            (tangent + std::f64::consts::FRAC_PI_2).cos(),
        ];
        let target = [aim[0] + shift * left[0], aim[1] + shift * left[1]];
        let desired = heading_to(p, target);
        let e = wrap_diff(c.angle, desired);
        let steer = (pr.gain * e + pr.damp * c.angular_velocity).clamp(-1.0, 1.0);
        // Speed: the planned profile a little ahead (the car needs a moment to react).
        let ahead = loop_index(k, 2 * self.dir, n);
        let mut target_v = self.profile[k].min(self.profile[ahead]);
        if gap_ahead < 8.0 {
            // Right behind another car: do not ram it while the line moves over.
            target_v = target_v.min((c.speed - 2.0).max(15.0));
        }
        let (gas, brake) = if c.speed < target_v - 1.0 {
            (1.0 - 0.6 * steer.abs(), 0.0)
        } else if c.speed > target_v + 3.0 {
            (0.0, 0.8)
        } else {
            (0.1, 0.0)
        };
        Action::new(steer, gas, brake)
    }
}

impl Racer {
    /// Signed lateral offset (m, + = left of the driving direction) of `p` from centreline point `k`.
    fn lateral(&self, track: &Track, k: usize, p: [f64; 2]) -> f64 {
        let n = track.points.len();
        let t = heading_to(
            pt(track, loop_index(k, -self.dir, n)),
            pt(track, loop_index(k, self.dir, n)),
        );
        let q = pt(track, k);
        let left = [
            -(t + std::f64::consts::FRAC_PI_2).sin(),
            (t + std::f64::consts::FRAC_PI_2).cos(),
        ];
        (p[0] - q[0]) * left[0] + (p[1] - q[1]) * left[1]
    }
}

fn pt(track: &Track, i: usize) -> [f64; 2] {
    let q = &track.points[i];
    [q.x, q.y]
}

fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
}

impl Agent for Racer {
    fn reset(&mut self, _seed: u64, race: &RaceInfo<'_>) {
        self.car = race.car;
        self.dir = match race.direction {
            Direction::Ccw => 1,
            Direction::Cw => -1,
        };
        self.last_k = None;
        self.offset = 0.0;
        self.plan(race.track);
    }
    fn act(&mut self, obs: &Observation<'_>) -> Action {
        let state = obs
            .state
            .expect("racer declares uses_state, so the harness passes the state");
        self.control(state, obs.track)
    }
    fn uses_pixels(&self) -> bool {
        false
    }
    fn uses_state(&self) -> bool {
        true
    }
}

pub fn kind() -> AgentKind {
    let d = RacerParams::default();
    AgentKind {
        name: "racer".into(),
        usage: format!(
            "racer[:vmax={},lat={},decel={},gain={},look={},look_per_speed={},line={},damp={}]",
            d.vmax, d.lat, d.decel, d.gain, d.look, d.look_per_speed, d.line, d.damp
        ),
        about: "plans a speed profile from curvature, brakes before corners, cuts apexes a little"
            .into(),
        factory: Arc::new(move |spec| {
            let defaults: Vec<(String, String)> = [
                ("vmax", d.vmax),
                ("lat", d.lat),
                ("decel", d.decel),
                ("gain", d.gain),
                ("look", d.look),
                ("look_per_speed", d.look_per_speed),
                ("line", d.line),
                ("damp", d.damp),
            ]
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect();
            let allowed: Vec<(&str, &str)> = defaults
                .iter()
                .map(|(k, v)| (k.as_str(), v.as_str()))
                .collect();
            let p = spec.params(&allowed)?;
            let params = RacerParams {
                vmax: p.positive("vmax", d.vmax)?,
                lat: p.positive("lat", d.lat)?,
                decel: p.positive("decel", d.decel)?,
                gain: p.non_negative("gain", d.gain)?,
                look: p.non_negative("look", d.look)?,
                look_per_speed: p.non_negative("look_per_speed", d.look_per_speed)?,
                line: p.f64_in("line", d.line, 0.0, 6.0)?,
                damp: p.non_negative("damp", d.damp)?,
            };
            Ok(Box::new(Racer::new(params)))
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use env::{EnvConfig, MultiCarRacing};

    /// Physical parameters that cannot drive a car are refused with what is valid.
    #[test]
    fn impossible_parameters_are_refused() {
        let reg = crate::Registry::builtin();
        for (spec, want) in [
            ("racer:vmax=-5", "`vmax` must be greater than 0, got -5"),
            ("racer:decel=0", "`decel` must be greater than 0, got 0"),
            ("racer:lat=0", "`lat` must be greater than 0, got 0"),
            ("racer:gain=-1", "`gain` must be 0 or more, got -1"),
        ] {
            let e = reg.check(spec).err().unwrap();
            assert!(e.0.contains(want), "{spec}: {}", e.0);
        }
        assert!(reg.check("racer:vmax=50,look=0").is_ok());
    }

    /// The racer's reason to exist: alone it finishes laps well above the solve threshold (900),
    /// in both directions, without leaving the playfield.
    #[test]
    fn finishes_laps_fast() {
        let mut total = 0.0;
        let seeds = [0u64, 1, 2, 3, 4, 5];
        for &seed in &seeds {
            let cfg = EnvConfig {
                num_agents: 1,
                render_observations: false,
                ..Default::default()
            };
            let mut e = MultiCarRacing::new(cfg).unwrap();
            e.reset(Some(seed)).unwrap();
            let track = e.track().clone();
            let mut a = Racer::new(RacerParams::default());
            a.reset(
                0,
                &RaceInfo {
                    car: 0,
                    num_agents: 1,
                    track: &track,
                    direction: e.state().direction,
                },
            );
            loop {
                let s = e.state();
                let obs = Observation {
                    car: 0,
                    pixels: &[],
                    state: Some(&s),
                    track: &track,
                    all_pixels: &[],
                    prev_actions: &[],
                };
                let act = a.act(&obs);
                let r = e.step(&[act]).unwrap();
                assert!(!r.info.left_playfield[0]);
                if r.terminated[0] || r.truncated[0] {
                    assert_eq!(
                        r.info.tiles_visited[0],
                        track.n_tiles(),
                        "seed {seed} did not finish"
                    );
                    total += r.info.returns[0];
                    break;
                }
            }
        }
        let mean = total / seeds.len() as f64;
        assert!(mean > 900.0, "mean score {mean}");
    }
}
