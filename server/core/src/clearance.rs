//! The distance limits: the exact capsule distances that every answer keeps, as the joint limits
//! and the motion box are kept. A checked self-collision pair stays at least
//! `self_collision.min_distance` apart and every moving capsule at least the world's
//! `min_distance` from every obstacle; a pair already closer than its limit (an obstacle moved
//! into the arm, a raised limit) is never brought closer (its *floor* is its distance at the
//! last answer).
//!
//! This module measures: at one configuration, the smallest self and world distances and whether
//! every pair is above its floor ([`Clearance::measure`]), and the pairs near enough to matter
//! with their distance gradients `∂d/∂q` ([`Clearance::rows`], the rows of the solver's
//! linearised limit). Pairs are pruned by bounding spheres against what is asked (a lower bound
//! above both the floor and the best distance so far skips the exact distance), so a robot with
//! nothing near pays a few sphere tests per pair.

use super::kinematics::KinematicState;
use super::model::{Motion, RobotModel, MAX_DOF};
use super::tasks::self_collision::{
    add_distance_gradient, add_point_gradient, placed_distance, Nearest, PlacedCapsule,
    SelfCollision,
};
use super::tasks::world_collision::WorldCollision;
use super::world::MAX_OBSTACLES;

/// One checked pair: a self-collision pair (its index) or a moving capsule and an obstacle.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Pair {
    /// Index into [`SelfCollision::pairs`].
    Own(usize),
    /// Index into [`WorldCollision::capsules`] and into its obstacles.
    World {
        /// The robot capsule.
        capsule: usize,
        /// The obstacle.
        obstacle: usize,
    },
}

/// A pair below its limit, and its distance there (its floor from then on).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Below {
    /// The pair.
    pub pair: Pair,
    /// Its distance (m).
    pub distance: f64,
}

/// What [`Clearance::measure`] found at one configuration.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Measure {
    /// The smallest distance of a checked self-collision pair (∞ with none).
    pub own: f64,
    /// The smallest capsule–obstacle distance (∞ without obstacles).
    pub world: f64,
    /// Whether every pair is at or above its floor.
    pub holds: bool,
}

/// A pair near enough to matter: its distance and `∂d/∂q` at the configuration of the rows.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Row {
    /// The pair.
    pub pair: Pair,
    /// Its distance (m).
    pub distance: f64,
    /// Its limit (the `min_distance` of its kind).
    pub limit: f64,
    /// `∂d/∂q` (the first `dof` entries).
    pub gradient: [f64; MAX_DOF],
}

/// What [`Clearance::measure`] may take from an evaluation's self-collision capsules.
#[derive(Clone, Copy, Debug)]
pub enum Placed<'a> {
    /// Nothing: every capsule is placed.
    Nothing,
    /// The capsules placed at the measured configuration, with the pair distances computed
    /// there (NaN where not).
    Here(&'a [PlacedCapsule], &'a [f64]),
    /// An evaluation near the measured configuration ([`Near`]).
    Near(Near),
}

/// What an evaluation near the measured configuration found nearest, and a bound on how far
/// any capsule point is from where it was there ([`sweep`]): if every other pair's bound there,
/// less twice that, is at or above both the limit and the nearest pair's distance here, that
/// pair alone is measured.
#[derive(Clone, Copy, Debug)]
pub struct Near {
    /// The nearest pair there.
    pub nearest: Nearest,
    /// How far a capsule point can have moved since (m).
    pub sweep: f64,
}

