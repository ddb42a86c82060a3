//! The Rust snippet of docs/world.md as a program: a sphere added to the collision world of a
//! daemon on the default prefix, moved and removed. Each line of the snippet is here, in order
//! (`tools/doc_blocks.py` checks it and runs this).
//!
//! `cargo run -p rangedik-client --example doc_world`

use rangedik_client::protocol::ObstacleShape;
use rangedik_client::Client;

// Laid out as the document shows it.
#[rustfmt::skip]
fn main() -> Result<(), Box<dyn std::error::Error>> {
    let client = Client::connect("rangedik")?;
    client.add_obstacle("ball", ObstacleShape::Sphere { radius: 0.04 }, [0.5, 0.1, 0.45], [0.0, 0.0, 0.0, 1.0])?;
    client.move_obstacle("ball", [0.5, 0.0, 0.45], [0.0, 0.0, 0.0, 1.0])?;
    client.remove_obstacle("ball")?;               // also update_world(vec![...]), clear_world()
    println!("world: a sphere added, moved and removed");
    Ok(())
}
