//! `rangedik robot init`: a robot config from a URDF.
//!
//! 1. The chains: from the base (the URDF's root unless given) to each tip (given, or the leaf
//!    with the most movable joints on its way from the base).
//! 2. The geometry: each link's collision geometry ([`crate::geometry`]); links moved by the
//!    same joints form one rigid group, whose points are moved into the frame of its link
//!    nearest the base, and one capsule is fitted to them, or two where their volumes add up to
//!    at most 0.7 of the one's, each holding the hull of every geometry element on its side of
//!    a cut ([`fit_capsules`]). A pair of groups is as close as their closest two capsules.
//! 3. The pairs: every two groups but adjacent ones (the config's own rule: no capsule-carrying
//!    link between them on the tree) are candidates. Over `samples` random configurations
//!    (uniform within the limits, continuous joints in [−π, π], a fixed seed) a pair in
//!    closer than `min_distance` in more than 95 % of them is skipped as *always* (MoveIt's
//!    threshold, on the distance the solver's hard limit keeps rather than on contact), and one
//!    never closer than `min_distance` as *never*.
//! 4. q0: MoveIt's rule (each joint at 0 if 0 is within its limits, else mid-range) if it keeps
//!    every checked pair `min_distance` apart, stays 5 % of each joint's range from its limits
//!    and has at least half the samples' median translational manipulability
//!    (`sqrt(det(J_v J_vᵀ))` of the first chain's tip); else the sample that does both
//!    with the largest translational manipulability; else the clearest sample, and the pairs closer than
//!    `min_distance` there are skipped as *default* (in collision at q0), loudly.
//! 5. Acceleration limits: a URDF has none; `5·v̄` (the velocity limit reached in 0.2 s), marked
//!    for review.

use std::fmt::Write as _;
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::time::Instant;

use nalgebra::{Isometry3, Point3};
use rangedik_core::capsule_fit::{fit_capsules, Cover};
use rangedik_core::kinematics::{Jacobian, KinematicState};
use rangedik_core::model::RobotModel;
use rangedik_core::tasks::self_collision::{placed_distance, Capsule};

use crate::geometry::{collision_points, moved, read_urdf, LinkPoints, Packages};
use crate::SetupError;

/// What `robot init` is asked for.
#[derive(Clone, Debug)]
pub struct InitOptions {
    /// The URDF file.
    pub urdf: PathBuf,
    /// Where the config goes (its `urdf` path is written relative to it where possible).
    pub out: PathBuf,
    /// The base link (default: the URDF's root).
    pub base: Option<String>,
    /// The tip links (default: the leaf with the most movable joints).
    pub tips: Vec<String>,
    /// `package://` lookup.
    pub packages: Packages,
    /// Random configurations for the pairs (default 10,000).
    pub samples: usize,
    /// The self-collision `min_distance` (m).
    pub min_distance: f64,
    /// An SRDF whose `<disable_collisions>` pairs are skipped too.
    pub srdf: Option<PathBuf>,
    /// Use a link's visual geometry where its collision geometry is missing or unreadable.
    pub visual_fallback: bool,
}

/// Why a pair is not checked.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Skip {
    /// Every pair of their links is disabled in the SRDF (its reasons).
    Srdf(String),
    /// Closer than `min_distance` in more than 95 % of the samples.
    Always,
    /// Never closer than `min_distance` in any sample.
    Never,
    /// Closer than `min_distance` at q0 (no clear q0 was found).
    Default,
}

impl Skip {
    fn reason(&self) -> String {
        match self {
            Self::Srdf(reasons) => format!("srdf: disabled there ({reasons})"),
            Self::Always => {
                "always: closer than min_distance in more than 95 % of the samples".into()
            }
            Self::Never => "never: never closer than min_distance in any sample".into(),
            Self::Default => {
                "default: closer than min_distance at q0 (no clear q0 found; REVIEW)".into()
            }
        }
    }
}