/// Per joint variable, a bound on how fast any point of a self-collision capsule moves per unit
/// of the joint, at any configuration: for a revolute joint, on a point's distance from the
/// joint's axis point (the origin of its joint frame) — the chain's offsets between them
/// (`Σ |t_k|`, with each prismatic joint's travel) plus the farther of the segment's ends from
/// its link's origin; for a prismatic joint, 1; 0 for a joint that moves no capsule. `∞` where
/// a prismatic joint between has no limit.
pub fn sweep_reach(model: &RobotModel, own: &SelfCollision) -> [f64; MAX_DOF] {
    let mut reach = [0.0_f64; MAX_DOF];
    for capsule in &own.capsules {
        let end = capsule.start.coords.norm().max(capsule.end.coords.norm());
        // Up from the capsule's link: the offsets passed so far.
        let mut offsets = 0.0;
        let mut link = Some(capsule.link);
        while let Some(k) = link {
            let l = &model.links[k];
            let prismatic = matches!(l.motion, Motion::Prismatic(_));
            if let Some(j) = l.var {
                reach[j] = reach[j].max(if prismatic { 1.0 } else { offsets + end });
                if prismatic {
                    offsets += model.vars[j].lower.abs().max(model.vars[j].upper.abs());
                }
            }
            offsets += l.origin.translation.vector.norm();
            link = l.parent;
        }
    }
    reach
}

/// A bound on how far any capsule point moves on the straight joint path from `from` to `to`:
/// `Σ_j |Δq_j| reach_j` ([`sweep_reach`]: a point's speed is at most `Σ_j |q̇_j| reach_j` at
/// every configuration of the path).
pub fn sweep(reach: &[f64; MAX_DOF], from: &[f64], to: &[f64]) -> f64 {
    let mut total = 0.0;
    for j in 0..to.len() {
        total += (to[j] - from[j]).abs() * reach[j];
    }
    total
}

/// A pair's floor: its limit, or its distance when it was below it (in `floors`) if smaller.
fn floor_of(floors: &[Below], pair: Pair, limit: f64) -> f64 {
    floors
        .iter()
        .find(|b| b.pair == pair)
        .map_or(limit, |b| b.distance.min(limit))
}

/// Scratch of the distance limits (placed capsules, the pairs below their limit, the rows),
/// allocated once for a robot.
#[derive(Clone, Debug, Default)]
pub struct Clearance {
    own: Vec<PlacedCapsule>,
    world: Vec<PlacedCapsule>,
    /// The pairs below their limit at the last configuration measured.
    below: Vec<Below>,
    /// The rows of the last [`Clearance::rows`].
    rows: Vec<Row>,
}

impl Clearance {
    /// Scratch for these tasks, with room for every pair of the fullest world (so that no tick
    /// allocates).
    pub fn new(own: &SelfCollision, world: &WorldCollision) -> Self {
        let pairs = Self::most_pairs(own, world);
        Self {
            own: Vec::with_capacity(own.capsules.len()),
            world: Vec::with_capacity(world.capsules.len()),
            below: Vec::with_capacity(pairs),
            rows: Vec::with_capacity(pairs),
        }
    }

    /// How many pairs there can be: every checked self pair, every moving capsule with each of
    /// [`MAX_OBSTACLES`] obstacles.
    pub fn most_pairs(own: &SelfCollision, world: &WorldCollision) -> usize {
        own.pairs.len() + world.capsules.len() * MAX_OBSTACLES
    }

    /// Whether there is anything to keep apart.
    pub fn applies(own: &SelfCollision, world: &WorldCollision) -> bool {
        !own.pairs.is_empty() || (!world.obstacles.is_empty() && !world.capsules.is_empty())
    }

    /// The pairs below their limit at the last [`Clearance::measure`].
    pub fn below(&self) -> &[Below] {
        &self.below
    }

    /// The rows of the last [`Clearance::rows`].
    pub fn row_list(&self) -> &[Row] {
        &self.rows
    }

    /// Places the capsules at the configuration `kin` holds: the self-collision ones (copied
    /// from `placed` when the caller has them there already), and the world ones only when
    /// there are obstacles to measure them against.
    fn place(
        &mut self,
        kin: &KinematicState,
        own: &SelfCollision,
        world: &WorldCollision,
        placed: Option<&[PlacedCapsule]>,
    ) {
        match placed {
            Some(placed) => {
                self.own.clear();
                self.own.extend_from_slice(placed);
            }
            None => own.place(kin, &mut self.own),
        }
        self.place_world(kin, world);
    }

