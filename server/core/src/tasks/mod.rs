//! Task functions of §IV-C, one file per kind. Each returns its value `χ(q)` with its analytic
//! gradient; the objective composes them with a loss (§IV-B) and a weight.

pub mod look_at;
pub mod manipulability;
pub mod pose;
pub mod self_collision;
pub mod smoothness;
