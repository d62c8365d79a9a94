//! The gym 0.17 car (docs/env.md#the-car) as "Option B" (docs/env.md#option-b-recipe): one rigid
//! body carrying the whole car's mass, four wheels kept as kinematic state (spin, steering joint
//! angle, tile sets), wheel forces computed here and integrated by `crate::physics` on rapier2d.

use std::f64::consts::PI;

/// SIZE = 0.02 m per model unit (docs/env.md#geometry-and-mass).
pub const SIZE: f64 = 0.02;
/// 1e8·SIZE² (docs/env.md#dynamics-constants).
pub const ENGINE_POWER: f64 = 100_000_000.0 * SIZE * SIZE;
/// Virtual spin inertia of a wheel, 4000·SIZE² (docs/env.md#dynamics-constants).
pub const WHEEL_MOMENT_OF_INERTIA: f64 = 4000.0 * SIZE * SIZE;
/// Road friction limit, 1e6·SIZE² N (docs/env.md#dynamics-constants).
pub const FRICTION_LIMIT: f64 = 1_000_000.0 * SIZE * SIZE;
/// Slip-force gain 205000·SIZE² (docs/env.md#dynamics-constants).
pub const SLIP_GAIN: f64 = 205_000.0 * SIZE * SIZE;
/// Wheel radius 27·SIZE (docs/env.md#dynamics-constants).
pub const WHEEL_RAD: f64 = 27.0 * SIZE;
/// Half extents of a wheel box (14·SIZE × 27·SIZE).
pub const WHEEL_HALF: [f64; 2] = [14.0 * SIZE, 27.0 * SIZE];
/// Rad/s removed per step at brake 1 (docs/env.md#dynamics-constants).
pub const BRAKE_FORCE: f64 = 15.0;
/// Local anchors of wheels 0..3: front-left, front-right, rear-left, rear-right
/// (docs/env.md#geometry-and-mass).
pub const WHEEL_POS: [[f64; 2]; 4] = [[-1.1, 1.6], [1.1, 1.6], [-1.1, -1.64], [1.1, -1.64]];
/// The four hull fixtures in Box2D's stored (CCW, convex-hull) vertex order, as the golden index
/// records them (`car_model.hull_fixture_local_vertices`): the draw order of
/// docs/env.md#draw-order.
pub const HULL_POLYS: [&[[f64; 2]]; 4] = [
    &[[1.2, 2.2], [1.2, 2.6], [-1.2, 2.6], [-1.2, 2.2]],
    &[[0.4, 0.4], [0.3, 2.4], [-0.3, 2.4], [-0.4, 0.4]],
    &[
        [1.0, -0.8],
        [1.0, -0.2],
        [0.5, 0.4],
        [-0.5, 0.4],
        [-1.0, -0.2],
        [-1.0, -0.8],
        [-0.4, -1.8],
        [0.4, -1.8],
    ],
    &[[1.0, -2.4], [1.0, -1.8], [-1.0, -1.8], [-1.0, -2.4]],
];
/// The whole car's mass, local centre of mass and inertia about it
/// (docs/env.md#option-b-recipe item 1).
pub const CAR_MASS: f64 = 7.30192;
pub const CAR_COM: [f64; 2] = [0.0, -0.080458];
pub const CAR_INERTIA: f64 = 19.1704;
/// Σ m_w·|a_i − c|² / I, the yaw kept by the wheels' straight-line position update
/// (docs/env.md#option-b-recipe item 3).
pub const YAW_KEEP: f64 = 0.048434;
/// Box2D's max translation (2 m/step) and rotation (π/2 per step) caps at dt = 0.02
/// (docs/env.md#physics-step).
pub const MAX_SPEED: f64 = 100.0;
pub const MAX_ANGVEL: f64 = 0.5 * PI / 0.02;
/// Steering joint limit (docs/env.md#geometry-and-mass) and where Box2D's position correction
/// leaves an overshoot (docs/env.md#option-b-recipe item 4).
pub const JOINT_LIMIT: f64 = 0.4;
pub const JOINT_OVERSHOOT: f64 = 0.4349;
/// Box2D's max angular correction per step, 8°.
pub const MAX_ANGULAR_CORRECTION: f64 = 8.0 * PI / 180.0;

/// Per-wheel state (docs/env.md#control-mapping, docs/env.md#wheel-step). `tiles` is the set of
/// tiles the wheel overlaps, as the contact listener maintains it (sorted, small).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Wheel {
    pub omega: f64,
    pub phase: f64,
    pub gas: f64,
    pub brake: f64,
    pub steer: f64,
    pub joint_angle: f64,
    pub tiles: Vec<u32>,
}

