//! **The testing kit**: golden images, tolerances, failure images and probes for rendering
//! tests, usable from any crate's `tests/` (limner's own image tests use nothing else).
//!
//! ```no_run
//! use limner::prelude::*;
//! use limner::testing::{self, Tolerance};
//!
//! let mut app = testing::test_app(160, 120)?;          // CPU, fixed 1/60 s timestep
//! let cube = app.add_mesh(shapes::cube(1.0)?);
//! let red = app.add_material(Material::from_color(Vec4::new(0.8, 0.1, 0.1, 1.0)));
//! let e = app.spawn((Mesh3d(cube), MeshMaterial(red), Transform::IDENTITY));
//! app.spawn((Camera::perspective(0.8, 0.1, 100.0)?, Transform::from_xyz(0.0, 1.0, 4.0).looking_at(Vec3::ZERO, Vec3::Y)));
//! let frame = app.render()?.clone();
//! testing::assert_golden(&frame, "tests/golden/red_cube.png", Tolerance::pixels_over(2, 0.001));
//! assert!(testing::entity_bounds(&mut app, e)?.is_some());
//! # Ok::<(), limner::LimnerError>(())
//! ```
//!
//! - [`assert_golden`] / [`Golden`]: a frame against a reference PNG; on failure
//!   `actual.png`, `expected.png` and `diff.png` under
//!   `target/limner-golden/<test>/<reference>/` (in `CARGO_TARGET_DIR` when set), their
//!   paths in the message. `LIMNER_BLESS=1` writes the references; a missing one fails.
//! - [`Tolerance`]: `exact()`, `max_channel(m)`, `pixels_over(threshold, share)`,
//!   `flip_mean(m)` (ꟻLIP, via the `nv-flip` crate), combined with `.and(…)`; every bound
//!   inclusive.
//! - [`Comparison`]: the measurements themselves (also what `limner diff` prints).
//! - Probes: [`color_at`], [`depth_at`], [`covered_pixels`], [`entity_mask`],
//!   [`entity_bounds`]; counters come from `app.stats()`.
//! - Determinism: [`test_app`] (fixed timestep), [`Rng`] (seeded).

mod compare;
mod golden;
mod probe;
mod tolerance;

pub use compare::{Comparison, Pixels, Verdict, difference_image};
pub use golden::{
    FailureImages, Golden, GoldenError, assert_golden, blessing, current_test_name,
    failure_images_in, output_dir, read_png, write_failure_images, write_png,
};
pub use probe::{
    PixelMask, PixelRect, color_at, covered_pixels, depth_at, entity_bounds, entity_mask,
};
pub use tolerance::{Bound, Tolerance};

/// The fixed timestep of [`test_app`]: 1/60 s.
pub const TEST_TIMESTEP: f64 = 1.0 / 60.0;

/// A CPU [`limner_engine::App`] for tests: fixed timestep of [`TEST_TIMESTEP`] (frames at
/// the same time are identical whatever steps `update` is given) and one worker thread
/// (frames are identical at any thread count; one keeps parallel tests from competing).
pub fn test_app(width: u32, height: u32) -> limner_engine::Result<limner_engine::App> {
    let mut app = crate::cpu_app(width, height)?;
    app.set_fixed_timestep(Some(TEST_TIMESTEP))?;
    app.set_threads(1)?;
    Ok(app)
}

/// A small seeded random number generator (SplitMix64) for building test scenes: the
/// same seed gives the same numbers on every machine and version.
#[derive(Debug, Clone)]
pub struct Rng(crate::systems::modeling::lsystem::SplitMix64);

impl Rng {
    /// A generator from `seed`.
    pub fn seeded(seed: u64) -> Self {
        Self(crate::systems::modeling::lsystem::SplitMix64(seed))
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0.next_u64()
    }

    /// A float uniform in `[lo, hi)`.
    pub fn range(&mut self, lo: f32, hi: f32) -> f32 {
        let unit = (self.next_u64() >> 40) as f32 / (1u64 << 24) as f32;
        lo + (hi - lo) * unit
    }

    /// A position in 1/256 pixel (the rasterizers' 24.8 fixed point) in `[lo, hi)` pixels
    /// (`lo < hi`): screen points that both backends see exactly.
    pub fn subpixel(&mut self, lo: i32, hi: i32) -> i32 {
        let span = (i64::from(hi) - i64::from(lo)) as u64 * 256;
        (i64::from(lo) * 256 + (self.next_u64() % span) as i64) as i32
    }
}
