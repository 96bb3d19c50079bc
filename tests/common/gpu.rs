//! The GPU backend in tests: opening it (skipping without an adapter unless CI requires
//! one), rendering one scene on both backends, and the cross-check tolerance.

use limner::prelude::*;
use limner::{Backend, LimnerError};

/// The GPU backend at this size, or `None` (skip) without an adapter unless
/// `LIMNER_REQUIRE_GPU=1`.
pub fn gpu_app(width: u32, height: u32) -> Option<App> {
    match limner::app(width, height, Backend::Gpu) {
        Ok(app) => Some(app),
        Err(e @ LimnerError::NoGpuAdapter { .. }) => {
            if std::env::var("LIMNER_REQUIRE_GPU").is_ok_and(|v| v == "1") {
                panic!("LIMNER_REQUIRE_GPU=1 but the GPU backend is unavailable: {e}");
            }
            eprintln!("skipping GPU cross-check: {e}");
            None
        }
        Err(e) => panic!("GPU backend failed: {e}"),
    }
}

/// Renders the scene `build` makes on both backends.
pub fn both(width: u32, height: u32, build: impl Fn(&mut App)) -> Option<(Frame, Frame)> {
    let mut gpu = gpu_app(width, height)?;
    let mut cpu = limner::cpu_app(width, height).unwrap();
    build(&mut cpu);
    build(&mut gpu);
    let c = cpu.render().unwrap().clone();
    let g = gpu.render().unwrap().clone();
    Some((c, g))
}

/// Writes the two frames and an amplified difference image for a failed comparison.
pub fn dump(name: &str, cpu: &Frame, gpu: &Frame) -> String {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("crosscheck");
    std::fs::create_dir_all(&dir).unwrap();
    cpu.save_png(dir.join(format!("{name}_cpu.png"))).unwrap();
    gpu.save_png(dir.join(format!("{name}_gpu.png"))).unwrap();
    let pixels: Vec<u8> = cpu
        .color()
        .chunks(4)
        .zip(gpu.color().chunks(4))
        .flat_map(|(a, b)| {
            let m = (0..3).map(|i| a[i].abs_diff(b[i])).max().unwrap();
            let v = m.saturating_mul(16);
            [v, v, v, 255]
        })
        .collect();
    image::save_buffer(
        dir.join(format!("{name}_diff.png")),
        &pixels,
        cpu.width(),
        cpu.height(),
        image::ColorType::Rgba8,
    )
    .unwrap();
    format!("images in {}", dir.display())
}

/// Asserts the cross-check tolerance: at least 99.9 % of pixels within 2/255.
pub fn assert_close(name: &str, cpu: &Frame, gpu: &Frame) {
    let d = super::ImageDiff::of(cpu.color(), gpu.color(), 2);
    let share = d.share();
    if share < 0.999 {
        let where_ = dump(name, cpu, gpu);
        panic!(
            "{name}: {:.3} % of pixels within 2/255 (max difference {}); {where_}",
            100.0 * share,
            d.max
        );
    }
}