/// The force on the car from one wheel, and the motor speed that moves its joint this step.
#[derive(Debug, Clone, Copy)]
pub struct WheelForce {
    pub force: [f64; 2],
    pub point: [f64; 2],
    pub motor_speed: f64,
}

/// Rigid-body state of a car as the recipe needs it (COM velocity, hull angle unwrapped).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Kinematics {
    /// Hull body origin.
    pub position: [f64; 2],
    /// Unwrapped hull angle (docs/env.md#option-b-recipe item 6).
    pub angle: f64,
    /// Velocity of the centre of mass.
    pub velocity: [f64; 2],
    pub angvel: f64,
    /// Hull angle at the start of the previous step (docs/env.md#option-b-recipe item 2).
    pub prev_angle: f64,
}

pub fn rotate(a: f64, v: [f64; 2]) -> [f64; 2] {
    let (s, c) = a.sin_cos();
    [c * v[0] - s * v[1], s * v[0] + c * v[1]]
}

/// numpy sign (0 for 0).
fn sign(x: f64) -> f64 {
    crate::track::np_sign(x)
}

/// The controls of docs/env.md#control-mapping for one car: `steer(−a0)`, `gas(a1)`, `brake(a2)`.
pub fn apply_controls(wheels: &mut [Wheel; 4], steer: f64, gas: f64, brake: f64) {
    wheels[0].steer = -steer;
    wheels[1].steer = -steer;
    let g = gas.clamp(0.0, 1.0);
    for w in &mut wheels[2..4] {
        let diff = (g - w.gas).min(0.1);
        w.gas += diff;
    }
    for w in wheels.iter_mut() {
        w.brake = brake;
    }
}

/// docs/env.md#wheel-step for every wheel in index order, with the lagged lever arm of
/// docs/env.md#option-b-recipe item 2. Updates each wheel's spin and phase; returns the forces to
/// integrate.
pub fn wheel_forces(k: &Kinematics, wheels: &mut [Wheel; 4], dt: f64) -> [WheelForce; 4] {
    let mut out = [WheelForce {
        force: [0.0; 2],
        point: [0.0; 2],
        motor_speed: 0.0,
    }; 4];
    for (i, w) in wheels.iter_mut().enumerate() {
        let err = w.steer - w.joint_angle;
        let motor_speed = sign(err) * (50.0 * err.abs()).min(3.0);
        // Grass 0.6·400; on any tile max(240, 400·road_friction) = 400, road_friction being 1
        // (docs/env.md#wheel-step).
        let friction_limit = if w.tiles.is_empty() {
            FRICTION_LIMIT * 0.6
        } else {
            FRICTION_LIMIT
        };
        let wa = k.angle + w.joint_angle;
        let forw = rotate(wa, [0.0, 1.0]);
        let side = rotate(wa, [1.0, 0.0]);
        let lever = rotate(k.prev_angle, sub(WHEEL_POS[i], CAR_COM));
        let v = [
            k.velocity[0] - k.angvel * lever[1],
            k.velocity[1] + k.angvel * lever[0],
        ];
        let vf = forw[0] * v[0] + forw[1] * v[1];
        let vs = side[0] * v[0] + side[1] * v[1];
        w.omega += dt * ENGINE_POWER * w.gas / WHEEL_MOMENT_OF_INERTIA / (w.omega.abs() + 5.0);
        if w.brake >= 0.9 {
            w.omega = 0.0;
        } else if w.brake > 0.0 {
            let dir = -sign(w.omega);
            let mut val = BRAKE_FORCE * w.brake;
            if val.abs() > w.omega.abs() {
                val = w.omega.abs();
            }
            w.omega += dir * val;
        }
        w.phase += w.omega * dt;
        let vr = w.omega * WHEEL_RAD;
        let mut f_force = (-vf + vr) * SLIP_GAIN;
        let mut p_force = -vs * SLIP_GAIN;
        let force = (f_force * f_force + p_force * p_force).sqrt();
        if force.abs() > friction_limit {
            f_force = f_force / force * friction_limit;
            p_force = p_force / force * friction_limit;
        }
        w.omega -= dt * f_force * WHEEL_RAD / WHEEL_MOMENT_OF_INERTIA;
        let f = [
            p_force * side[0] + f_force * forw[0],
            p_force * side[1] + f_force * forw[1],
        ];
        let point = add(k.position, rotate(k.angle, WHEEL_POS[i]));
        out[i] = WheelForce {
            force: f,
            point,
            motor_speed,
        };
    }
    out
}