/// The capsules fitted to one rigid group of links (one, or two where that is much tighter),
/// and how well they fit.
#[derive(Clone, Debug)]
pub struct FittedGroup {
    /// The link whose frame they are in (the group's link nearest the base).
    pub link: String,
    /// The links whose geometry they hold.
    pub group: Vec<String>,
    /// The capsules, in `link`'s frame.
    pub cover: Cover,
    /// How many geometry points they hold.
    pub points: usize,
    /// Links whose visual geometry stands in for their collision geometry, with why.
    pub fallbacks: Vec<(String, String)>,
    /// The largest distance of a point outside them (m; ≤ 0 when all are inside).
    pub worst_outside: f64,
}

/// What `robot init` made.
#[derive(Clone, Debug)]
pub struct InitReport {
    /// The config text.
    pub toml: String,
    /// The capsules, per rigid group of links.
    pub groups: Vec<FittedGroup>,
    /// Checked pairs (link names).
    pub checked: Vec<(String, String)>,
    /// Skipped pairs beyond the adjacent ones, with why.
    pub skipped: Vec<(String, String, Skip)>,
    /// Adjacent pairs (not checked by the config's own rule).
    pub adjacent: usize,
    /// SRDF pairs that name a link without a capsule here, or two links of one capsule (they
    /// have nothing to disable).
    pub srdf_unused: usize,
    /// The start configuration.
    pub q0: Vec<f64>,
    /// The smallest distance of a checked pair at q0 (m; ∞ with none).
    pub q0_clearance: f64,
    /// How long it took (s).
    pub seconds: f64,
}

/// Builds the robot config (see the module doc); nothing is written.
pub fn init(options: &InitOptions) -> Result<InitReport, SetupError> {
    let start = Instant::now();
    let robot = read_urdf(&options.urdf)?;
    let (base, tips, model) = chains(options, &robot)?;
    let disabled = match &options.srdf {
        Some(path) => crate::srdf::disabled_pairs(path)?,
        None => Vec::new(),
    };

    let geometry = collision_points(
        &robot,
        &options.urdf,
        &options.packages,
        options.visual_fallback,
    )?;
    let mut groups = fit_groups(&model, &geometry)?;
    let group_links: Vec<usize> = groups
        .iter()
        .map(|g| model.link_index(&g.link).expect("a model link"))
        .collect();
    let (solver_capsules, members) = solver_capsules(&groups, &group_links);
    let (candidates, adjacent) = candidate_pairs(&model, &group_links);
    let (srdf, srdf_unused) = srdf_skips(&groups, &candidates, &disabled);
    let pairs = Pairs {
        model: &model,
        capsules: &solver_capsules,
        members: &members,
        candidates: &candidates,
    };
    let samples = pairs.sample(options.samples.max(1), options.min_distance);
    let mut skip = sampled_skips(&samples, &srdf, options.min_distance);
    let (q0, q0_rule) = pairs.choose_q0(&samples, &skip, options.min_distance);
    let mut kin = KinematicState::new(&model);
    kin.update(&model, &q0);
    let at_q0 = pairs.distances(&kin);
    for (s, d) in skip.iter_mut().zip(&at_q0) {
        if s.is_none() && *d < options.min_distance {
            *s = Some(Skip::Default);
        }
    }
    let q0_clearance = checked_minimum(&at_q0, &skip);

    let (checked, skipped) = named_pairs(&groups, &candidates, &skip);
    for g in &mut groups {
        g.group.sort();
    }
    let toml = write_toml(
        options,
        &Written {
            name: &robot.name,
            base: &base,
            tips: &tips,
            model: &model,
            q0: &q0,
            q0_rule,
            groups: &groups,
            skipped: &skipped,
            samples: samples.configurations.len(),
        },
    );
    Ok(InitReport {
        toml,
        groups,
        checked,
        skipped,
        adjacent,
        srdf_unused,
        q0,
        q0_clearance,
        seconds: start.elapsed().as_secs_f64(),
    })
}

