//! Writes the example scenes' meshes (scenes/meshes/*.ply) from their
//! definitions in `caustics::scene::mesh::make`: the files in the
//! repository are this program's output, byte for byte (tests/meshes.rs
//! checks). `icosphere N OUT.ply` writes the unit icosphere of 20·4ᴺ
//! triangles instead (benches/mesh-cost.sh), and `build N` times the BVH
//! build of icosphere N.
//!
//!     cargo run --release --example meshes [icosphere N OUT.ply | build N]

use caustics::scene::mesh::{bvh, make};
use std::path::Path;

fn main() -> std::io::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let level = |i: usize| args.get(i).and_then(|n| n.parse::<u32>().ok()).unwrap_or(6);
    match args.first().map(String::as_str) {
        Some("icosphere") => {
            let raw = make::icosphere(level(1));
            let out = args.get(2).map_or("icosphere.ply", String::as_str);
            let mut bytes = Vec::new();
            make::write_ply(&raw, &mut bytes)?;
            std::fs::write(out, bytes)?;
            println!("{out}: {} triangles", raw.faces.len());
        }
        Some("build") => {
            let raw = make::icosphere(level(1));
            let triangles: Vec<[glam::Vec3; 3]> = raw
                .faces
                .iter()
                .map(|f| f.map(|v| raw.positions[v as usize]))
                .collect();
            for _ in 0..5 {
                let start = std::time::Instant::now();
                let built = bvh::build(&triangles);
                println!(
                    "{} triangles: BVH built in {:.3} s, {} nodes",
                    triangles.len(),
                    start.elapsed().as_secs_f64(),
                    built.nodes.len()
                );
            }
        }
        _ => {
            let folder = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/meshes");
            std::fs::create_dir_all(&folder)?;
            for (name, raw) in make::assets() {
                let path = folder.join(name);
                let mut bytes = Vec::new();
                make::write_ply(&raw, &mut bytes)?;
                std::fs::write(&path, &bytes)?;
                println!("{}: {} triangles", path.display(), raw.faces.len());
            }
        }
    }
    Ok(())
}
