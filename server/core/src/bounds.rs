//! The hard motion bounds of one tick: the box every solve of the tick runs in, so that no
//! answer asks a joint to move faster or accelerate harder than the robot can.
//!
//! Per joint, with `q₁, q₂` the last two answers, `dt₁` the time step between them and `dt` this
//! tick's, `v₁ = (q₁ − q₂)/dt₁` and the constant-velocity prediction `p = q₁ + v₁·dt`:
//!
//! - the joint limits `[l, u]`;
//! - the acceleration box `p ± ā·dt²` (`|q − q₁ − v₁·dt| ≤ ā·dt²` is `|a| ≤ ā` for
//!   `a = ((q − q₁)/dt − v₁)/dt`); none where `ā` is unknown;
//! - the velocity box `q₁ + dt·[−v̄⁻, v̄⁺]`, where `v̄⁺ = min(v̄, √(2ā(u − q₁)))` (and `v̄⁻`
//!   likewise towards `l`): the speed from which the joint can still stop at `ā` before its
//!   limit.
//!
//! When they do not intersect (the previous velocity above a lowered limit, a reconfiguration, a
//! start in motion), the joint limits come first, then the acceleration bound: the box is the
//! point of (acceleration box ∩ joint limits) nearest the velocity box — braking at `ā` towards
//! it. So the box is never empty and never NaN.
//!
//! A solve that only respects this box is greedy: on a far goal it accelerates at `ā` until it
//! is there, and overshoots (measured: a 30 cm step on the UR5 at 1 kHz oscillated by 1–4 cm
//! and never settled). [`MotionBox::towards`] adds what a trapezoid profile knows: towards a
//! target moving at `v*`, each joint may approach only as fast as it can still brake at `ā` to
//! the target's velocity by the time it gets there.

use crate::model::MAX_DOF;

/// One tick's box, and which of its edges are motion bounds (not joint limits).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MotionBox {
    /// Lower edge per joint.
    pub lower: [f64; MAX_DOF],
    /// Upper edge per joint.
    pub upper: [f64; MAX_DOF],
    /// Bit `j`: joint `j`'s lower edge is a velocity or acceleration bound.
    pub lower_is_motion: u32,
    /// Bit `j`: joint `j`'s upper edge is a velocity or acceleration bound.
    pub upper_is_motion: u32,
}

/// What a tick's box is made from, per joint (the first `n` entries of each slice are used).
#[derive(Clone, Copy, Debug)]
pub struct MotionState<'a> {
    /// The last answer `q₁`.
    pub q1: &'a [f64],
    /// The one before `q₂`.
    pub q2: &'a [f64],
    /// The time step from `q₂` to `q₁` (s).
    pub previous_dt: f64,
    /// This tick's time step (s).
    pub dt: f64,
    /// Joint limits.
    pub lower: &'a [f64],
    /// Joint limits.
    pub upper: &'a [f64],
    /// Velocity limits `v̄` (∞ where unknown).
    pub velocity: &'a [f64],
    /// Acceleration limits `ā` (∞ where unknown).
    pub acceleration: &'a [f64],
}

impl MotionBox {
    /// The box of a tick.
    pub fn new(s: &MotionState) -> Self {
        let mut b = Self {
            lower: [0.0; MAX_DOF],
            upper: [0.0; MAX_DOF],
            lower_is_motion: 0,
            upper_is_motion: 0,
        };
        for j in 0..s.q1.len() {
            let (lo, hi, lo_motion, hi_motion) = joint_box(s, j);
            b.lower[j] = lo;
            b.upper[j] = hi;
            b.lower_is_motion |= u32::from(lo_motion) << j;
            b.upper_is_motion |= u32::from(hi_motion) << j;
        }
        b
    }

    /// A box of the joint limits alone (no motion bound).
    pub fn joint_limits(lower: &[f64], upper: &[f64]) -> Self {
        let mut b = Self {
            lower: [0.0; MAX_DOF],
            upper: [0.0; MAX_DOF],
            lower_is_motion: 0,
            upper_is_motion: 0,
        };
        b.lower[..lower.len()].copy_from_slice(lower);
        b.upper[..upper.len()].copy_from_slice(upper);
        b
    }

    /// Whether every joint of `q` is inside its box.
    pub fn contains(&self, q: &[f64]) -> bool {
        q.iter()
            .enumerate()
            .all(|(j, &x)| x >= self.lower[j] && x <= self.upper[j])
    }