/// The solver's capsules of the fitted groups (on the links `group_links`), and the range of
/// them each group holds.
fn solver_capsules(
    groups: &[FittedGroup],
    group_links: &[usize],
) -> (Vec<Capsule>, Vec<Range<usize>>) {
    let mut capsules = Vec::new();
    let mut members = Vec::new();
    for (g, &link) in groups.iter().zip(group_links) {
        let first = capsules.len();
        capsules.extend(g.cover.capsules.iter().map(|fit| Capsule {
            link,
            start: fit.start,
            end: fit.end,
            radius: fit.radius,
        }));
        members.push(first..capsules.len());
    }
    (capsules, members)
}

/// Per candidate pair, why it is skipped from what the samples found (`None`: checked, so
/// far): the SRDF's reasons (with a warning when the capsules come close where the meshes did
/// not), in collision in nearly every sample, or never within `min_distance`.
fn sampled_skips(
    samples: &Samples,
    srdf: &[Option<String>],
    min_distance: f64,
) -> Vec<Option<Skip>> {
    (0..srdf.len())
        .map(|k| {
            let share = samples.close[k] as f64 / samples.configurations.len() as f64;
            if let Some(reasons) = &srdf[k] {
                Some(Skip::Srdf(if share > 0.0 {
                    // The SRDF judged the meshes; the capsules are larger.
                    format!(
                        "{reasons}; REVIEW: the capsules come closer than min_distance in {:.1} % of the samples",
                        100.0 * share
                    )
                } else {
                    reasons.clone()
                }))
            } else if share > 0.95 {
                Some(Skip::Always)
            } else if samples.closest[k] >= min_distance {
                Some(Skip::Never)
            } else {
                None
            }
        })
        .collect()
}

/// The checked pairs and the skipped ones with why, by their groups' link names.
#[allow(clippy::type_complexity)]
fn named_pairs(
    groups: &[FittedGroup],
    candidates: &[(usize, usize)],
    skip: &[Option<Skip>],
) -> (Vec<(String, String)>, Vec<(String, String, Skip)>) {
    let name_of = |i: usize| groups[i].link.clone();
    let checked = candidates
        .iter()
        .zip(skip)
        .filter(|(_, s)| s.is_none())
        .map(|(&(i, j), _)| (name_of(i), name_of(j)))
        .collect();
    let skipped = candidates
        .iter()
        .zip(skip)
        .filter_map(|(&(i, j), s)| s.clone().map(|s| (name_of(i), name_of(j), s)))
        .collect();
    (checked, skipped)
}

/// The base, the tips and the model of their chains.
fn chains(
    options: &InitOptions,
    robot: &urdf_rs::Robot,
) -> Result<(String, Vec<String>, RobotModel), SetupError> {
    let file = options.urdf.display().to_string();
    let base = match &options.base {
        Some(b) => b.clone(),
        None => root_link(robot).ok_or_else(|| SetupError::Urdf {
            file: file.clone(),
            why: "no root link (every link is some joint's child)".into(),
        })?,
    };
    let tips = if options.tips.is_empty() {
        vec![default_tip(robot, &base)
            .ok_or_else(|| SetupError::Chain(format!("{file}: no movable joint below {base}")))?]
    } else {
        options.tips.clone()
    };
    let tip_refs: Vec<&str> = tips.iter().map(String::as_str).collect();
    let model = RobotModel::from_urdf(robot, &base, &tip_refs)
        .map_err(|e| SetupError::Chain(format!("{file}: {e}")))?;
    if model.dof() == 0 {
        return Err(SetupError::Chain(format!(
            "{file}: the chain has no movable joint"
        )));
    }
    Ok((base, tips, model))
}

