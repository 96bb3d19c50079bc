//! The standard "spheres" scene (BENCHMARK.md) on the CPU pipeline, on limner's wgpu backend
//! (a GPU, or lavapipe), and on two peers: BENCHMARK.md's plain wgpu program with one Phong
//! pipeline (`wgpu-phong`, on lavapipe here: the bar of the performance issue) and the `euc`
//! software rasterizer, in one run. Criterion measures each; then an interleaved run (frames
//! alternating between the renderers) prints the medians and the ratios. Timed per frame: move the camera, render, have tightly packed
//! RGBA8 bytes in memory (readback included for the GPU).
//!
//! The 4× MSAA group (issue 19) runs in the same interleaved frames: the CPU pipeline with
//! `Antialiasing::msaa(4)` (`cpu-msaa4`, what `limner bench --msaa 4` sets) and the
//! wgpu Phong peer with 4-sample attachments resolved by its pass (`wgpu-phong-msaa4`);
//! their lines follow the table's usual lines. Environment:
//! - `LIMNER_BENCH_MSAA=0` leaves the MSAA group out;
//! - `LIMNER_BENCH_ONLY=10000_1920x1080` runs only the sizes whose name
//!   (`{triangles}_{w}x{h}`) contains it;
//! - `LIMNER_BENCH_FRAMES=N` times N interleaved frames instead of 30 (for a quick check:
//!   BENCHMARK.md wants at least 30 for numbers);
//! - `LIMNER_BENCH_DUMP=1` writes each renderer's last frame to `target/bench-frames/`;
//! - `LIMNER_BENCH_ORDER=fixed` runs each interleaved frame's renderers in one fixed order
//!   instead of the changing ones (see `frame_order`).

use criterion::{Criterion, criterion_group, criterion_main};
use glam::{Mat4, Vec3};
use limner::Backend;
use limner::engine::App;
use limner::scenes::{Animated, spheres_camera, spheres_segments};
use std::hint::black_box;
use std::time::{Duration, Instant};

#[path = "peers/wgpu_phong.rs"]
mod wgpu_phong;

const SIZES: [(usize, u32, u32); 4] = [
    (10_000, 1920, 1080),
    (102_400, 1920, 1080),
    (1_000_000, 1920, 1080),
    (102_400, 640, 480),
];

fn limner_scene(backend: Backend, triangles: usize, w: u32, h: u32) -> Option<(App, Animated)> {
    let mut app = match limner::app(w, h, backend) {
        Ok(app) => app,
        Err(e) => {
            eprintln!("{backend} backend unavailable: {e}");
            return None;
        }
    };
    app.set_profiling(false);
    let animated = limner::scenes::by_name("spheres", &mut app, triangles).ok()?;
    Some((app, animated))
}

/// The peers' camera in frame `f` (BENCHMARK.md): view-projection matrix and eye.
fn spheres_view(f: u64, w: u32, h: u32) -> (Mat4, Vec3) {
    let camera = spheres_camera(f);
    let proj = glam::camera::rh::proj::directx::perspective(
        45f32.to_radians(),
        w as f32 / h as f32,
        0.1,
        100.0,
    );
    (proj * camera.to_matrix().inverse(), camera.translation)
}

/// Whether the 4× MSAA group runs (`LIMNER_BENCH_MSAA=0` leaves it out).
fn msaa_group() -> bool {
    std::env::var("LIMNER_BENCH_MSAA").map_or(true, |v| v != "0")
}

/// The CPU pipeline on the scene with 4× MSAA (`limner bench --msaa 4`).
fn limner_msaa_scene(triangles: usize, w: u32, h: u32) -> Option<(App, Animated)> {
    let (mut app, animated) = limner_scene(Backend::Cpu, triangles, w, h)?;
    app.set_antialiasing(limner::engine::Antialiasing::msaa(4).unwrap());
    Some((app, animated))
}

fn limner_frame(app: &mut App, animated: &Animated, f: u64) -> usize {
    animated.advance(app, f).unwrap();
    app.render().unwrap().color().len()
}

/// The peer: the same scene through `euc` (single-threaded, forward shading, the
/// benchmark's Blinn-Phong formula in its fragment shader).
mod peer {
    use super::*;
    use euc::{Pipeline, buffer::Buffer2d, rasterizer};

    pub struct Euc {
        pub color: Buffer2d<u32>,
        pub depth: Buffer2d<f32>,
        /// Per sphere: albedo and world-space (position, normal) triangle-list vertices.
        spheres: Vec<([f32; 3], Vec<Vertex>)>,
        size: (u32, u32),
    }

