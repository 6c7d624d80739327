//! Ray-casting benchmark of the lumos BVH against Embree (issue #5), the lumos side.
//!
//! `lumos-raycast gen DIR [TRIANGLES] [RAYS]` writes the inputs that every side reads:
//!   - `DIR/mesh.bin`: a closed, bumpy UV sphere of about TRIANGLES triangles (default 1M):
//!     "LMSH", u32 vertex count, u32 triangle count, f32 xyz per vertex, u32 ×3 per triangle;
//!   - `DIR/incoherent.rays`: RAYS rays (default 4M) with origins uniform in [−1.5, 1.5]³ and
//!     directions uniform on the sphere;
//!   - `DIR/coherent.rays`: pinhole camera rays of a √RAYS² image, in 4×4-pixel tiles (so 8 or 16
//!     consecutive rays form a coherent packet).
//!
//! A ray file is "LRAY", u32 count, then per ray f32 ox oy oz dx dy dz (t in (0, ∞)).
//!
//! `lumos-raycast trace DIR RAYS OUT THREADS` builds the lumos BVH over the mesh, traces the
//! rays closest-hit on THREADS threads, writes per ray f32 t (∞ on a miss) and u32 triangle
//! index (u32::MAX on a miss) to OUT, and prints one JSON line with the timings. By default it
//! traces with `Scene::hit_batch` (8 rays in flight); `LUMOS_TRACE=single` calls `Scene::hit`
//! once per ray, `LUMOS_TRACE=packets` traces packets of 32 consecutive rays (`Scene::hit_packets`).
//! `LUMOS_NODES=full|quantised` stores the BVH's nodes so whatever their number (by default
//! large hierarchies are quantised); the JSON line names the format. `LUMOS_PAUSE_FILE=F`
//! waits after the build until F exists (bench/raycast_cache.py).
//!
//! bench/raycast.py drives both sides and compares their hits.

use lumos_core::accel::{BoxKernel, NodeFormat};
use lumos_core::bsdf::{Bsdf, Material};
use lumos_core::camera::{Camera, CameraFrame, Projection};
use lumos_core::math::{vec3, Ray, Vec3};
use lumos_core::sampler::Sampler;
use lumos_core::sampling::square_to_uniform_sphere;
use lumos_core::scene::SceneBuilder;
use lumos_core::shape::Mesh;
use rayon::prelude::*;
use std::io::{BufWriter, Read, Write};
use std::path::Path;
use std::time::Instant;

type Result<T> = std::result::Result<T, String>;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let result = match args.get(1).map(String::as_str) {
        Some("gen") if args.len() >= 3 => generate(Path::new(&args[2]), arg(&args, 3, 1_000_000), arg(&args, 4, 4_000_000)),
        Some("trace") if args.len() == 6 => args[5].parse().map_err(|_| "THREADS must be a number".to_string()).and_then(|threads| trace(Path::new(&args[2]), Path::new(&args[3]), Path::new(&args[4]), threads)),
        _ => Err("usage: lumos-raycast gen DIR [TRIANGLES] [RAYS] | trace DIR RAYS OUT THREADS".into()),
    };
    if let Err(e) = result {
        eprintln!("lumos-raycast: {e}");
        std::process::exit(1);
    }
}

fn arg(args: &[String], i: usize, default: usize) -> usize {
    args.get(i).and_then(|a| a.parse().ok()).unwrap_or(default)
}

/// Radius of the bumpy sphere in direction (θ, φ).
fn radius(theta: f32, phi: f32) -> f32 {
    1.0 + 0.06 * (7.0 * theta).sin() * (9.0 * phi).sin() + 0.02 * (23.0 * theta + 17.0 * phi).sin()
}