/// Every two groups but adjacent ones (the config's own rule skips those: no capsule-carrying
/// link between them on the tree), and how many were adjacent.
fn candidate_pairs(model: &RobotModel, group_links: &[usize]) -> (Vec<(usize, usize)>, usize) {
    let mut candidates = Vec::new();
    let mut adjacent = 0;
    for i in 0..group_links.len() {
        for j in i + 1..group_links.len() {
            let (a, b) = (group_links[i], group_links[j]);
            if model.nearest_ancestor_among(a, b, group_links) {
                adjacent += 1;
            } else {
                candidates.push((i, j));
            }
        }
    }
    (candidates, adjacent)
}

/// Per candidate pair: the SRDF's reasons if it disables every pair of links of the two
/// groups (a group's other links may still touch); and how many SRDF pairs do nothing here.
fn srdf_skips(
    groups: &[FittedGroup],
    candidates: &[(usize, usize)],
    disabled: &[crate::srdf::DisabledPair],
) -> (Vec<Option<String>>, usize) {
    let skips = candidates
        .iter()
        .map(|&(i, j)| {
            let mut reasons: Vec<&str> = Vec::new();
            for a in &groups[i].group {
                for b in &groups[j].group {
                    let found = disabled.iter().find(|d| d.names(a, b))?;
                    if !reasons.contains(&found.reason.as_str()) {
                        reasons.push(&found.reason);
                    }
                }
            }
            Some(reasons.join(", "))
        })
        .collect();
    let group_of = |link: &str| {
        groups
            .iter()
            .position(|c| c.group.iter().any(|g| g == link))
    };
    let unused = disabled
        .iter()
        .filter(|d| match (group_of(&d.a), group_of(&d.b)) {
            (Some(x), Some(y)) => x == y,
            _ => true,
        })
        .count();
    (skips, unused)
}

/// The smallest distance among the pairs not skipped (∞ with none).
fn checked_minimum(distances: &[f64], skip: &[Option<Skip>]) -> f64 {
    distances
        .iter()
        .zip(skip)
        .filter(|(_, s)| s.is_none())
        .map(|(d, _)| *d)
        .fold(f64::INFINITY, f64::min)
}

/// The candidate pairs of a model's groups of capsules, for sampling.
struct Pairs<'a> {
    model: &'a RobotModel,
    capsules: &'a [Capsule],
    /// Each group's capsules.
    members: &'a [Range<usize>],
    /// Pairs of groups.
    candidates: &'a [(usize, usize)],
}

/// What the random configurations showed.
struct Samples {
    configurations: Vec<Vec<f64>>,
    /// Per candidate: in how many it was closer than `min_distance`.
    close: Vec<usize>,
    /// Per candidate: its smallest distance.
    closest: Vec<f64>,
}

