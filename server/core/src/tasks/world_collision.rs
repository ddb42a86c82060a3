//! Collision avoidance with the world: per moving robot capsule × obstacle, the signed distance
//! `χ = d(capsule, obstacle)` as a range goal `[min_distance, ∞)` (Swamp), like self-collision
//! but against [`crate::world`]'s obstacles. By the envelope theorem
//! `∂χ/∂q = nᵀ J_p`, with `p` the witness point on the capsule's axis and `n` the unit normal
//! from the obstacle to the robot. Pairs whose bounding spheres are beyond the Swamp's flat
//! region are not measured.

use nalgebra::Isometry3;

use super::self_collision::{add_point_gradient, Capsule, PlacedCapsule};
use super::{weighted_jet, Terms};
use crate::kinematics::KinematicState;
use crate::losses::Goal;
use crate::model::{RobotModel, MAX_DOF};
use crate::settings::{TaskKind, TaskSettings};
use crate::world::{PlacedObstacle, World};

/// The closest robot–world pair at a configuration.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Closest {
    /// Surface distance (m; negative when they overlap).
    pub distance: f64,
    /// Index of the robot capsule (into [`WorldCollision::capsules`]).
    pub capsule: usize,
    /// Index of the obstacle (in the world's order).
    pub obstacle: usize,
}

/// A robot's world-collision tasks: its moving capsules, the obstacles placed in its base
/// frame, and the smallest allowed distance.
#[derive(Clone, Debug, PartialEq)]
pub struct WorldCollision {
    /// The robot's capsules on links that some joint moves (a capsule fixed to the base cannot
    /// get away from anything).
    pub capsules: Vec<Capsule>,
    /// The robot base's pose in the world frame.
    pub base: Isometry3<f64>,
    /// The obstacles in the base frame.
    pub obstacles: Vec<PlacedObstacle>,
    /// Smallest allowed surface distance (m).
    pub min_distance: f64,
    placed: Vec<PlacedCapsule>,
}

impl WorldCollision {
    /// No obstacles yet, for a robot with these capsules whose base is at `base` in the world.
    pub fn new(model: &RobotModel, capsules: &[Capsule], base: Isometry3<f64>) -> Self {
        let capsules: Vec<Capsule> = capsules
            .iter()
            .filter(|c| model.links[c.link].movers != 0)
            .copied()
            .collect();
        Self {
            placed: Vec::with_capacity(capsules.len()),
            capsules,
            base,
            obstacles: Vec::new(),
            min_distance: World::default().min_distance,
        }
    }

    /// Takes the world's obstacles (placed in the base frame) and its `min_distance`. Allocates
    /// only when the world holds more obstacles than ever before.
    pub fn set_world(&mut self, world: &World) {
        world.place(&self.base, &mut self.obstacles);
        self.min_distance = world.min_distance;
    }

    fn place(&mut self, kin: &KinematicState) {
        self.placed.clear();
        self.placed
            .extend(self.capsules.iter().map(|c| c.place(kin)));
    }

    /// Adds every capsule × obstacle task at the configuration `kin` holds: `w f(d)`, and as
    /// asked `w f'(d) ∇d` and `w f''⁺(d) ∇d ∇dᵀ`.
    pub fn add_terms(
        &mut self,
        terms: &mut Terms,
        kin: &KinematicState,
        model: &RobotModel,
        settings: &TaskSettings,
    ) {
        let kind = TaskKind::WorldCollision;
        let (weight, loss) = (settings.weights[kind], &settings.losses[kind]);
        if weight == 0.0 || self.obstacles.is_empty() || self.capsules.is_empty() {
            return;
        }
        self.place(kin);
        let goal = Goal::Range(self.min_distance, f64::INFINITY);
        // Beyond the one-sided wall region the Swamp is exactly −1 with zero slope.
        let flat_beyond = self.min_distance + loss.one_sided_width;
        let n = terms.dof();
        // One sphere around the whole arm: an obstacle beyond it is flat for every capsule.
        let arm = PlacedCapsule::enclosing(&self.placed);
        let capsules = self.placed.len() as f64;
        for obstacle in &self.obstacles {
            if obstacle.distance_lower_bound(&arm) > flat_beyond {
                terms.add_value(kind, -weight * capsules);
                continue;
            }
            for (c, placed) in self.placed.iter().enumerate() {
                if obstacle.distance_lower_bound(placed) > flat_beyond {
                    terms.add_value(kind, -weight);
                    continue;
                }
                let d = obstacle.distance(placed);
                let (f, df, d2f) = weighted_jet(&goal, d.distance, weight, loss);
                terms.add_value(kind, f);
                // A distance's second derivatives: the points' (the reach) and the normal's
                // turning (the reach² over the gap between the segments).
                let gap = d.distance.max(0.0) + 0.01;
                terms.add_neglected(df, terms.reach() * (1.0 + terms.reach() / gap));
                if terms.wants_gradient() && df != 0.0 {
                    let mut dd = [0.0; MAX_DOF];
                    let link = self.capsules[c].link;
                    add_point_gradient(kin, model, link, &d.point, &d.normal, 1.0, &mut dd[..n]);
                    terms.add_gradient(df, &dd);
                    terms.add_curvature(d2f, &dd);
                    terms.add_row(kind, &goal, d.distance, (f, df, d2f), &dd);
                }
            }
        }
    }

    /// The closest capsule–obstacle pair at the configuration `kin` holds; `None` without
    /// obstacles. The pair with the smallest bounding-sphere bound is measured first; after it,
    /// only pairs whose bound is below the best distance so far.
    pub fn closest(&mut self, kin: &KinematicState) -> Option<Closest> {
        if self.obstacles.is_empty() || self.capsules.is_empty() {
            return None;
        }
        self.place(kin);
        let mut first = (f64::INFINITY, 0, 0);
        for (o, obstacle) in self.obstacles.iter().enumerate() {
            for (c, placed) in self.placed.iter().enumerate() {
                let bound = obstacle.distance_lower_bound(placed);
                if bound < first.0 {
                    first = (bound, c, o);
                }
            }
        }
        let (_, c0, o0) = first;
        let mut best = Closest {
            distance: self.obstacles[o0].distance(&self.placed[c0]).distance,
            capsule: c0,
            obstacle: o0,
        };
        let arm = PlacedCapsule::enclosing(&self.placed);
        for (o, obstacle) in self.obstacles.iter().enumerate() {
            if obstacle.distance_lower_bound(&arm) >= best.distance {
                continue;
            }
            for (c, placed) in self.placed.iter().enumerate() {
                if (c, o) == (c0, o0) || obstacle.distance_lower_bound(placed) >= best.distance {
                    continue;
                }
                let distance = obstacle.distance(placed).distance;
                if distance < best.distance {
                    best = Closest {
                        distance,
                        capsule: c,
                        obstacle: o,
                    };
                }
            }
        }
        Some(best)
    }
}
