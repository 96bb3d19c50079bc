//! The GPU backend in tests: opening it (skipping without an adapter unless CI requires
//! one), rendering one scene on both backends, and the cross-check tolerance.

use limner::prelude::*;
use limner::testing::{self, Comparison, Tolerance};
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

/// Writes the two frames and their difference image for a failed comparison (the kit's
/// failure images: `actual` is the GPU frame, `expected` the CPU one) and says where.
pub fn dump(name: &str, cpu: &Frame, gpu: &Frame) -> String {
    let dir = testing::output_dir().join("crosscheck").join(name);
    let images = testing::failure_images_in(&dir);
    testing::write_failure_images(&images, gpu.into(), cpu.into(), |_| true).unwrap();
    format!(
        "GPU frame {}, CPU frame {}, difference {}",
        images.actual.display(),
        images.expected.display(),
        images.diff.display()
    )
}

/// Asserts the cross-check tolerance: at most 0.1 % of pixels over 2/255.
pub fn assert_close(name: &str, cpu: &Frame, gpu: &Frame) {
    assert_within(name, cpu, gpu, &Tolerance::pixels_over(2, 0.001));
}

/// Asserts that the GPU frame is within `tolerance` of the CPU one; on failure writes
/// both and their difference ([`dump`]) and names the failed bounds.
pub fn assert_within(name: &str, cpu: &Frame, gpu: &Frame, tolerance: &Tolerance) {
    let mut c = Comparison::measure(gpu.into(), cpu.into()).expect("frames of one size");
    let failed: Vec<String> = c
        .check(tolerance, gpu.into(), cpu.into())
        .into_iter()
        .filter(|v| !v.passed)
        .map(|v| v.to_string())
        .collect();
    if !failed.is_empty() {
        let where_ = dump(name, cpu, gpu);
        panic!("{name}: {}; {}; {where_}", failed.join("; "), c.summary());
    }
}
