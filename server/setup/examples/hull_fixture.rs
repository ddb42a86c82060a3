//! A small test fixture from a published robot description: its URDF without `<visual>`
//! elements, and each collision mesh replaced by its convex hull (a capsule fitted to a mesh
//! depends on its hull alone, so the fixture fits exactly as the original does), written in the
//! original's format (binary STL, or a minimal COLLADA file for `.dae`).
//!
//! `cargo run -p rangedik-setup --example hull_fixture -- ROBOT.urdf OUT_DIR [NAME=DIR]...`
//! writes `OUT_DIR/robot.urdf` and `OUT_DIR/meshes/`. The URDF's mesh paths become relative.
//! Hulls of more than 150 vertices are decimated (see `MAX_VERTICES`).

use std::fmt::Write as _;
use std::path::PathBuf;

use nalgebra::Point3;
use parry3d_f64::math::Vector as PVector;
use rangedik_setup::geometry::{resolve, Packages};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (urdf, out) = (PathBuf::from(&args[0]), PathBuf::from(&args[1]));
    let given = args[2..]
        .iter()
        .map(|a| {
            let (n, d) = a.split_once('=').expect("NAME=DIR");
            (n.to_owned(), PathBuf::from(d))
        })
        .collect();
    let packages = Packages::with_environment(given);
    let mut text = std::fs::read_to_string(&urdf)?;
    // Drop the visual elements.
    while let Some(start) = text.find("<visual") {
        let end = text[start..].find("</visual>").expect("a closed <visual>") + start + 9;
        text.replace_range(start..end, "");
    }
    std::fs::create_dir_all(out.join("meshes"))?;
    let mut rewritten = text.clone();
    let mut n = 0;
    let mut search = 0;
    // The meshes' file names only (a gazebo plugin has one too).
    while let Some(i) = text[search..].find("<mesh filename=\"") {
        let start = search + i + 16;
        let end = start + text[start..].find('"').expect("a closed filename");
        search = end;
        let filename = &text[start..end];
        let path = resolve(filename, &urdf, &packages).ok_or(format!("{filename}: not found"))?;
        let scene = mesh_loader::Loader::default().load(&path)?;
        let points: Vec<PVector> = scene
            .meshes
            .iter()
            .flat_map(|m| m.vertices.iter())
            .map(|v| PVector::new(f64::from(v[0]), f64::from(v[1]), f64::from(v[2])))
            .collect();
        let hull = |p: &[PVector]| {
            parry3d_f64::transformation::try_convex_hull(p)
                .map_err(|e| format!("{filename}: {e:?}"))
        };
        let (mut vertices, mut faces) = hull(&points)?;
        if vertices.len() > MAX_VERTICES {
            // Decimated: the hull of its MAX_VERTICES farthest-spread vertices (farthest-point
            // sampling), to keep the fixture small; the fixture's geometry is then that.
            (vertices, faces) = hull(&farthest_points(&vertices, MAX_VERTICES))?;
        }
        let vertices: Vec<Point3<f64>> = vertices
            .iter()
            .map(|v| Point3::new(v.x, v.y, v.z))
            .collect();
        let collada = filename.to_lowercase().ends_with(".dae");
        let name = format!("meshes/hull_{n}.{}", if collada { "dae" } else { "stl" });
        n += 1;
        if collada {
            std::fs::write(out.join(&name), dae(&vertices, &faces))?;
        } else {
            std::fs::write(out.join(&name), stl(&vertices, &faces))?;
        }
        rewritten = rewritten.replacen(
            &format!("filename=\"{filename}\""),
            &format!("filename=\"{name}\""),
            1,
        );
        eprintln!(
            "{filename}: {} vertices → {} hull vertices",
            points.len(),
            vertices.len()
        );
    }
    std::fs::write(out.join("robot.urdf"), rewritten)?;
    Ok(())
}

/// The most vertices a fixture mesh keeps.
const MAX_VERTICES: usize = 150;

/// `count` of `points`, each the farthest from those taken before (starting with the first).
fn farthest_points(points: &[PVector], count: usize) -> Vec<PVector> {
    let mut taken = vec![points[0]];
    let mut nearest: Vec<f64> = points.iter().map(|p| (*p - points[0]).length()).collect();
    while taken.len() < count {
        let (i, _) = nearest
            .iter()
            .enumerate()
            .max_by(|a, b| a.1.total_cmp(b.1))
            .expect("points");
        taken.push(points[i]);
        for (d, p) in nearest.iter_mut().zip(points) {
            *d = d.min((*p - points[i]).length());
        }
    }
    taken
}

fn stl(v: &[Point3<f64>], faces: &[[u32; 3]]) -> Vec<u8> {
    let mut out = vec![0u8; 80];
    out.extend_from_slice(&(faces.len() as u32).to_le_bytes());
    for f in faces {
        out.extend_from_slice(&[0u8; 12]);
        for &i in f {
            for c in v[i as usize].coords.iter() {
                out.extend_from_slice(&(*c as f32).to_le_bytes());
            }
        }
        out.extend_from_slice(&[0, 0]);
    }
    out
}

fn dae(v: &[Point3<f64>], faces: &[[u32; 3]]) -> String {
    let mut positions = String::new();
    for p in v {
        let _ = write!(positions, "{} {} {} ", p.x as f32, p.y as f32, p.z as f32);
    }
    let mut indices = String::new();
    for f in faces {
        let _ = write!(indices, "{} {} {} ", f[0], f[1], f[2]);
    }
    format!(
        r##"<?xml version="1.0" encoding="utf-8"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
  <asset><unit name="meter" meter="1"/><up_axis>Z_UP</up_axis></asset>
  <library_geometries>
    <geometry id="hull" name="hull">
      <mesh>
        <source id="hull-positions">
          <float_array id="hull-positions-array" count="{}">{positions}</float_array>
          <technique_common><accessor source="#hull-positions-array" count="{}" stride="3"><param name="X" type="float"/><param name="Y" type="float"/><param name="Z" type="float"/></accessor></technique_common>
        </source>
        <vertices id="hull-vertices"><input semantic="POSITION" source="#hull-positions"/></vertices>
        <triangles count="{}"><input semantic="VERTEX" source="#hull-vertices" offset="0"/><p>{indices}</p></triangles>
      </mesh>
    </geometry>
  </library_geometries>
  <library_visual_scenes>
    <visual_scene id="scene"><node id="node"><instance_geometry url="#hull"/></node></visual_scene>
  </library_visual_scenes>
  <scene><instance_visual_scene url="#scene"/></scene>
</COLLADA>
"##,
        3 * v.len(),
        v.len(),
        faces.len()
    )
}