    struct Sphere<'a> {
        view_proj: Mat4,
        eye: Vec3,
        albedo: &'a [f32; 3],
    }

    type Attr = ((f32, f32, f32), (f32, f32, f32));
    /// World-space position and normal.
    type Vertex = ([f32; 3], [f32; 3]);

    impl Pipeline for Sphere<'_> {
        type Vertex = Vertex;
        type VsOut = Attr;
        type Pixel = u32;

        #[inline(always)]
        fn vert(&self, (p, n): &Self::Vertex) -> ([f32; 4], Attr) {
            let clip = self.view_proj * Vec3::from(*p).extend(1.0);
            (clip.to_array(), ((p[0], p[1], p[2]), (n[0], n[1], n[2])))
        }

        #[inline(always)]
        fn frag(&self, ((px, py, pz), (nx, ny, nz)): &Attr) -> u32 {
            let n = Vec3::new(*nx, *ny, *nz).normalize();
            let l = Vec3::new(0.4, 1.0, 0.3).normalize();
            let v = (self.eye - Vec3::new(*px, *py, *pz)).normalize();
            let n_dot_l = n.dot(l).max(0.0);
            let spec = if n_dot_l > 0.0 {
                0.5 * n.dot((l + v).normalize()).max(0.0).powi(32)
            } else {
                0.0
            };
            let c = Vec3::from(*self.albedo) * (0.08 + 0.92 * n_dot_l) + Vec3::splat(spec);
            let b = |x: f32| (x.clamp(0.0, 1.0) * 255.0 + 0.5) as u32;
            b(c.x) | b(c.y) << 8 | b(c.z) << 16 | 255 << 24
        }
    }

    impl Euc {
        pub fn new(triangles: usize, w: u32, h: u32) -> Self {
            let seg = spheres_segments(triangles);
            let mesh = limner::prelude::shapes::uv_sphere(0.42, seg, seg / 2 + 1).unwrap();
            let mut spheres = Vec::new();
            for i in 0..10u32 {
                for j in 0..10u32 {
                    let albedo = [
                        0.25 + 0.7 * i as f32 / 9.0,
                        0.35 + 0.3 * ((i + j) % 3) as f32 / 2.0,
                        0.25 + 0.7 * j as f32 / 9.0,
                    ];
                    let center = Vec3::new(i as f32 - 4.5, 0.42, j as f32 - 4.5);
                    let vertices = mesh
                        .indices()
                        .iter()
                        .map(|&k| {
                            let k = k as usize;
                            (
                                (mesh.positions()[k] + center).to_array(),
                                mesh.normals()[k].to_array(),
                            )
                        })
                        .collect();
                    spheres.push((albedo, vertices));
                }
            }
            let size = [w as usize, h as usize];
            Self {
                color: Buffer2d::new(size, 0),
                depth: Buffer2d::new(size, 1.0),
                spheres,
                size: (w, h),
            }
        }

        pub fn frame(&mut self, f: u64) -> usize {
            let (w, h) = self.size;
            let (view_proj, eye) = spheres_view(f, w, h);
            use euc::Target;
            self.color.clear(0x14_0d_0d | 255 << 24); // clear color (0.05, 0.05, 0.08) as UNORM
            self.depth.clear(1.0);
            for (albedo, vertices) in &self.spheres {
                Sphere {
                    view_proj,
                    eye,
                    albedo,
                }
                .draw::<rasterizer::Triangles<_, rasterizer::BackfaceCullingEnabled>, _>(
                    vertices,
                    &mut self.color,
                    Some(&mut self.depth),
                );
            }
            // Tightly packed RGBA8 bytes, like the other renderers deliver.
            let pixels: &[u32] = self.color.as_ref();
            pixels.len() * 4
        }
    }
}

fn median(mut v: Vec<Duration>) -> Duration {
    v.sort();
    v[v.len() / 2]
}

fn p95(mut v: Vec<Duration>) -> Duration {
    v.sort();
    v[((0.95 * v.len() as f64).ceil() as usize).clamp(1, v.len()) - 1]
}