impl Pairs<'_> {
    /// The distance of each candidate pair at the configuration `kin` holds: the smallest
    /// between their groups' capsules.
    fn distances(&self, kin: &KinematicState) -> Vec<f64> {
        let placed: Vec<_> = self.capsules.iter().map(|c| c.place(kin)).collect();
        self.candidates
            .iter()
            .map(|&(i, j)| {
                let mut d = f64::INFINITY;
                for a in self.members[i].clone() {
                    for b in self.members[j].clone() {
                        d = d.min(placed_distance(&placed[a], &placed[b]).distance);
                    }
                }
                d
            })
            .collect()
    }

    /// `count` configurations uniform within the limits (continuous joints in [−π, π]), from a
    /// fixed seed, and in how many each candidate came closer than `min_distance`, and its closest distance.
    fn sample(&self, count: usize, min_distance: f64) -> Samples {
        let model = self.model;
        let mut kin = KinematicState::new(model);
        let mut rng = 0x5EED_2026_u64;
        let mut close = vec![0usize; self.candidates.len()];
        let mut closest = vec![f64::INFINITY; self.candidates.len()];
        let mut configurations = Vec::with_capacity(count);
        for _ in 0..count {
            let q: Vec<f64> = model
                .vars
                .iter()
                .map(|v| {
                    let (lo, hi) = sampling_range(v.lower, v.upper);
                    lo + (hi - lo) * uniform(&mut rng)
                })
                .collect();
            kin.update(model, &q);
            let distances = self.distances(&kin);
            for (k, d) in distances.iter().enumerate() {
                if *d < min_distance {
                    close[k] += 1;
                }
                closest[k] = closest[k].min(*d);
            }
            configurations.push(q);
        }
        Samples {
            configurations,
            close,
            closest,
        }
    }

    /// A configuration's clearance over the pairs not skipped, its smallest margin to a limit
    /// (a fraction of the range) and the first chain's translational manipulability.
    fn score(&self, q: &[f64], skip: &[Option<Skip>]) -> (f64, f64, f64) {
        let model = self.model;
        let mut kin = KinematicState::new(model);
        let mut jacobian = Jacobian::zeros();
        kin.update(model, q);
        let clearance = checked_minimum(&self.distances(&kin), skip);
        let margin = q
            .iter()
            .zip(&model.vars)
            .map(|(x, v)| {
                let (lo, hi) = sampling_range(v.lower, v.upper);
                ((x - lo).min(hi - x)) / (hi - lo)
            })
            .fold(f64::INFINITY, f64::min);
        kin.jacobian(model, model.chains[0].ee_link, &mut jacobian);
        (clearance, margin, position_manipulability(&jacobian))
    }

    /// q0 by the module doc's rule, and the rule's words for the config.
    fn choose_q0(
        &self,
        samples: &Samples,
        skip: &[Option<Skip>],
        min_distance: f64,
    ) -> (Vec<f64>, &'static str) {
        let scores: Vec<(f64, f64, f64)> = samples
            .configurations
            .iter()
            .map(|q| self.score(q, skip))
            .collect();
        let mut manips: Vec<f64> = scores.iter().map(|s| s.2).collect();
        manips.sort_by(f64::total_cmp);
        let median = manips[manips.len() / 2];
        let moveit: Vec<f64> = self
            .model
            .vars
            .iter()
            .map(|v| {
                if (v.lower..=v.upper).contains(&0.0) {
                    0.0
                } else {
                    0.5 * (v.lower + v.upper)
                }
            })
            .collect();
        let (clearance, margin, manip) = self.score(&moveit, skip);
        if clearance >= min_distance && margin >= 0.05 && manip >= 0.5 * median {
            return (
                moveit,
                "each joint at 0 where 0 is within its limits, else mid-range (MoveIt's rule)",
            );
        }
        let pick = |keep: &dyn Fn(&(f64, f64, f64)) -> bool,
                    key: &dyn Fn(&(f64, f64, f64)) -> f64| {
            samples
                .configurations
                .iter()
                .zip(&scores)
                .filter(|(_, s)| keep(s))
                .max_by(|a, b| key(a.1).total_cmp(&key(b.1)))
                .map(|(q, _)| q.clone())
        };
        if let Some(q) = pick(&|s| s.0 >= min_distance && s.1 >= 0.05, &|s| s.2) {
            return (
                q,
                "the sample with the largest translational manipulability among those clear of \
                 every checked pair and 5 % of each range from its limits (MoveIt's rule was not)",
            );
        }
        (
            pick(&|_| true, &|s| s.0).expect("at least one sample"),
            "the clearest sample (no sample was clear of every checked pair; REVIEW)",
        )
    }
}

/// `sqrt(det(J_v J_vᵀ))`, the tool's translational manipulability: how far a configuration is
/// from losing a direction of motion of the tool's position (the full measure of a chain with
/// fewer than 6 joints mixes in its rotations, and favours a stretched arm).
fn position_manipulability(jacobian: &Jacobian) -> f64 {
    let jv = jacobian.fixed_rows::<3>(0);
    (jv * jv.transpose()).determinant().max(0.0).sqrt()
}

