//! Writes the example scenes' sky maps (scenes/skies/*.exr) from their
//! definitions in `caustics::scene::sky_map::assets`: the files in the
//! repository are this program's output, byte for byte
//! (tests/sun_and_sky.rs checks).
//!
//!     cargo run --release --example skies

use std::path::Path;

fn main() -> std::io::Result<()> {
    let folder = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/skies");
    std::fs::create_dir_all(&folder)?;
    for (name, map) in caustics::scene::sky_map::assets() {
        let path = folder.join(name);
        std::fs::write(&path, map.to_exr())?;
        println!("{}: {} × {}", path.display(), map.width, map.height);
    }
    Ok(())
}