/// The order of the six renderers in interleaved frame `f`: six orders in turn, chosen so
/// that over any six consecutive frames every renderer follows every other exactly once
/// (across frame boundaries too) and itself once. A fixed order made each renderer always
/// follow the same one, and what a frame costs depends on what ran before it: the frame
/// after the single-threaded `euc` one took up to 32 % longer than back to back (the host
/// seems slow to run the second virtual CPU again), a penalty one renderer alone paid.
/// `LIMNER_BENCH_ORDER=fixed` restores the fixed order (CPU, GPU, wgpu-phong, euc, then the
/// MSAA group), for comparison with earlier tables.
fn frame_order(f: u64) -> [usize; 6] {
    const ORDERS: [[usize; 6]; 6] = [
        [0, 1, 2, 3, 4, 5],
        [5, 0, 2, 1, 4, 3],
        [3, 0, 4, 1, 5, 2],
        [2, 4, 0, 3, 5, 1],
        [1, 3, 2, 0, 5, 4],
        [4, 2, 5, 3, 1, 0],
    ];
    ORDERS[(f % 6) as usize]
}

/// Whether six consecutive frames of [`frame_order`] make each renderer follow every
/// renderer (itself included) exactly once.
fn orders_are_balanced() -> bool {
    let sequence: Vec<usize> = (0..7).flat_map(frame_order).collect();
    let mut follows = [[0u32; 6]; 6];
    for pair in sequence[..37].windows(2) {
        follows[pair[1]][pair[0]] += 1;
    }
    follows.iter().flatten().all(|&n| n == 1)
}

/// Frames alternate between the renderers, in an order that changes from frame to frame
/// ([`frame_order`]); 3 warm-up frames, then 30 timed (`LIMNER_BENCH_FRAMES`).
fn interleaved(triangles: usize, w: u32, h: u32) {
    let timed = std::env::var("LIMNER_BENCH_FRAMES")
        .ok()
        .and_then(|v| v.parse::<u64>().ok())
        .filter(|&n| n > 0)
        .unwrap_or(30);
    let msaa = msaa_group();
    let mut cpu = limner_scene(Backend::Cpu, triangles, w, h);
    let mut gpu = limner_scene(Backend::Gpu, triangles, w, h);
    let mut phong = wgpu_phong::WgpuPhong::new(triangles, w, h);
    let mut euc = peer::Euc::new(triangles, w, h);
    let mut cpu_msaa = msaa.then(|| limner_msaa_scene(triangles, w, h)).flatten();
    let mut phong_msaa = msaa
        .then(|| wgpu_phong::WgpuPhong::with_samples(triangles, w, h, 4))
        .flatten();
    let mut times: [Vec<Duration>; 6] = Default::default();
    let fixed_order = std::env::var("LIMNER_BENCH_ORDER").is_ok_and(|v| v == "fixed");
    assert!(orders_are_balanced(), "frame_order lost its balance");
    for f in 0..3 + timed {
        let mut time = |k: usize, run: &mut dyn FnMut() -> usize| {
            let t = Instant::now();
            black_box(run());
            if f >= 3 {
                times[k].push(t.elapsed());
            }
        };
        // The first of the orders is the fixed one.
        let order = frame_order(if fixed_order { 0 } else { f });
        for k in order {
            match k {
                0 => {
                    if let Some((app, a)) = cpu.as_mut() {
                        time(0, &mut || limner_frame(app, a, f));
                    }
                }
                1 => {
                    if let Some((app, a)) = gpu.as_mut() {
                        time(1, &mut || limner_frame(app, a, f));
                    }
                }
                2 => {
                    if let Some(phong) = phong.as_mut() {
                        time(2, &mut || phong.frame(f));
                    }
                }
                3 => time(3, &mut || euc.frame(f)),
                4 => {
                    if let Some((app, a)) = cpu_msaa.as_mut() {
                        time(4, &mut || limner_frame(app, a, f));
                    }
                }
                _ => {
                    if let Some(phong) = phong_msaa.as_mut() {
                        time(5, &mut || phong.frame(f));
                    }
                }
            }
        }
    }
    // LIMNER_BENCH_DUMP=1 writes the last frame of each renderer, to see they draw the same.
    if std::env::var_os("LIMNER_BENCH_DUMP").is_some() {
        let dir = std::path::Path::new("target/bench-frames");
        std::fs::create_dir_all(dir).unwrap();
        let tag = format!("{triangles}_{w}x{h}");
        for (name, app) in [("cpu", &cpu), ("gpu", &gpu), ("cpu-msaa4", &cpu_msaa)] {
            if let Some((app, _)) = app {
                app.frame()
                    .save_png(dir.join(format!("{tag}_limner-{name}.png")))
                    .unwrap();
            }
        }
        for (name, phong) in [("wgpu-phong", &phong), ("wgpu-phong-msaa4", &phong_msaa)] {
            if let Some(phong) = phong {
                let path = dir.join(format!("{tag}_{name}.png"));
                image::save_buffer(path, &phong.pixels, w, h, image::ColorType::Rgba8).unwrap();
            }
        }
        let bytes: Vec<u8> = euc
            .color
            .as_ref()
            .iter()
            .flat_map(|p| p.to_le_bytes())
            .collect();
        image::save_buffer(
            dir.join(format!("{tag}_euc.png")),
            &bytes,
            w,
            h,
            image::ColorType::Rgba8,
        )
        .unwrap();
    }
    let ms = |d: Duration| d.as_secs_f64() * 1e3;
    let names = ["limner-cpu", "limner-gpu", "wgpu-phong", "euc"];
    println!("spheres {triangles} triangles, {w}x{h} (median / p95 ms per frame):");
    for (name, t) in names.iter().zip(&times) {
        if !t.is_empty() {
            println!(
                "  {name:<12} {:>9.2} {:>9.2}",
                ms(median(t.clone())),
                ms(p95(t.clone()))
            );
        }
    }
    let med = |k: usize| (!times[k].is_empty()).then(|| ms(median(times[k].clone())));
    let cpu_ms = med(0);
    for (k, name) in [(1, "limner-gpu"), (2, "wgpu-phong"), (3, "euc")] {
        if let (Some(c), false) = (cpu_ms, times[k].is_empty()) {
            println!(
                "  limner-cpu / {name} = {:.2}",
                c / ms(median(times[k].clone()))
            );
        }
    }
    // The MSAA group after the usual lines (scripts read the eight lines after `spheres`).
    for (k, name) in [(4, "cpu-msaa4"), (5, "wgpu-phong-msaa4")] {
        if !times[k].is_empty() {
            println!(
                "  {name:<16} {:>9.2} {:>9.2}",
                ms(median(times[k].clone())),
                ms(p95(times[k].clone()))
            );
        }
    }
    let ratios = [
        (4, 5, "cpu-msaa4 / wgpu-phong-msaa4"),
        (4, 0, "cpu-msaa4 / cpu-1x"),
        (5, 2, "wgpu-phong-msaa4 / wgpu-phong-1x"),
    ];
    for (a, b, name) in ratios {
        if let (Some(a), Some(b)) = (med(a), med(b)) {
            println!("  {name} = {:.2}", a / b);
        }
    }
}