/// The range a joint is sampled in: its limits, or [−π, π] for a continuous joint.
fn sampling_range(lower: f64, upper: f64) -> (f64, f64) {
    if lower.is_finite() && upper.is_finite() {
        (lower, upper)
    } else {
        (-std::f64::consts::PI, std::f64::consts::PI)
    }
}

/// A deterministic generator in [0, 1) (xorshift64).
fn uniform(state: &mut u64) -> f64 {
    *state ^= *state << 13;
    *state ^= *state >> 7;
    *state ^= *state << 17;
    (*state >> 11) as f64 / (1u64 << 53) as f64
}

/// The URDF's root: the link that is no joint's child.
fn root_link(robot: &urdf_rs::Robot) -> Option<String> {
    robot
        .links
        .iter()
        .find(|l| !robot.joints.iter().any(|j| j.child.link == l.name))
        .map(|l| l.name.clone())
}

/// The default tip: from `base` down the branch with the most movable joints below it (the
/// first such in the URDF's order), to its end; where two or more branches with movable joints
/// leave one link below a movable joint and the longest has at most two (a gripper's fingers),
/// that link (the hand) is the tip.
fn default_tip(robot: &urdf_rs::Robot, base: &str) -> Option<String> {
    fn moves(joint: &urdf_rs::Joint) -> usize {
        usize::from(!matches!(joint.joint_type, urdf_rs::JointType::Fixed))
    }
    fn children<'a>(robot: &'a urdf_rs::Robot, link: &str) -> Vec<&'a urdf_rs::Joint> {
        robot
            .joints
            .iter()
            .filter(|j| j.parent.link == link)
            .collect()
    }
    fn depth(robot: &urdf_rs::Robot, link: &str) -> usize {
        children(robot, link)
            .iter()
            .map(|j| moves(j) + depth(robot, &j.child.link))
            .max()
            .unwrap_or(0)
    }
    let mut link = base.to_owned();
    let mut passed = 0;
    loop {
        let below = children(robot, &link);
        if below.is_empty() {
            return (passed > 0).then_some(link);
        }
        let depths: Vec<usize> = below
            .iter()
            .map(|j| moves(j) + depth(robot, &j.child.link))
            .collect();
        let longest = *depths.iter().max().expect("a child");
        if passed > 0 && longest <= 2 && depths.iter().filter(|&&d| d > 0).count() >= 2 {
            return Some(link);
        }
        let next = below[depths
            .iter()
            .position(|&d| d == longest)
            .expect("the longest")];
        passed += moves(next);
        link = next.child.link.clone();
    }
}