fn generate(dir: &Path, triangles: usize, rays: usize) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    // A UV grid of `rings` × 2·rings quads; the pole rows keep one triangle per quad.
    let rings = ((triangles as f64 / 4.0).sqrt().round() as usize).max(2);
    let segs = 2 * rings;
    let mut positions = Vec::with_capacity((rings + 1) * (segs + 1));
    for i in 0..=rings {
        let theta = std::f32::consts::PI * i as f32 / rings as f32;
        for j in 0..=segs {
            let phi = 2.0 * std::f32::consts::PI * (j % segs) as f32 / segs as f32;
            let r = radius(theta, phi);
            positions.push(vec3(r * theta.sin() * phi.cos(), r * theta.cos(), r * theta.sin() * phi.sin()));
        }
    }
    let mut indices = Vec::with_capacity(4 * rings * rings);
    for i in 0..rings {
        for j in 0..segs {
            let a = (i * (segs + 1) + j) as u32;
            let b = a + segs as u32 + 1;
            if i != 0 {
                indices.push([a, b, a + 1]);
            }
            if i != rings - 1 {
                indices.push([a + 1, b, b + 1]);
            }
        }
    }
    let mut out = writer(&dir.join("mesh.bin"))?;
    let mut bytes = b"LMSH".to_vec();
    bytes.extend((positions.len() as u32).to_le_bytes());
    bytes.extend((indices.len() as u32).to_le_bytes());
    bytes.extend(positions.iter().flat_map(|p| p.to_array()).flat_map(f32::to_le_bytes));
    bytes.extend(indices.iter().flatten().flat_map(|i| i.to_le_bytes()));
    out.write_all(&bytes).map_err(|e| e.to_string())?;

    let mut s = Sampler::new(2026, 0, 0, 0, 1);
    let incoherent: Vec<Ray> = (0..rays)
        .map(|_| {
            let o = vec3(s.next_1d(), s.next_1d(), s.next_1d()) * 3.0 - Vec3::splat(1.5);
            Ray::new(o, square_to_uniform_sphere(s.next_2d()))
        })
        .collect();
    write_rays(&dir.join("incoherent.rays"), &incoherent)?;

    // Pinhole camera at (0, 0.3, 3) looking at the origin, 40° field of view, 4×4 tiles.
    let side = ((rays as f64).sqrt() as usize / 4 * 4).max(4);
    let frame = CameraFrame::look_at(vec3(0.0, 0.3, 3.0), Vec3::ZERO, vec3(0.0, 1.0, 0.0)).ok_or("camera")?;
    let half = 20f32.to_radians().tan();
    let mut coherent = Vec::with_capacity(side * side);
    for ty in (0..side).step_by(4) {
        for tx in (0..side).step_by(4) {
            for y in ty..ty + 4 {
                for x in tx..tx + 4 {
                    let sx = 2.0 * (x as f32 + 0.5) / side as f32 - 1.0;
                    let sy = 1.0 - 2.0 * (y as f32 + 0.5) / side as f32;
                    let d = frame.forward + frame.right * (sx * half) + frame.up * (sy * half);
                    coherent.push(Ray::new(frame.position, d.normalize()));
                }
            }
        }
    }
    write_rays(&dir.join("coherent.rays"), &coherent)?;
    println!("{{\"triangles\": {}, \"vertices\": {}, \"incoherent\": {}, \"coherent\": {}}}", indices.len(), positions.len(), incoherent.len(), coherent.len());
    Ok(())
}

fn writer(path: &Path) -> Result<BufWriter<std::fs::File>> {
    std::fs::File::create(path).map(BufWriter::new).map_err(|e| format!("{}: {e}", path.display()))
}

fn write_rays(path: &Path, rays: &[Ray]) -> Result<()> {
    let mut bytes = b"LRAY".to_vec();
    bytes.extend((rays.len() as u32).to_le_bytes());
    bytes.extend(rays.iter().flat_map(|r| [r.o.to_array(), r.d.to_array()]).flatten().flat_map(f32::to_le_bytes));
    writer(path)?.write_all(&bytes).map_err(|e| e.to_string())
}

fn read_file(path: &Path, magic: &[u8; 4]) -> Result<Vec<u8>> {
    let mut bytes = Vec::new();
    std::fs::File::open(path).and_then(|mut f| f.read_to_end(&mut bytes)).map_err(|e| format!("{}: {e}", path.display()))?;
    if bytes.len() < 12 || &bytes[..4] != magic {
        return Err(format!("{}: not a {} file", path.display(), String::from_utf8_lossy(magic)));
    }
    Ok(bytes)
}

fn u32_at(b: &[u8], i: usize) -> u32 {
    u32::from_le_bytes(b[i..i + 4].try_into().unwrap())
}

fn f32s(b: &[u8]) -> Vec<f32> {
    b.chunks_exact(4).map(|c| f32::from_le_bytes(c.try_into().unwrap())).collect()
}

fn read_mesh(path: &Path) -> Result<Mesh> {
    let b = read_file(path, b"LMSH")?;
    let (nv, nt) = (u32_at(&b, 4) as usize, u32_at(&b, 8) as usize);
    if b.len() != 12 + 12 * nv + 12 * nt {
        return Err(format!("{}: truncated", path.display()));
    }
    let p = f32s(&b[12..12 + 12 * nv]);
    let positions = p.chunks_exact(3).map(|c| vec3(c[0], c[1], c[2])).collect();
    let idx: Vec<u32> = b[12 + 12 * nv..].chunks_exact(4).map(|c| u32::from_le_bytes(c.try_into().unwrap())).collect();
    if idx.iter().any(|&i| i as usize >= nv) {
        return Err(format!("{}: vertex index out of range", path.display()));
    }
    Ok(Mesh { positions, indices: idx.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect(), ..Default::default() })
}

fn read_rays(path: &Path) -> Result<Vec<Ray>> {
    let b = read_file(path, b"LRAY")?;
    let n = u32_at(&b, 4) as usize;
    if b.len() != 8 + 24 * n {
        return Err(format!("{}: truncated", path.display()));
    }
    Ok(f32s(&b[8..]).chunks_exact(6).map(|c| Ray::new(vec3(c[0], c[1], c[2]), vec3(c[3], c[4], c[5]))).collect())
}

