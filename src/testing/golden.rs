//! Golden-image checks: a frame compared with a reference PNG, failure images written
//! where a developer finds them, and `LIMNER_BLESS=1` to (re)write references.

use super::compare::{Comparison, Pixels, Verdict, difference_image};
use super::tolerance::Tolerance;
use limner_engine::{Frame, LimnerError};
use std::path::{Path, PathBuf};

/// Why a golden check did not pass.
#[derive(Debug, thiserror::Error)]
pub enum GoldenError {
    /// There is no reference image yet (it never passes silently).
    #[error(
        "golden reference {} does not exist; the rendered frame is in {}. Run the test with \
         LIMNER_BLESS=1 to write it as the reference (and commit it)",
        reference.display(), actual.display()
    )]
    MissingReference {
        /// The reference that was looked for.
        reference: PathBuf,
        /// Where the frame was written.
        actual: PathBuf,
    },
    /// The reference has another size than the frame.
    #[error(
        "golden {}: the frame is {}x{} but the reference is {}x{}; actual: {}, expected: {} \
         (LIMNER_BLESS=1 rewrites the reference after a deliberate change)",
        reference.display(), actual_size.0, actual_size.1, expected_size.0, expected_size.1,
        images.actual.display(), images.expected.display()
    )]
    SizeMismatch {
        /// The reference.
        reference: PathBuf,
        /// The frame's size.
        actual_size: (u32, u32),
        /// The reference's size.
        expected_size: (u32, u32),
        /// Where the images were written.
        images: Box<FailureImages>,
    },
    /// The frame is outside the tolerance.
    #[error(
        "golden {} outside tolerance {tolerance}:\n  {}\n  measured: {}\n  actual:   {}\n  \
         expected: {}\n  diff:     {}\n(LIMNER_BLESS=1 rewrites the reference after a deliberate change)",
        reference.display(),
        failed.iter().map(|v| v.to_string()).collect::<Vec<_>>().join("\n  "),
        comparison.summary(),
        images.actual.display(), images.expected.display(), images.diff.display()
    )]
    Mismatch {
        /// The reference.
        reference: PathBuf,
        /// The tolerance checked.
        tolerance: Tolerance,
        /// The bounds that failed.
        failed: Vec<Verdict>,
        /// All measurements.
        comparison: Box<Comparison>,
        /// Where the images were written.
        images: Box<FailureImages>,
    },
    /// The reference could not be read, or an image could not be written.
    #[error(transparent)]
    Io(#[from] LimnerError),
}

/// The three images a failed check leaves behind.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FailureImages {
    /// The frame that was rendered.
    pub actual: PathBuf,
    /// A copy of the reference.
    pub expected: PathBuf,
    /// The false-color difference ([`super::difference_image`]).
    pub diff: PathBuf,
}

/// A check of frames against one reference PNG.
///
/// ```no_run
/// use limner::testing::{Golden, Tolerance};
/// # let app = limner::cpu_app(4, 4).unwrap();
/// # let frame = app.frame();
/// let comparison = Golden::new("tests/golden/cube.png")
///     .tolerance(Tolerance::pixels_over(2, 0.001))
///     .check(frame)?;
/// println!("{}", comparison.summary());
/// # Ok::<(), limner::testing::GoldenError>(())
/// ```
#[derive(Debug, Clone)]
pub struct Golden {
    reference: PathBuf,
    tolerance: Tolerance,
    name: Option<String>,
    bless: Option<bool>,
}

impl Golden {
    /// A check against `reference` (relative paths are relative to the working directory,
    /// which `cargo test` sets to the package root), exact by default.
    pub fn new(reference: impl AsRef<Path>) -> Self {
        Self {
            reference: reference.as_ref().to_owned(),
            tolerance: Tolerance::exact(),
            name: None,
            bless: None,
        }
    }

    /// The tolerance to check.
    pub fn tolerance(mut self, tolerance: Tolerance) -> Self {
        self.tolerance = tolerance;
        self
    }

    /// The folder under `target/limner-golden/` for failure images (default: the running
    /// test's name, from its thread).
    pub fn test_name(mut self, name: impl Into<String>) -> Self {
        self.name = Some(name.into());
        self
    }

    /// Whether [`Golden::check`] writes the reference instead of comparing (default: when
    /// `LIMNER_BLESS=1` is set).
    pub fn bless(mut self, bless: bool) -> Self {
        self.bless = Some(bless);
        self
    }

    /// Compares `frame` with the reference. With `LIMNER_BLESS=1` the frame is written as
    /// the reference instead (and the comparison with itself returned).
    pub fn check(&self, frame: &Frame) -> Result<Comparison, GoldenError> {
        self.check_pixels(frame.into())
    }