/// The capsules of each rigid group of the model's links with geometry (one, or two where much
/// tighter: [`fit_capsules`]), in the frame of the group's link nearest the base.
fn fit_groups(model: &RobotModel, geometry: &[LinkPoints]) -> Result<Vec<FittedGroup>, SetupError> {
    let mut kin = KinematicState::new(model);
    let zeros: Vec<f64> = model
        .vars
        .iter()
        .map(|v| sampling_range(v.lower, v.upper))
        .map(|(lo, hi)| (0.0f64).clamp(lo, hi))
        .collect();
    kin.update(model, &zeros);
    // Groups in model order; each keyed by its links' movers.
    let mut groups: Vec<(u32, usize, Vec<usize>)> = Vec::new();
    for (i, link) in model.links.iter().enumerate() {
        if !geometry.iter().any(|g| g.link == link.name) {
            continue;
        }
        match groups.iter_mut().find(|(m, _, _)| *m == link.movers) {
            Some((_, _, members)) => members.push(i),
            None => groups.push((link.movers, i, vec![i])),
        }
    }
    let depth = |mut l: usize| {
        let mut d = 0;
        while let Some(p) = model.links[l].parent {
            d += 1;
            l = p;
        }
        d
    };
    let mut out = Vec::new();
    for (_, _, members) in &groups {
        let root = *members.iter().min_by_key(|&&l| depth(l)).expect("a member");
        let root_from_base: Isometry3<f64> = kin.pose(root).inverse();
        let mut points: Vec<Point3<f64>> = Vec::new();
        let mut pieces = Vec::new();
        let mut fallbacks = Vec::new();
        for &l in members {
            let g = geometry
                .iter()
                .find(|g| g.link == model.links[l].name)
                .expect("a link with geometry");
            let first = points.len();
            points.extend(moved(&g.points, &(root_from_base * kin.pose(l))));
            pieces.extend(g.pieces.iter().map(|r| first + r.start..first + r.end));
            if let Some(why) = &g.fallback {
                fallbacks.push((g.link.clone(), why.clone()));
            }
        }
        let name = model.links[root].name.clone();
        let slices: Vec<&[Point3<f64>]> = pieces.iter().map(|r| &points[r.clone()]).collect();
        let cover = fit_capsules(&slices).map_err(|e| SetupError::Geometry {
            link: name.clone(),
            what: format!("no capsule fits its collision geometry: {e}"),
        })?;
        let worst_outside = cover.worst_outside(&points);
        out.push(FittedGroup {
            link: name,
            group: members
                .iter()
                .map(|&l| model.links[l].name.clone())
                .collect(),
            cover,
            points: points.len(),
            fallbacks,
            worst_outside,
        });
    }
    Ok(out)
}

/// A number as TOML writes it (finite; a few more digits than needed).
fn num(v: f64) -> String {
    let s = format!("{v:.9}");
    let s = s.trim_end_matches('0');
    let s = s
        .strip_suffix('.')
        .map_or(s.to_owned(), |t| format!("{t}.0"));
    if s == "-0.0" {
        "0.0".into()
    } else {
        s
    }
}

fn list(values: &[f64]) -> String {
    let items: Vec<String> = values.iter().map(|v| num(*v)).collect();
    format!("[{}]", items.join(", "))
}

/// The `urdf` value: relative to the config's folder when the URDF is below it, else absolute.
fn urdf_value(urdf: &Path, out: &Path) -> String {
    let absolute = |p: &Path| std::fs::canonicalize(p).unwrap_or_else(|_| p.to_path_buf());
    let urdf = absolute(urdf);
    let dir = out.parent().map(absolute).unwrap_or_default();
    urdf.strip_prefix(&dir)
        .map_or_else(|_| urdf.display().to_string(), |p| p.display().to_string())
}

/// What the config says.
struct Written<'a> {
    name: &'a str,
    base: &'a str,
    tips: &'a [String],
    model: &'a RobotModel,
    q0: &'a [f64],
    q0_rule: &'a str,
    groups: &'a [FittedGroup],
    skipped: &'a [(String, String, Skip)],
    samples: usize,
}

fn write_toml(options: &InitOptions, w: &Written<'_>) -> String {
    let mut t = String::new();
    write_robot(&mut t, options, w);
    write_pairs(&mut t, options, w);
    for g in w.groups {
        write_capsule(&mut t, g);
    }
    t
}

