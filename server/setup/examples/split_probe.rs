//! Would two capsules be much tighter than one? For every rigid group of links with collision
//! geometry in the URDFs given, `robot init`'s single capsule against its best two (the hull of
//! each geometry element cut by a plane normal to a principal axis, a capsule on each side
//! holding its side's part; [`rangedik_core::capsule_fit::fit_capsules`]), and which one init
//! keeps (two when they are at most 0.7 of the one).
//!
//! `cargo run --release -p rangedik-setup --example split_probe -- ROBOT.urdf...`

use std::path::PathBuf;

use rangedik_setup::geometry::Packages;
use rangedik_setup::init::{init, InitOptions};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    println!("| URDF | group | one capsule (l) | best two, sum (l) | two / one | kept |");
    println!("| --- | --- | --- | --- | --- | --- |");
    for urdf in std::env::args().skip(1).map(PathBuf::from) {
        let report = init(&InitOptions {
            urdf: urdf.clone(),
            out: urdf.with_extension("toml"),
            base: None,
            tips: Vec::new(),
            packages: Packages::with_environment(Vec::new()),
            samples: 1,
            min_distance: 0.02,
            srdf: None,
            visual_fallback: false,
        })?;
        for g in &report.groups {
            let c = &g.cover;
            println!(
                "| {} | {} | {:.3} | {:.3} | {:.2} | {} |",
                urdf.display(),
                g.group.join(" + "),
                c.single_volume * 1e3,
                c.split_volume * 1e3,
                c.split_volume / c.single_volume,
                c.capsules.len()
            );
        }
    }
    Ok(())
}