    /// Places the world's capsules at the configuration `kin` holds, when there are obstacles
    /// to measure them against.
    fn place_world(&mut self, kin: &KinematicState, world: &WorldCollision) {
        self.world.clear();
        if !world.obstacles.is_empty() {
            self.world
                .extend(world.capsules.iter().map(|c| c.place(kin)));
        }
    }

    /// At the configuration `kin` holds: the smallest self and world distances, and whether
    /// every pair keeps its floor — its limit, or for a pair in `floors` (pairs that were below
    /// their limit) the smaller of that and its distance there. The pairs below their limit
    /// here are kept for [`Clearance::below`]. `placed`: what the caller has of the
    /// self-collision capsules, here or near here. `first`: a self pair to measure before the
    /// others (the closest near here: with the smallest distance found first, the bounding
    /// spheres rule out more of the rest; the result does not depend on it).
    ///
    /// Measured on [`Placed::Near`]'s nearest pair alone, the self-collision capsules are not
    /// placed here unless a floor is broken (then every one is, for the correction's
    /// [`Clearance::moved_since_measure`], which is asked only then).
    pub fn measure(
        &mut self,
        kin: &KinematicState,
        own: &SelfCollision,
        world: &WorldCollision,
        floors: &[Below],
        placed: Placed,
        first: Option<usize>,
    ) -> Measure {
        let (placed, known) = match placed {
            Placed::Nothing => (None, None),
            Placed::Here(placed, distances) => (Some(placed), Some(distances)),
            Placed::Near(near) => {
                if let Some(m) = self.measure_nearest(kin, own, world, floors, &near) {
                    return m;
                }
                (None, None)
            }
        };
        self.place(kin, own, world, placed);
        let known_distance = |i: usize| known.map_or(f64::NAN, |d| d[i]);
        self.below.clear();
        let mut m = Measure {
            own: f64::INFINITY,
            world: f64::INFINITY,
            holds: true,
        };
        let limit = own.min_distance;
        let first = first.filter(|&i| i < own.pairs.len());
        let order = first
            .into_iter()
            .chain((0..own.pairs.len()).filter(|&i| Some(i) != first));
        for i in order {
            let (a, b) = own.pairs[i];
            let (pa, pb) = (&self.own[a], &self.own[b]);
            let bound = pa.distance_lower_bound(pb);
            // A floor is at most the limit: a bound at or above both says nothing new.
            if bound >= limit && bound >= m.own {
                continue;
            }
            let d = match known_distance(i) {
                d if d.is_nan() => placed_distance(pa, pb).distance,
                d => d,
            };
            m.own = m.own.min(d);
            if d < limit {
                let pair = Pair::Own(i);
                m.holds &= d >= floor_of(floors, pair, limit);
                self.below.push(Below { pair, distance: d });
            }
        }
        self.measure_world(world, floors, m)
    }

    /// [`Clearance::measure`] on the pair nearest at a configuration near here alone, if the
    /// others' bounds there, less twice `sweep`, rule every one of them out; `None` if not.
    pub(crate) fn measure_nearest(
        &mut self,
        kin: &KinematicState,
        own: &SelfCollision,
        world: &WorldCollision,
        floors: &[Below],
        near: &Near,
    ) -> Option<Measure> {
        let Near { nearest, sweep } = *near;
        let (a, b) = *own.pairs.get(nearest.pair)?;
        let limit = own.min_distance;
        let others = nearest.others - 2.0 * sweep;
        if others.is_nan() || others < limit {
            return None;
        }
        let (pa, pb) = (own.capsules[a].place(kin), own.capsules[b].place(kin));
        let d = placed_distance(&pa, &pb).distance;
        if d.is_nan() || others < d {
            return None;
        }
        self.place_world(kin, world);
        self.below.clear();
        let pair = Pair::Own(nearest.pair);
        let mut m = Measure {
            own: d,
            world: f64::INFINITY,
            holds: true,
        };
        if d < limit {
            m.holds = d >= floor_of(floors, pair, limit);
            self.below.push(Below { pair, distance: d });
        }
        let m = self.measure_world(world, floors, m);
        if !m.holds {
            own.place(kin, &mut self.own);
        }
        Some(m)
    }