/// The robot's keys: name, files, chains, q0 and the acceleration limits.
fn write_robot(t: &mut String, options: &InitOptions, w: &Written<'_>) {
    let name = w.name;
    let _ = writeln!(
        t,
        "# {name}: written by `rangedik robot init` from {}.",
        options.urdf.display()
    );
    let _ = writeln!(
        t,
        "# Review the lines marked REVIEW; `rangedik robot check` shows the result."
    );
    let _ = writeln!(t, "name = \"{name}\"");
    let _ = writeln!(t, "urdf = \"{}\"", urdf_value(&options.urdf, &options.out));
    let _ = writeln!(t, "base_link = \"{}\"", w.base);
    let tip_list: Vec<String> = w.tips.iter().map(|t| format!("\"{t}\"")).collect();
    let _ = writeln!(t, "ee_links = [{}]", tip_list.join(", "));
    let names: Vec<&str> = w.model.vars.iter().map(|v| v.name.as_str()).collect();
    let _ = writeln!(t, "# Joints: {}.", names.join(", "));
    let _ = writeln!(t, "# q0: {}.", w.q0_rule);
    let _ = writeln!(t, "q0 = {}", list(w.q0));
    let accelerations: Vec<f64> = w
        .model
        .vars
        .iter()
        .map(|v| {
            if v.velocity.is_finite() {
                5.0 * v.velocity
            } else {
                10.0
            }
        })
        .collect();
    let _ = writeln!(
        t,
        "# REVIEW: the URDF has no acceleration limits; these are 5 × each velocity limit (the \
         limit reached in 0.2 s; 10 where the velocity is unlimited)."
    );
    let _ = writeln!(t, "acceleration_limits = {}", list(&accelerations));
}

/// `[self_collision]`: min_distance and the skipped pairs, each with its reason.
fn write_pairs(t: &mut String, options: &InitOptions, w: &Written<'_>) {
    let _ = writeln!(t);
    let _ = writeln!(t, "[self_collision]");
    let _ = writeln!(t, "min_distance = {}", num(options.min_distance));
    let srdf = options
        .srdf
        .as_ref()
        .map(|p| format!(" (and the pairs {} disables)", p.display()))
        .unwrap_or_default();
    let _ = writeln!(
        t,
        "# Adjacent capsules (no capsule-carrying link between them) are never checked. Beyond \
         those{srdf}, over {} random configurations:",
        w.samples
    );
    let mut pairs = Vec::new();
    for (a, b, why) in w.skipped {
        let _ = writeln!(t, "#  - {a} / {b}: {}", why.reason());
        pairs.push(format!("[\"{a}\", \"{b}\"]"));
    }
    let _ = writeln!(t, "skip_pairs = [{}]", pairs.join(", "));
}

/// A group's `[[capsule]]`s, with what they hold and how well.
fn write_capsule(t: &mut String, g: &FittedGroup) {
    let _ = writeln!(t);
    let cover = &g.cover;
    let hull = if cover.hull_volume > 0.0 {
        format!(
            "{:.2}× its convex hull's volume",
            cover.volume / cover.hull_volume
        )
    } else {
        "flat geometry (no hull volume)".into()
    };
    let split = if cover.capsules.len() > 1 {
        format!(
            " {} capsules: {:.2}× the volume of one (one capsule holding it all is {:.2}× the hull).",
            cover.capsules.len(),
            cover.volume / cover.single_volume,
            cover.single_volume / cover.hull_volume.max(f64::MIN_POSITIVE)
        )
    } else {
        String::new()
    };
    let _ = writeln!(
        t,
        "# {}: {} points of {}; {hull}; every point inside (the outermost {:.3} mm inside the surface).{split}",
        g.group.join(" + "),
        g.points,
        if g.group.len() == 1 { "its geometry" } else { "the group's geometry" },
        (-g.worst_outside * 1e3).max(0.0) + 0.0, // + 0.0: never "-0.000"
    );
    for (link, why) in &g.fallbacks {
        let _ = writeln!(
            t,
            "# REVIEW: {link}'s VISUAL geometry is used ({why}; --visual-fallback)."
        );
    }
    for fit in &cover.capsules {
        let _ = writeln!(t, "[[capsule]]");
        let _ = writeln!(t, "link = \"{}\"", g.link);
        let _ = writeln!(
            t,
            "start = {}",
            list(&[fit.start.x, fit.start.y, fit.start.z])
        );
        let _ = writeln!(t, "end = {}", list(&[fit.end.x, fit.end.y, fit.end.z]));
        // Rounded up so that the written capsule still holds every point.
        let _ = writeln!(
            t,
            "radius = {}",
            num((fit.radius * 1e9).ceil() / 1e9 + 1e-9)
        );
    }
}