fn trace(dir: &Path, rays_path: &Path, out: &Path, threads: usize) -> Result<()> {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().map_err(|e| e.to_string())?;
    let mesh = read_mesh(&dir.join("mesh.bin"))?;
    let rays = read_rays(rays_path)?;
    let triangles = mesh.indices.len();
    let mesh_bytes = mesh.positions.len() * 12 + triangles * 12;
    let frame = CameraFrame::look_at(vec3(0.0, 0.0, 3.0), Vec3::ZERO, vec3(0.0, 1.0, 0.0)).ok_or("camera")?;
    let camera = Camera { frame, projection: Projection::Orthographic { half_width: 1.0, half_height: 1.0 } };
    // LUMOS_NODES=full|quantised picks how the BVH stores its nodes (default: by their number).
    let format = match std::env::var("LUMOS_NODES").as_deref() {
        Err(_) => None,
        Ok("full") => Some(NodeFormat::Full),
        Ok("quantised") => Some(NodeFormat::Quantised),
        Ok(other) => return Err(format!("LUMOS_NODES: unknown format {other:?} (full, quantised)")),
    };
    let t0 = Instant::now();
    let scene = pool.install(|| {
        let mut b = SceneBuilder::new();
        if let Some(f) = format {
            b.set_node_format(f);
        }
        let m = b.add_material(Material { bsdf: Bsdf::Black, emission: None, two_sided: false, normal_map: None });
        b.add_mesh(mesh, m);
        b.build(camera)
    });
    let build_s = t0.elapsed().as_secs_f64();
    let mut scene = scene;
    // LUMOS_BOX_KERNEL=scalar|sse2|avx2 picks the box kernel (default: the fastest detected).
    if let Ok(k) = std::env::var("LUMOS_BOX_KERNEL") {
        let kernel = match k.as_str() {
            "scalar" => BoxKernel::Scalar,
            "sse2" => BoxKernel::Sse2,
            "avx2" => BoxKernel::Avx2,
            _ => return Err(format!("LUMOS_BOX_KERNEL: unknown kernel {k:?} (scalar, sse2, avx2)")),
        };
        if !scene.set_box_kernel(kernel) {
            return Err(format!("LUMOS_BOX_KERNEL: this CPU does not run {k}"));
        }
    }
    // LUMOS_TRACE=single traces one ray per `Scene::hit` call; by default `Scene::hit_batch`
    // keeps several rays of each 1024-ray share in flight.
    #[derive(Clone, Copy)]
    enum Mode {
        Single,
        Interleaved,
        Packets,
    }
    let mode = match std::env::var("LUMOS_TRACE").as_deref() {
        Ok("single") => Mode::Single,
        Ok("interleaved") | Err(_) => Mode::Interleaved,
        Ok("packets") => Mode::Packets,
        Ok(other) => return Err(format!("LUMOS_TRACE: unknown mode {other:?} (single, interleaved, packets)")),
    };
    // LUMOS_PAUSE_FILE=F: after the build, say so on stderr and wait until F exists (so that a
    // profiler can start counting the traversal alone: bench/raycast_cache.py).
    if let Ok(f) = std::env::var("LUMOS_PAUSE_FILE") {
        eprintln!("built");
        while !Path::new(&f).exists() {
            std::thread::sleep(std::time::Duration::from_millis(10));
        }
    }
    let mut t = vec![f32::INFINITY; rays.len()];
    let mut prim = vec![u32::MAX; rays.len()];
    let t1 = Instant::now();
    pool.install(|| {
        t.par_chunks_mut(1024).zip(prim.par_chunks_mut(1024)).zip(rays.par_chunks(1024)).for_each(|((t, prim), rays)| {
            let mut hits = [None; 1024];
            let hits = &mut hits[..rays.len()];
            match mode {
                Mode::Single => hits.iter_mut().zip(rays).for_each(|(h, ray)| *h = scene.hit(ray)),
                Mode::Interleaved => scene.hit_batch(rays, hits),
                Mode::Packets => scene.hit_packets(rays, hits),
            }
            for (i, h) in hits.iter().enumerate() {
                if let Some(h) = h {
                    t[i] = h.t;
                    prim[i] = h.primitive;
                }
            }
        })
    });
    let trace_s = t1.elapsed().as_secs_f64();
    let mut bytes = Vec::with_capacity(8 * rays.len());
    for (t, p) in t.iter().zip(&prim) {
        bytes.extend(t.to_le_bytes());
        bytes.extend(p.to_le_bytes());
    }
    writer(out)?.write_all(&bytes).map_err(|e| e.to_string())?;
    let hits = prim.iter().filter(|&&p| p != u32::MAX).count();
    println!(
        "{{\"build_s\": {build_s:.4}, \"trace_s\": {trace_s:.4}, \"mrays_per_s\": {:.3}, \"hits\": {hits}, \"triangles\": {triangles}, \"bvh_bytes\": {}, \"mesh_bytes\": {mesh_bytes}, \"table_bytes\": {}, \"nodes\": \"{}\"}}",
        rays.len() as f64 / trace_s / 1e6,
        scene.bvh_memory_bytes(),
        scene.primitive_table_bytes(),
        if scene.bvh_node_format() == NodeFormat::Quantised { "quantised" } else { "full" }
    );
    Ok(())
}