    /// The world's pairs into `m` (their distances, floors and pairs below their limit).
    fn measure_world(
        &mut self,
        world: &WorldCollision,
        floors: &[Below],
        mut m: Measure,
    ) -> Measure {
        if world.obstacles.is_empty() || self.world.is_empty() {
            return m;
        }
        let limit = world.min_distance;
        let arm = PlacedCapsule::enclosing(&self.world);
        for (o, obstacle) in world.obstacles.iter().enumerate() {
            let bound = obstacle.distance_lower_bound(&arm);
            if bound >= limit && bound >= m.world {
                continue;
            }
            for (c, placed) in self.world.iter().enumerate() {
                let bound = obstacle.distance_lower_bound(placed);
                if bound >= limit && bound >= m.world {
                    continue;
                }
                let d = obstacle.distance(placed).distance;
                m.world = m.world.min(d);
                if d < limit {
                    let pair = Pair::World {
                        capsule: c,
                        obstacle: o,
                    };
                    m.holds &= d >= floor_of(floors, pair, limit);
                    self.below.push(Below { pair, distance: d });
                }
            }
        }
        m
    }

    /// At the configuration `kin` holds, every pair closer than its limit plus `reach`, with its
    /// distance gradient, into [`Clearance::row_list`] (closest to its limit first): the pairs a
    /// move of at most `reach` (of any capsule point) could bring below their limit.
    pub fn rows(
        &mut self,
        kin: &KinematicState,
        model: &RobotModel,
        own: &SelfCollision,
        world: &WorldCollision,
        reach: f64,
    ) {
        self.place(kin, own, world, None);
        self.rows.clear();
        let n = model.dof();
        let limit = own.min_distance;
        for (i, &(a, b)) in own.pairs.iter().enumerate() {
            let (pa, pb) = (&self.own[a], &self.own[b]);
            if pa.distance_lower_bound(pb) >= limit + reach {
                continue;
            }
            let d = placed_distance(pa, pb);
            if d.distance >= limit + reach {
                continue;
            }
            let mut gradient = [0.0; MAX_DOF];
            let (ca, cb) = (&own.capsules[a], &own.capsules[b]);
            add_distance_gradient(kin, model, ca, cb, &d, 1.0, &mut gradient[..n]);
            self.rows.push(Row {
                pair: Pair::Own(i),
                distance: d.distance,
                limit,
                gradient,
            });
        }
        let limit = world.min_distance;
        for (o, obstacle) in world.obstacles.iter().enumerate() {
            for (c, placed) in self.world.iter().enumerate() {
                if obstacle.distance_lower_bound(placed) >= limit + reach {
                    continue;
                }
                let d = obstacle.distance(placed);
                if d.distance >= limit + reach {
                    continue;
                }
                let mut gradient = [0.0; MAX_DOF];
                let link = world.capsules[c].link;
                add_point_gradient(
                    kin,
                    model,
                    link,
                    &d.point,
                    &d.normal,
                    1.0,
                    &mut gradient[..n],
                );
                self.rows.push(Row {
                    pair: Pair::World {
                        capsule: c,
                        obstacle: o,
                    },
                    distance: d.distance,
                    limit,
                    gradient,
                });
            }
        }
        // Closest to its limit first (a QP that takes only so many rows takes these).
        self.rows
            .sort_unstable_by(|a, b| (a.distance - a.limit).total_cmp(&(b.distance - b.limit)));
    }

    /// The largest distance any capsule end point moves from the last [`Clearance::measure`]'s
    /// configuration to the one `kin` holds (a bound on how far any point of a capsule moves:
    /// each is an affine combination of its ends).
    pub fn moved_since_measure(&self, kin: &KinematicState, own: &SelfCollision) -> f64 {
        own.capsules
            .iter()
            .zip(&self.own)
            .map(|(c, before)| {
                let now = c.place(kin);
                (now.start - before.start)
                    .norm()
                    .max((now.end - before.end).norm())
            })
            .fold(0.0, f64::max)
    }
}
