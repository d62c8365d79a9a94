//! rapier2d world of the cars (docs/env.md#physics-step, docs/env.md#option-b-recipe): one dynamic
//! body per car with the whole car's mass properties, hull and wheel colliders for real car–car
//! contacts, Box2D's caps applied by hand.
//!
//! The wheel forces are integrated by us into velocities (docs/env.md#option-b-recipe item 5:
//! rapier's per-substep force integration lags the pose), then rapier's step resolves car–car
//! contacts and moves the bodies. Tiles are not physics objects here: their overlap with wheels is
//! a geometric test in `crate::contact` that follows Box2D's event timing
//! (docs/env.md#event-timing).

use crate::car::{
    self, CAR_COM, CAR_INERTIA, CAR_MASS, HULL_POLYS, Kinematics, WHEEL_HALF, WHEEL_POS,
};
use rapier2d::prelude::*;

/// Membership groups: hulls collide with hulls and wheels; wheels only with hulls (wheel category
/// 0x20, mask 0x1: docs/env.md#geometry-and-mass). A car's own wheels never touch its hull: they
/// share one rigid body.
const HULL_GROUP: Group = Group::GROUP_1;
const WHEEL_GROUP: Group = Group::GROUP_2;

/// Car–car contacts have friction 0.2 and restitution 0 (docs/env.md#geometry-and-mass).
const CAR_FRICTION: f64 = 0.2;

pub struct CarBody {
    pub body: RigidBodyHandle,
    /// Colliders of the two steered front wheels, re-posed each step.
    pub front_wheels: [ColliderHandle; 2],
}

/// The physics world of one race.
pub struct Physics {
    world: PhysicsWorld,
    pub cars: Vec<CarBody>,
}

fn v2(a: [f64; 2]) -> Vector {
    Vector::new(a[0], a[1])
}

impl Physics {
    pub fn new(dt: f64) -> Self {
        let mut world = PhysicsWorld::new();
        world.gravity = Vector::new(0.0, 0.0);
        world.integration_parameters.dt = dt;
        // At least 4 solver iterations (docs/env.md#option-b-recipe item 5).
        world.integration_parameters.num_solver_iterations = 4;
        Physics {
            world,
            cars: Vec::new(),
        }
    }

    /// Adds a car with its body origin at `position`, hull angle `angle`, at rest.
    pub fn add_car(&mut self, position: [f64; 2], angle: f64) -> usize {
        let body = RigidBodyBuilder::dynamic()
            .translation(v2(position))
            .rotation(angle)
            .additional_mass_properties(MassProperties::new(v2(CAR_COM), CAR_MASS, CAR_INERTIA))
            .allow_fast_rotation(true)
            .can_sleep(false)
            .build();
        let handle = self.world.insert_body(body);
        let groups_hull = InteractionGroups::new(
            HULL_GROUP,
            HULL_GROUP | WHEEL_GROUP,
            InteractionTestMode::And,
        );
        let groups_wheel =
            InteractionGroups::new(WHEEL_GROUP, HULL_GROUP, InteractionTestMode::And);
        for poly in HULL_POLYS {
            let pts: Vec<Vector> = poly.iter().map(|p| v2(*p)).collect();
            let c = ColliderBuilder::convex_hull(&pts)
                .expect("hull fixtures are convex")
                .density(0.0)
                .friction(CAR_FRICTION)
                .restitution(0.0)
                .collision_groups(groups_hull)
                .build();
            self.world.insert_collider(c, Some(handle));
        }
        let mut front = Vec::new();
        for (i, a) in WHEEL_POS.iter().enumerate() {
            let c = ColliderBuilder::cuboid(WHEEL_HALF[0], WHEEL_HALF[1])
                .translation(v2(*a))
                .density(0.0)
                .friction(CAR_FRICTION)
                .restitution(0.0)
                .collision_groups(groups_wheel)
                .build();
            let h = self.world.insert_collider(c, Some(handle));
            if i < 2 {
                front.push(h);
            }
        }
        self.cars.push(CarBody {
            body: handle,
            front_wheels: [front[0], front[1]],
        });
        self.cars.len() - 1
    }

    /// Sets a car's pose (body origin and angle) and velocities directly (spawn snap).
    pub fn set_pose(&mut self, car: usize, position: [f64; 2], angle: f64) {
        let b = &mut self.world.bodies[self.cars[car].body];
        b.set_position(Pose::new(v2(position), angle), true);
    }

    /// Hands this step's velocities to rapier and re-poses the steered wheel colliders.
    pub fn set_motion(
        &mut self,
        car: usize,
        velocity: [f64; 2],
        angvel: f64,
        joint_angles: [f64; 2],
    ) {
        let cb = &self.cars[car];
        let b = &mut self.world.bodies[cb.body];
        b.set_linvel(v2(velocity), true);
        b.set_angvel(angvel, true);
        for (k, h) in cb.front_wheels.iter().enumerate() {
            if let Some(c) = self.world.colliders.get_mut(*h) {
                c.set_position_wrt_parent(Pose::new(v2(WHEEL_POS[k]), joint_angles[k]));
            }
        }
    }

    /// One rapier step: contacts between cars are resolved, bodies move.
    pub fn step(&mut self) {
        self.world.step();
    }

    /// Reads a car's state back; `prev` supplies the unwrapped angle to continue and the previous
    /// step's start angle.
    pub fn kinematics(&self, car: usize, prev: &Kinematics) -> Kinematics {
        let b = &self.world.bodies[self.cars[car].body];
        let pos = b.translation();
        let wrapped = b.rotation().angle();
        // Accumulate the rotation so spins do not wrap (docs/env.md#option-b-recipe item 6).
        let d = (wrapped - prev.angle + std::f64::consts::PI)
            .rem_euclid(2.0 * std::f64::consts::PI)
            - std::f64::consts::PI;
        let mut v = [b.linvel().x, b.linvel().y];
        let mut w = b.angvel();
        // Box2D caps every body at 2 m and π/2 rad per step; contacts may push past them
        // (docs/env.md#physics-step).
        let speed = (v[0] * v[0] + v[1] * v[1]).sqrt();
        if speed > car::MAX_SPEED {
            v = [v[0] * car::MAX_SPEED / speed, v[1] * car::MAX_SPEED / speed];
        }
        w = w.clamp(-car::MAX_ANGVEL, car::MAX_ANGVEL);
        Kinematics {
            position: [pos.x, pos.y],
            angle: prev.angle + d,
            velocity: v,
            angvel: w,
            prev_angle: prev.prev_angle,
        }
    }
}