    /// This box with each joint's approach to `target` capped: relative to the target's
    /// velocity `target_velocity`, a joint may move towards it only as fast as it can still brake
    /// at `ā` (`acceleration`) before it gets there (`v ≤ v* + w`, [`braking_speed`] over the
    /// remaining distance). A target within one tick's reach is not capped. A cap below the box's other edge leaves that
    /// edge (braking at `ā`: the acceleration bound comes first).
    pub fn towards(
        &self,
        q1: &[f64],
        target: &[f64],
        target_velocity: &[f64],
        dt: f64,
        acceleration: &[f64],
    ) -> Self {
        let mut b = *self;
        for j in 0..q1.len() {
            let (t, a) = (target[j], acceleration[j]);
            // The target's displacement beyond where its own motion takes it this tick.
            let r = t - q1[j] - target_velocity[j] * dt;
            let w = braking_speed(r.abs(), a, dt);
            if w.is_nan() || w * dt >= r.abs() {
                continue; // within this tick's reach: no cap
            }
            let cap = q1[j] + (target_velocity[j] + w * r.signum()) * dt;
            let bit = 1 << j;
            if r >= 0.0 && cap < b.upper[j] {
                b.upper[j] = cap.max(b.lower[j]);
                b.upper_is_motion |= bit;
            } else if r < 0.0 && cap > b.lower[j] {
                b.lower[j] = cap.min(b.upper[j]);
                b.lower_is_motion |= bit;
            }
        }
        b
    }

    /// `x` clamped into joint `j`'s box.
    #[inline]
    pub fn clamp(&self, j: usize, x: f64) -> f64 {
        x.clamp(self.lower[j], self.upper[j])
    }

    /// The joints of `q` held at a velocity or acceleration edge of the box.
    pub fn limited(&self, q: &[f64]) -> u32 {
        let mut mask = 0;
        for (j, &x) in q.iter().enumerate() {
            let bit = 1 << j;
            let at_lower = x <= self.lower[j] && self.lower_is_motion & bit != 0;
            let at_upper = x >= self.upper[j] && self.upper_is_motion & bit != 0;
            if at_lower || at_upper {
                mask |= bit;
            }
        }
        mask
    }
}

/// The fastest speed `w` from which a joint covering `distance` can still come to rest at `ā`
/// (`a`) in ticks of `dt`: this tick's move `w·dt` plus the braking that follows,
/// `w²/2ā − w·dt/2`, within the distance: `w = √((ā·dt/2)² + 2ā·d) − ā·dt/2`. NaN for an unknown
/// `ā`. A distance within `ā·dt²` is covered in this one tick (`w·dt ≥ d`).
pub fn braking_speed(distance: f64, a: f64, dt: f64) -> f64 {
    // Rationalised: the difference of two near-equal roots would cancel for small distances.
    let h = 0.5 * a * dt;
    2.0 * a * distance / ((h * h + 2.0 * a * distance).sqrt() + h)
}

/// The fastest speed `w` from which a joint `distance` from its limit can move this tick and then
/// stop before the limit, braking by at most `ā·dt` per tick (`a`): exactly, with the last
/// partial tick. With `m` whole ticks of braking (`m·ā·dt ≤ w`) it covers
/// `dt·((m + 1)·w − ā·dt·m(m + 1)/2)`. NaN for an unknown `ā`.
pub fn stopping_speed(distance: f64, a: f64, dt: f64) -> f64 {
    let step = a * dt;
    if !step.is_finite() || step <= 0.0 {
        return f64::NAN;
    }
    // The continuous estimate is within a tick of the answer; the exact speed for `m` whole
    // ticks is linear in the distance.
    let estimate = braking_speed(distance, a, dt);
    let exact = |m: f64| (distance / dt + step * m * (m + 1.0) / 2.0) / (m + 1.0);
    let mut m = (estimate / step).floor().max(0.0);
    let mut w = exact(m);
    while w < m * step && m > 0.0 {
        m -= 1.0;
        w = exact(m);
    }
    w
}

