//! Robot setup from a URDF (`rangedik robot init`): the collision geometry of each rigid group
//! of links (links moved by the same joints), a capsule fitted to it
//! ([`rangedik_core::capsule_fit`]), the self-collision pairs to skip found by sampling as
//! MoveIt's Setup Assistant does (adjacent, always in collision, never within `min_distance`,
//! in collision at q0), a start configuration, and a robot config that `serve` and `track` take
//! as it is, with a comment on each choice.

pub mod check;
pub mod geometry;
pub mod init;
pub mod srdf;

use thiserror::Error;

/// Why a robot cannot be set up. Each names the file or the element at fault.
#[derive(Debug, Error)]
pub enum SetupError {
    /// The URDF cannot be read or parsed.
    #[error("{file}: {why}")]
    Urdf {
        /// The file.
        file: String,
        /// What is wrong.
        why: String,
    },
    /// A link's collision geometry is unusable.
    #[error("link {link}: {what}")]
    Geometry {
        /// The link.
        link: String,
        /// What is wrong.
        what: String,
    },
    /// A base or tip link is unknown, or no chain can be built.
    #[error("{0}")]
    Chain(String),
    /// The output cannot be written.
    #[error("{file}: {why}")]
    Output {
        /// The file.
        file: String,
        /// What is wrong.
        why: String,
    },
}
