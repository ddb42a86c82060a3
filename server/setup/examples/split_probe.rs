//! Would two capsules be much tighter than one? For every link with collision geometry in the
//! URDFs given, the single fitted capsule's volume against the best split into two: the link's
//! points cut by a plane normal to one of their principal axes (at 20–80 % along it), a capsule
//! fitted to each side. Each side holds its own vertices only, so the pair's sum of volumes is an
//! optimistic bound on what two capsules could gain (their union must also hold the hull across
//! the cut, and overlaps count once).
//!
//! `cargo run --release -p rangedik-setup --example split_probe -- ROBOT.urdf...`

use std::path::PathBuf;

use nalgebra::{Matrix3, Point3};
use rangedik_core::capsule_fit::fit_capsule;
use rangedik_setup::geometry::{collision_points, Packages};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    println!("| URDF | link | one capsule (l) | best two, sum (l) | two / one |");
    println!("| --- | --- | --- | --- | --- |");
    for urdf in std::env::args().skip(1).map(PathBuf::from) {
        let robot = urdf_rs::read_file(&urdf)?;
        let links = collision_points(
            &robot,
            &urdf,
            &Packages::with_environment(Vec::new()),
            false,
        )?;
        for link in links {
            let one = fit_capsule(&link.points)?.volume;
            let n = link.points.len() as f64;
            let centre = link
                .points
                .iter()
                .fold(nalgebra::Vector3::zeros(), |a, p| a + p.coords)
                / n;
            let covariance = link.points.iter().fold(Matrix3::zeros(), |a, p| {
                let d = p.coords - centre;
                a + d * d.transpose()
            });
            let axes = covariance.symmetric_eigen().eigenvectors;
            let mut best = f64::INFINITY;
            for k in 0..3 {
                let axis = axes.column(k).into_owned();
                let mut along: Vec<f64> = link.points.iter().map(|p| p.coords.dot(&axis)).collect();
                along.sort_by(f64::total_cmp);
                for q in [0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8] {
                    let cut = along[((along.len() - 1) as f64 * q) as usize];
                    let (a, b): (Vec<Point3<f64>>, Vec<Point3<f64>>) =
                        link.points.iter().partition(|p| p.coords.dot(&axis) <= cut);
                    if a.len() < 4 || b.len() < 4 {
                        continue;
                    }
                    if let (Ok(x), Ok(y)) = (fit_capsule(&a), fit_capsule(&b)) {
                        best = best.min(x.volume + y.volume);
                    }
                }
            }
            println!(
                "| {} | {} | {:.3} | {:.3} | {:.2} |",
                urdf.parent()
                    .and_then(|p| p.file_name())
                    .map_or(String::new(), |f| f.to_string_lossy().into_owned()),
                link.link,
                one * 1e3,
                best * 1e3,
                best / one
            );
        }
    }
    Ok(())
}
