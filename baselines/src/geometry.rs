//! Small geometric helpers shared by the scripted agents, in the env's conventions
//! (docs/env.md#conventions: a body with angle a faces (−sin a, cos a); steer +1 turns right).

use std::f64::consts::PI;

/// Heading angle (env convention) of the direction from `p` to `q`: atan2(−dx, dy).
pub fn heading_to(p: [f64; 2], q: [f64; 2]) -> f64 {
    (-(q[0] - p[0])).atan2(q[1] - p[1])
}

/// `((a − b + π) rem_euclid 2π) − π`: the signed difference a − b wrapped into [−π, π).
/// Positive means a is rotated counter-clockwise of b, so the car must turn right (+steer).
pub fn wrap_diff(a: f64, b: f64) -> f64 {
    (a - b + PI).rem_euclid(2.0 * PI) - PI
}

/// Index `k + step` on a closed loop of `n` points (`step` may be negative).
pub fn loop_index(k: usize, step: i64, n: usize) -> usize {
    (k as i64 + step).rem_euclid(n as i64) as usize
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn conventions() {
        // Angle 0 faces +y; a point straight ahead has heading 0, one to the left (−x) heading +π/2.
        assert_eq!(heading_to([0.0, 0.0], [0.0, 5.0]), 0.0);
        assert!((heading_to([0.0, 0.0], [-1.0, 0.0]) - PI / 2.0).abs() < 1e-15);
        assert!((wrap_diff(3.0, -3.0) - (6.0 - 2.0 * PI)).abs() < 1e-12);
        assert_eq!(wrap_diff(0.5, 0.25), 0.25);
        assert_eq!(loop_index(2, -5, 10), 7);
        assert_eq!(loop_index(8, 6, 10), 4);
    }
}
