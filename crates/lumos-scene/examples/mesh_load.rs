//! Times loading mesh files (OBJ through tobj, PLY through the PLY loader), without building a
//! scene: `cargo run --release -p lumos-scene --example mesh_load -- a.ply b.obj`. Used by
//! bench/ply_load.py.

use std::path::Path;
use std::time::Instant;

fn main() {
    for file in std::env::args().skip(1) {
        let start = Instant::now();
        match lumos_scene::mesh_io::load(Path::new(&file), "file", &mut lumos_scene::textures::ImageCache::default()) {
            Ok(meshes) => {
                let seconds = start.elapsed().as_secs_f64();
                let triangles: usize = meshes.iter().map(|(m, _)| m.indices.len()).sum();
                let vertices: usize = meshes.iter().map(|(m, _)| m.positions.len()).sum();
                println!(
                    "{file}: {triangles} triangles, {vertices} vertices, loaded in {seconds:.3} s"
                );
            }
            Err(e) => {
                eprintln!("{file}: {e}");
                std::process::exit(1);
            }
        }
    }
}