/// How far a joint moving at `w` goes, this tick's move and then braking by `ā·dt` per tick
/// (`a`): `dt·((m + 1)·w − ā·dt·m(m + 1)/2)` with `m = ⌊w/(ā·dt)⌋` whole ticks of braking —
/// the distance whose [`stopping_speed`] is `w`.
pub fn distance_to_stop(w: f64, a: f64, dt: f64) -> f64 {
    let step = a * dt;
    let m = (w / step).floor().max(0.0);
    dt * ((m + 1.0) * w - step * m * (m + 1.0) / 2.0)
}

/// A room beyond which a joint stops from `w` within it braking at `a`: at least
/// [`distance_to_stop`] (by a margin of 1e-9 of it for rounding) — its bound over a real number
/// of braking ticks, `dt (w + ā·dt/2)² / (2 ā·dt)`, which needs no floor (measured: a fifth of
/// the motion box's instructions). Any room above it will do as a threshold: the speed found
/// within it is at or above `w` anyway. −∞ with `a` unknown (nothing is capped then).
#[inline]
fn free_room(w: f64, a: f64, dt: f64) -> f64 {
    let step = a * dt;
    if step.is_finite() {
        dt * (w + 0.5 * step).powi(2) / (2.0 * step) * (1.0 + 1e-9)
    } else {
        f64::NEG_INFINITY
    }
}