/// The new COM velocity and angular velocity after this step's wheel forces, capped at Box2D's
/// limits (docs/env.md#option-b-recipe item 3).
pub fn integrate_velocity(k: &Kinematics, forces: &[WheelForce; 4], dt: f64) -> ([f64; 2], f64) {
    let com_world = add(k.position, rotate(k.angle, CAR_COM));
    let mut f = [0.0; 2];
    let mut torque = 0.0;
    for wf in forces {
        f = add(f, wf.force);
        let r = sub(wf.point, com_world);
        torque += r[0] * wf.force[1] - r[1] * wf.force[0];
    }
    let omega = k.angvel * (1.0 - YAW_KEEP * (1.0 - (k.angle - k.prev_angle).cos()));
    let mut v = [
        k.velocity[0] + f[0] * dt / CAR_MASS,
        k.velocity[1] + f[1] * dt / CAR_MASS,
    ];
    let mut w = omega + torque * dt / CAR_INERTIA;
    let speed = (v[0] * v[0] + v[1] * v[1]).sqrt();
    if speed > MAX_SPEED {
        v = [v[0] * MAX_SPEED / speed, v[1] * MAX_SPEED / speed];
    }
    w = w.clamp(-MAX_ANGVEL, MAX_ANGVEL);
    (v, w)
}

/// Advances a steering joint by one step of its motor, with Box2D's limit behaviour
/// (docs/env.md#option-b-recipe item 4).
pub fn advance_joint(a0: f64, motor_speed: f64, dt: f64) -> f64 {
    let d = motor_speed * dt;
    if a0 > -JOINT_LIMIT && a0 < JOINT_LIMIT {
        return a0 + d;
    }
    if a0 <= -JOINT_LIMIT {
        let a = a0 + d.max(0.0);
        if a < -JOINT_OVERSHOOT {
            (a + MAX_ANGULAR_CORRECTION).min(-JOINT_OVERSHOOT)
        } else {
            a
        }
    } else {
        let a = a0 + d.min(0.0);
        if a > JOINT_OVERSHOOT {
            (a - MAX_ANGULAR_CORRECTION).max(JOINT_OVERSHOOT)
        } else {
            a
        }
    }
}

/// The reset step's joint snap rotates the hull by Δ(θ), a fit to Box2D (docs/env.md#spawn-snap).
pub fn spawn_snap(theta: f64) -> f64 {
    -theta.sin() * (0.0485 + 0.001 * (1.0 - theta.cos()))
}

pub fn add(a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
    [a[0] + b[0], a[1] + b[1]]
}

pub fn sub(a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
    [a[0] - b[0], a[1] - b[1]]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn constants_are_the_gym_numbers() {
        assert!((ENGINE_POWER - 40000.0).abs() < 1e-9);
        assert!((WHEEL_MOMENT_OF_INERTIA - 1.6).abs() < 1e-12);
        assert!((FRICTION_LIMIT - 400.0).abs() < 1e-9);
        assert!((SLIP_GAIN - 82.0).abs() < 1e-9);
    }

    #[test]
    fn steering_saturates_near_042() {
        let mut a = 0.0;
        let mut seq = vec![];
        for _ in 0..9 {
            let err: f64 = -1.0 - a;
            let ms = err.signum() * (50.0 * err.abs()).min(3.0);
            a = advance_joint(a, ms, 0.02);
            seq.push((a * 100.0).round() / 100.0);
        }
        assert_eq!(
            seq,
            vec![-0.06, -0.12, -0.18, -0.24, -0.3, -0.36, -0.42, -0.42, -0.42]
        );
    }

    #[test]
    fn gas_ramps_by_tenths() {
        let mut w: [Wheel; 4] = Default::default();
        for k in 1..=12 {
            apply_controls(&mut w, 0.0, 1.0, 0.0);
            let expect = (k.min(10) as f64) / 10.0;
            assert!((w[2].gas - expect).abs() < 1e-9 && w[0].gas == 0.0);
        }
        apply_controls(&mut w, 0.0, 0.0, 0.0);
        assert_eq!(w[3].gas, 0.0, "decreases are instant");
        apply_controls(&mut w, 0.0, 7.0, 0.0);
        assert!(
            (w[3].gas - 0.1).abs() < 1e-12,
            "gas is clipped to [0, 1] before the ramp"
        );
    }
}