    /// [`Golden::check`] of any RGBA8 image.
    pub fn check_pixels(&self, actual: Pixels<'_>) -> Result<Comparison, GoldenError> {
        if self.bless.unwrap_or_else(blessing) {
            write_png(&self.reference, actual)?;
            eprintln!("LIMNER_BLESS=1: wrote {}", self.reference.display());
            return Ok(Comparison::measure(actual, actual).expect("an image equals itself"));
        }
        let images = self.failure_images();
        if !self.reference.exists() {
            write_png(&images.actual, actual)?;
            eprintln!(
                "golden: missing reference; frame written to {}",
                images.actual.display()
            );
            return Err(GoldenError::MissingReference {
                reference: self.reference.clone(),
                actual: images.actual,
            });
        }
        let expected = read_png(&self.reference)?;
        let expected_pixels = Pixels::from(&expected);
        let Some(mut comparison) = Comparison::measure(actual, expected_pixels) else {
            write_png(&images.actual, actual)?;
            write_png(&images.expected, expected_pixels)?;
            return Err(GoldenError::SizeMismatch {
                reference: self.reference.clone(),
                actual_size: (actual.width, actual.height),
                expected_size: expected.dimensions(),
                images: Box::new(images),
            });
        };
        let verdicts = comparison.check(&self.tolerance, actual, expected_pixels);
        let failed: Vec<Verdict> = verdicts.into_iter().filter(|v| !v.passed).collect();
        if failed.is_empty() {
            return Ok(comparison);
        }
        write_failure_images(&images, actual, expected_pixels, |_| true)?;
        eprintln!(
            "golden {}: failure images in {}",
            self.reference.display(),
            images.diff.parent().unwrap_or(Path::new(".")).display()
        );
        Err(GoldenError::Mismatch {
            reference: self.reference.clone(),
            tolerance: self.tolerance.clone(),
            failed,
            comparison: Box::new(comparison),
            images: Box::new(images),
        })
    }

    /// Where this check's failure images go: `<target>/limner-golden/<test>/<reference
    /// stem>/{actual,expected,diff}.png` (one folder per reference, so that several goldens
    /// of one test keep theirs apart).
    pub fn failure_images(&self) -> FailureImages {
        let test = self.name.clone().unwrap_or_else(current_test_name);
        let stem = self
            .reference
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "golden".into());
        failure_images_in(&output_dir().join(sanitize(&test)).join(sanitize(&stem)))
    }
}

/// Checks `frame` against the reference PNG at `reference` within `tolerance`; panics with
/// the failed bounds (metric, measured value, bound) and the paths of the actual, expected
/// and difference images. `LIMNER_BLESS=1` writes the reference instead; a missing
/// reference fails.
#[track_caller]
pub fn assert_golden(frame: &Frame, reference: impl AsRef<Path>, tolerance: Tolerance) {
    if let Err(e) = Golden::new(reference).tolerance(tolerance).check(frame) {
        panic!("{e}");
    }
}

/// Whether `LIMNER_BLESS=1` is set.
pub fn blessing() -> bool {
    std::env::var("LIMNER_BLESS").is_ok_and(|v| v == "1")
}

/// The three file names in `dir`.
pub fn failure_images_in(dir: &Path) -> FailureImages {
    FailureImages {
        actual: dir.join("actual.png"),
        expected: dir.join("expected.png"),
        diff: dir.join("diff.png"),
    }
}

/// Writes the actual, expected and difference images (`selected` as for
/// [`difference_image`]).
pub fn write_failure_images(
    images: &FailureImages,
    actual: Pixels<'_>,
    expected: Pixels<'_>,
    selected: impl FnMut(usize) -> bool,
) -> Result<(), LimnerError> {
    write_png(&images.actual, actual)?;
    write_png(&images.expected, expected)?;
    let diff = difference_image(actual, expected, selected);
    write_png(&images.diff, (&diff).into())
}

/// `target/limner-golden`: in `CARGO_TARGET_DIR` when set, else the `target` folder the
/// running executable was built in (found by cargo's `CACHEDIR.TAG`), else `./target`.
pub fn output_dir() -> PathBuf {
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .or_else(|| {
            let exe = std::env::current_exe().ok()?;
            exe.ancestors()
                .find(|d| d.join("CACHEDIR.TAG").is_file())
                .map(Path::to_owned)
        })
        .unwrap_or_else(|| PathBuf::from("target"));
    target.join("limner-golden")
}

/// The running test's name: libtest names each test's thread after it.
pub fn current_test_name() -> String {
    match std::thread::current().name() {
        Some(name) if name != "main" => name.to_string(),
        _ => "main".into(),
    }
}

/// A path component from a test name (`a::b` → `a-b`; anything odd → `_`).
fn sanitize(name: &str) -> String {
    name.replace("::", "-")
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || "-_.".contains(c) {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// Writes an RGBA8 PNG, creating its folder.
pub fn write_png(path: &Path, pixels: Pixels<'_>) -> Result<(), LimnerError> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| LimnerError::Io {
            path: dir.to_owned(),
            message: e.to_string(),
        })?;
    }
    image::save_buffer_with_format(
        path,
        pixels.rgba,
        pixels.width,
        pixels.height,
        image::ExtendedColorType::Rgba8,
        image::ImageFormat::Png,
    )
    .map_err(|e| LimnerError::from_image(path, e))
}

/// Reads any image file as RGBA8.
pub fn read_png(path: &Path) -> Result<image::RgbaImage, LimnerError> {
    Ok(image::open(path)
        .map_err(|e| LimnerError::from_image(path, e))?
        .to_rgba8())
}
