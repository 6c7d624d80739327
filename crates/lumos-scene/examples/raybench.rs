//! temp
use lumos_core::math::{vec3, Ray};
use lumos_core::sampler::Sampler;
use lumos_core::sampling::square_to_uniform_sphere;
use std::time::Instant;
fn main() {
    let path = std::env::args().nth(1).unwrap();
    let loaded = lumos_scene::load_file(std::path::Path::new(&path), &Default::default()).unwrap();
    let scene = &loaded.scene;
    let mut s = Sampler::new(1, 0, 0, 0, 1);
    let n = 2_000_000;
    let coherent = std::env::args().nth(2).is_some();
    let rays: Vec<Ray> = (0..n).map(|i| {
        if coherent {
            let (x, y) = ((i % 1414) as f32 / 1414.0, (i / 1414) as f32 / 1414.0);
            return Ray::new(vec3(0.0, 0.0, 3.9), vec3(x * 0.7 - 0.35, y * 0.7 - 0.35, -1.0).normalize());
        }
        let o = vec3(s.next_1d() * 1.8 - 0.9, s.next_1d() * 1.8 - 0.9, s.next_1d() * 1.8 - 0.9);
        Ray::new(o, square_to_uniform_sphere(s.next_2d()))
    }).collect();
    for _ in 0..3 {
        let t = Instant::now();
        let mut hits = 0usize;
        for r in &rays { if let Some(h) = scene.intersect(r) { hits += h.primitive as usize; } }
        let dt = t.elapsed().as_secs_f64();
        let t2 = Instant::now();
        let mut occ = 0usize;
        for r in &rays { let mut r2 = *r; r2.t_max = 0.5; if scene.occluded(&r2) { occ += 1; } }
        let dt2 = t2.elapsed().as_secs_f64();
        println!("intersect {:.1} ns/ray  occluded(t<0.5) {:.1} ns/ray  ({hits} {occ})", dt / n as f64 * 1e9, dt2 / n as f64 * 1e9);
    }
}