/// Joint `j`'s box and whether its lower and upper edges are motion bounds.
fn joint_box(s: &MotionState, j: usize) -> (f64, f64, bool, bool) {
    let (q1, q2, dt, dt1) = (s.q1[j], s.q2[j], s.dt, s.previous_dt);
    let (l, u, v_max, a_max) = (s.lower[j], s.upper[j], s.velocity[j], s.acceleration[j]);
    // The constant-velocity prediction; at an unchanged time step exactly 2q₁ − q₂.
    let predicted = if dt == dt1 {
        2.0 * q1 - q2
    } else {
        q1 + (q1 - q2) / dt1 * dt
    };
    let reach = a_max * dt * dt;
    let (a_lo, a_hi) = if reach.is_finite() {
        (predicted - reach, predicted + reach)
    } else {
        (f64::NEG_INFINITY, f64::INFINITY)
    };
    // Stoppable before the limits at ā (no cap where ā or the limit is unknown). With more
    // room than the velocity bound needs to stop, the stopping speed is above the bound,
    // which holds: no need to find it.
    let free_room = free_room(v_max, a_max, dt);
    let stoppable = |room: f64| {
        if room > free_room {
            return f64::INFINITY;
        }
        let v = stopping_speed(room.max(0.0), a_max, dt);
        if v.is_nan() {
            f64::INFINITY
        } else {
            v
        }
    };
    let v_up = v_max.min(stoppable(u - q1));
    let v_down = v_max.min(stoppable(q1 - l));
    let (v_lo, v_hi) = (q1 - v_down * dt, q1 + v_up * dt);

    // Joint limits first, then the acceleration box.
    let (mut lo, mut hi) = (a_lo.max(l), a_hi.min(u));
    let (mut lo_motion, mut hi_motion) = (a_lo > l, a_hi < u);
    if lo > hi {
        // The acceleration box lies beyond a limit: the nearest limit.
        let x = if a_hi < l { l } else { u };
        (lo, hi) = (x, x);
        (lo_motion, hi_motion) = (true, true);
    }
    // Then the velocity box, or braking towards it.
    if v_lo > hi {
        (lo, lo_motion, hi_motion) = (hi, true, true);
    } else if v_hi < lo {
        (hi, lo_motion, hi_motion) = (lo, true, true);
    } else {
        if v_lo > lo {
            (lo, lo_motion) = (v_lo, true);
        }
        if v_hi < hi {
            (hi, hi_motion) = (v_hi, true);
        }
    }
    (lo, hi, lo_motion, hi_motion)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn state<'a>(
        q1: &'a [f64],
        q2: &'a [f64],
        dt: f64,
        limits: &'a [[f64; 2]; 2],
    ) -> MotionState<'a> {
        MotionState {
            q1,
            q2,
            previous_dt: 0.01,
            dt,
            lower: &limits[0],
            upper: &limits[1],
            velocity: &[1.0, 1.0],
            acceleration: &[10.0, f64::INFINITY],
        }
    }

    const LIMITS: [[f64; 2]; 2] = [[-3.0, -3.0], [3.0, 3.0]];

    #[test]
    fn at_rest_the_box_is_the_velocity_box_within_the_acceleration_reach() {
        let b = MotionBox::new(&state(&[0.0, 0.0], &[0.0, 0.0], 0.01, &LIMITS));
        // ā dt² = 1e-3 is tighter than v̄ dt = 1e-2 for joint 0; joint 1 has no ā.
        assert!((b.lower[0] + 1e-3).abs() < 1e-15 && (b.upper[0] - 1e-3).abs() < 1e-15);
        assert_eq!((b.lower[1], b.upper[1]), (-0.01, 0.01));
        assert_eq!((b.lower_is_motion, b.upper_is_motion), (0b11, 0b11));
    }

    #[test]
    fn moving_faster_than_the_limit_brakes_at_full_deceleration() {
        // v₁ = 2 rad/s against v̄ = 1: the velocity box is out of the acceleration box's reach.
        let b = MotionBox::new(&state(&[0.02, 0.0], &[0.0, 0.0], 0.01, &LIMITS));
        let expected = 0.02 + 2.0 * 0.01 - 10.0 * 1e-4;
        assert!((b.lower[0] - expected).abs() < 1e-15 && b.lower[0] == b.upper[0]);
        assert_eq!(b.limited(&[expected, 0.0]), 0b01);
    }

    #[test]
    fn a_joint_near_its_limit_may_only_move_as_fast_as_it_can_stop() {
        // 5 mm from the limit at 0.3 rad/s: it can still stop at ā = 10 rad/s² from about
        // 0.27 rad/s (in ticks of 10 ms), so that is the fastest it may go on (braking already).
        let limits = [[-3.0, -3.0], [0.1, 3.0]];
        let b = MotionBox::new(&state(&[0.095, 0.0], &[0.092, 0.0], 0.01, &limits));
        let cap = 0.095 + stopping_speed(0.005, 10.0, 0.01) * 0.01;
        assert!((braking_speed(0.005, 10.0, 0.01) - 0.270_156_211_871_642_4).abs() < 1e-12);
        assert!((b.upper[0] - cap).abs() < 1e-12, "{b:?}");
        assert!(
            b.lower[0] < b.upper[0] && b.upper[0] < 0.099,
            "it brakes: {b:?}"
        );
        assert_eq!(b.limited(&[b.upper[0], 0.0]), 0b01);
        let b = MotionBox::new(&state(&[0.1, 0.0], &[0.1, 0.0], 0.01, &limits));
        assert_eq!(b.upper[0], 0.1, "at the limit: no room");
    }

    #[test]
    fn a_time_step_longer_than_the_last_scales_the_prediction() {
        // v₁ = 0.5 rad/s over dt₁ = 0.01; at dt = 0.02 the prediction is q₁ + 0.01.
        let mut s = state(&[0.005, 0.0], &[0.0, 0.0], 0.02, &LIMITS);
        s.acceleration = &[1.0, 1.0];
        let b = MotionBox::new(&s);
        let reach = 1.0 * 0.02 * 0.02;
        assert!((b.lower[0] - (0.015 - reach)).abs() < 1e-15);
        assert!((b.upper[0] - (0.015 + reach)).abs() < 1e-15);
    }

    #[test]
    fn towards_a_far_target_a_joint_goes_only_as_fast_as_it_can_stop_there() {
        let limits = [[-3.0, -3.0], [3.0, 3.0]];
        let mut s = state(&[0.0, 0.0], &[-0.000995, 0.0], 0.001, &limits);
        s.previous_dt = 0.001;
        s.velocity = &[10.0, 10.0];
        s.acceleration = &[10.0, 10.0];
        let b = MotionBox::new(&s);
        // 0.995 rad/s, 0.05 rad from a resting target: it may go on at about 0.995 rad/s, from
        // which it can just brake (√(2·10·0.05) = 1, less the discrete tick).
        let t = b.towards(&[0.0, 0.0], &[0.05, 0.0], &[0.0, 0.0], 0.001, &[10.0, 10.0]);
        let w = braking_speed(0.05, 10.0, 0.001);
        assert!((t.upper[0] - w * 0.001).abs() < 1e-15, "{t:?}");
        assert!(t.upper_is_motion & 1 != 0);
        // A target within one tick's reach is not capped (here in a box of the joint limits).
        let b = MotionBox::joint_limits(&limits[0], &limits[1]);
        let near = b.towards(
            &[0.0, 0.0],
            &[0.00001, 0.0],
            &[0.0, 0.0],
            0.001,
            &[10.0, 10.0],
        );
        assert_eq!(near, b);
        // Nor is one a rounding error away (no cancellation in the braking speed).
        let tiny = b.towards(
            &[0.3, 0.0],
            &[0.3 + 1e-16, 0.0],
            &[0.0, 0.0],
            0.001,
            &[10.0, 10.0],
        );
        assert_eq!(tiny, b);
        // Following a moving target exactly is not capped.
        let follow = b.towards(
            &[0.0, 0.0],
            &[0.001, 0.0],
            &[1.0, 0.0],
            0.001,
            &[10.0, 10.0],
        );
        assert!(follow.contains(&[0.001, 0.0]));
    }

    /// Where a joint moving at `w` stops, braking by `a·dt` per tick after this tick's move.
    fn stopping_distance(w: f64, a: f64, dt: f64) -> f64 {
        let (mut v, mut d) = (w, w * dt);
        while v > 0.0 {
            v = (v - a * dt).max(0.0);
            d += v * dt;
        }
        d
    }

    #[test]
    fn the_stopping_speed_stops_exactly_at_the_limit() {
        for (distance, a, dt) in [
            (0.005, 10.0, 0.01),
            (1e-6, 15.0, 0.001),
            (0.3, 8.0, 0.001),
            (0.0123, 20.0, 1.0 / 30.0),
            (0.0, 10.0, 0.01),
        ] {
            let w = stopping_speed(distance, a, dt);
            let d = stopping_distance(w, a, dt);
            let closed = distance_to_stop(w, a, dt);
            assert!(
                (closed - d).abs() <= 1e-12 * d.max(1e-12),
                "{distance} {a} {dt}: closed form {closed}, simulated {d}"
            );
            assert!(
                d <= distance * (1.0 + 1e-12) + 1e-15,
                "{distance} {a} {dt}: {d}"
            );
            if distance > 0.0 {
                let faster = stopping_distance(w * (1.0 + 1e-6) + 1e-12, a, dt);
                assert!(
                    faster > distance,
                    "{distance} {a} {dt}: {w} is not the fastest"
                );
            }
        }
    }

    /// At or above the distance to stop, and not far above it (by at most an eighth of a tick's
    /// braking step times the tick).
    #[test]
    fn the_free_room_is_just_above_the_distance_to_stop() {
        let mut state = 0x2545_f491_4f6c_dd1d_u64;
        let mut next = move || {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1);
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        for _ in 0..100_000 {
            let (w, a, dt) = (4.0 * next(), 0.1 + 30.0 * next(), 1e-4 + 0.1 * next());
            let (room, stop) = (free_room(w, a, dt), distance_to_stop(w, a, dt));
            assert!(room >= stop * (1.0 + 1e-9), "{w} {a} {dt}: {room} < {stop}");
            // The real number of ticks is within half a tick of the whole: `ā·dt²/8` at most.
            let gap = dt * a * dt / 8.0;
            assert!(
                room <= (stop + gap) * (1.0 + 2e-9),
                "{w} {a} {dt}: {room} ≫ {stop}"
            );
        }
        assert_eq!(free_room(1.0, f64::INFINITY, 0.01), f64::NEG_INFINITY);
    }

    #[test]
    fn the_box_is_never_empty_and_never_leaves_the_limits() {
        let mut x = 0x1234_5678_u64;
        let mut next = || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            (x >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        for _ in 0..10_000 {
            let (q1, q2) = ([next() * 4.0, next()], [next() * 4.0, next()]);
            let limits = [[-3.0, -1.0], [3.0, 1.0 + next().abs()]];
            let s = MotionState {
                q1: &q1,
                q2: &q2,
                previous_dt: 0.001 + next().abs() * 0.1,
                dt: 0.001 + next().abs() * 0.1,
                lower: &limits[0],
                upper: &limits[1],
                velocity: &[next().abs() * 3.0, f64::INFINITY],
                acceleration: &[next().abs() * 30.0, f64::INFINITY],
            };
            let b = MotionBox::new(&s);
            for (j, (l, u)) in limits[0].iter().zip(&limits[1]).enumerate() {
                let (lo, hi) = (b.lower[j], b.upper[j]);
                assert!(lo <= hi, "{s:?}: empty box for joint {j}");
                assert!(lo >= *l && hi <= *u, "{s:?}");
                assert!(lo.is_finite() && hi.is_finite(), "{s:?}");
            }
        }
    }
}