fn frame(c: &mut Criterion) {
    let only = std::env::var("LIMNER_BENCH_ONLY").unwrap_or_default();
    for (triangles, w, h) in SIZES {
        if !format!("{triangles}_{w}x{h}").contains(&only) {
            continue;
        }
        let mut group = c.benchmark_group(format!("frame/spheres_{triangles}_{w}x{h}"));
        group
            .sample_size(10)
            .measurement_time(Duration::from_secs(4));
        for backend in [Backend::Cpu, Backend::Gpu] {
            let Some((mut app, animated)) = limner_scene(backend, triangles, w, h) else {
                continue;
            };
            let mut f = 0;
            group.bench_function(format!("limner-{backend}"), |b| {
                b.iter(|| {
                    f += 1;
                    black_box(limner_frame(&mut app, &animated, f))
                })
            });
        }
        if let Some(mut phong) = wgpu_phong::WgpuPhong::new(triangles, w, h) {
            eprintln!("wgpu-phong peer on {}", phong.adapter);
            let mut f = 0;
            group.bench_function("wgpu-phong", |b| {
                b.iter(|| {
                    f += 1;
                    black_box(phong.frame(f))
                })
            });
        }
        let mut euc = peer::Euc::new(triangles, w, h);
        let mut f = 0;
        group.bench_function("euc", |b| {
            b.iter(|| {
                f += 1;
                black_box(euc.frame(f))
            })
        });
        if msaa_group() {
            if let Some((mut app, animated)) = limner_msaa_scene(triangles, w, h) {
                let mut f = 0;
                group.bench_function("limner-cpu-msaa4", |b| {
                    b.iter(|| {
                        f += 1;
                        black_box(limner_frame(&mut app, &animated, f))
                    })
                });
            }
            if let Some(mut phong) = wgpu_phong::WgpuPhong::with_samples(triangles, w, h, 4) {
                let mut f = 0;
                group.bench_function("wgpu-phong-msaa4", |b| {
                    b.iter(|| {
                        f += 1;
                        black_box(phong.frame(f))
                    })
                });
            }
        }
        group.finish();
        interleaved(triangles, w, h);
    }
}

criterion_group!(benches, frame);
criterion_main!(benches);
