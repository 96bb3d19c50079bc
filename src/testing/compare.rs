//! Measuring how two RGBA8 images differ, checking the measurements against a
//! [`Tolerance`], and drawing the difference. The one comparison of the project: golden
//! tests, the CPU/GPU cross-checks and `limner diff` all use it.

use super::tolerance::{Bound, Tolerance};
use limner_engine::Frame;
use std::fmt;

/// A tightly packed RGBA8 image, borrowed: a [`Frame`]'s color or a decoded PNG.
#[derive(Debug, Clone, Copy)]
pub struct Pixels<'a> {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// `width × height × 4` bytes, row-major, RGBA.
    pub rgba: &'a [u8],
}

impl<'a> From<&'a Frame> for Pixels<'a> {
    fn from(frame: &'a Frame) -> Self {
        Self {
            width: frame.width(),
            height: frame.height(),
            rgba: frame.color(),
        }
    }
}

impl<'a> From<&'a image::RgbaImage> for Pixels<'a> {
    fn from(image: &'a image::RgbaImage) -> Self {
        Self {
            width: image.width(),
            height: image.height(),
            rgba: image.as_raw(),
        }
    }
}

/// How two images of the same size differ.
#[derive(Debug, Clone, PartialEq)]
pub struct Comparison {
    /// Width of both images.
    pub width: u32,
    /// Height of both images.
    pub height: u32,
    /// Pixels compared (all of them, or those a mask selected).
    pub pixels: usize,
    /// The largest difference of any channel of any compared pixel.
    pub max_channel: u8,
    /// `histogram[d]`: compared pixels whose largest channel difference is `d`.
    histogram: Box<[usize; 256]>,
    /// The mean ꟻLIP error, when it was computed (a tolerance with `flip_mean`, or asked for).
    pub flip_mean: Option<f32>,
}

impl Comparison {
    /// Compares every pixel of `actual` and `expected`; `None` when their sizes differ.
    pub fn measure(actual: Pixels<'_>, expected: Pixels<'_>) -> Option<Self> {
        Self::measure_where(actual, expected, |_| true)
    }

    /// Compares the pixels `selected(index)` chooses (index = `y · width + x`).
    pub fn measure_where(
        actual: Pixels<'_>,
        expected: Pixels<'_>,
        mut selected: impl FnMut(usize) -> bool,
    ) -> Option<Self> {
        if (actual.width, actual.height) != (expected.width, expected.height)
            || actual.rgba.len() != expected.rgba.len()
            || actual.rgba.len() != actual.width as usize * actual.height as usize * 4
        {
            return None;
        }
        let mut histogram = Box::new([0usize; 256]);
        let mut pixels = 0;
        for (i, (a, b)) in actual
            .rgba
            .chunks_exact(4)
            .zip(expected.rgba.chunks_exact(4))
            .enumerate()
        {
            if selected(i) {
                histogram[usize::from(channel_difference(a, b))] += 1;
                pixels += 1;
            }
        }
        let max_channel = histogram.iter().rposition(|&n| n > 0).unwrap_or(0) as u8;
        Some(Self {
            width: actual.width,
            height: actual.height,
            pixels,
            max_channel,
            histogram,
            flip_mean: None,
        })
    }

    /// Adds the mean ꟻLIP error of the whole images (RGB; alpha is not part of ꟻLIP).
    pub fn with_flip(mut self, actual: Pixels<'_>, expected: Pixels<'_>) -> Self {
        self.flip_mean = Some(flip_mean(actual, expected));
        self
    }

    /// Compared pixels with a channel differing by more than `threshold`.
    pub fn pixels_over(&self, threshold: u8) -> usize {
        self.histogram[usize::from(threshold) + 1..].iter().sum()
    }

    /// [`Comparison::pixels_over`] as a share of the compared pixels (0 when none were).
    pub fn share_over(&self, threshold: u8) -> f64 {
        if self.pixels == 0 {
            0.0
        } else {
            self.pixels_over(threshold) as f64 / self.pixels as f64
        }
    }

    /// Checks every bound of `tolerance`, computing ꟻLIP first where one needs it and
    /// this comparison has none yet.
    pub fn check(
        &mut self,
        tolerance: &Tolerance,
        actual: Pixels<'_>,
        expected: Pixels<'_>,
    ) -> Vec<Verdict> {
        let wants_flip = tolerance
            .bounds()
            .iter()
            .any(|b| matches!(b, Bound::FlipMean(_)));
        if wants_flip && self.flip_mean.is_none() {
            self.flip_mean = Some(flip_mean(actual, expected));
        }
        tolerance
            .bounds()
            .iter()
            .map(|b| self.verdict(*b))
            .collect()
    }

    /// Whether the measurements meet one bound (ꟻLIP bounds fail without a ꟻLIP value).
    pub fn verdict(&self, bound: Bound) -> Verdict {
        let (measured, passed) = match bound {
            Bound::Exact => {
                let n = self.pixels_over(0);
                (n as f64, n == 0)
            }
            Bound::MaxChannel(m) => (f64::from(self.max_channel), self.max_channel <= m),
            Bound::PixelsOver { threshold, share } => {
                let s = self.share_over(threshold);
                (s, s <= share)
            }
            Bound::FlipMean(m) => match self.flip_mean {
                Some(f) => (f64::from(f), f <= m),
                None => (f64::NAN, false),
            },
        };
        Verdict {
            bound,
            measured,
            passed,
        }
    }

    /// One line of the measurements: `max_channel=…`, pixels over 0, 1, 2, 4, 8 and 16,
    /// and ꟻLIP when computed.
    pub fn summary(&self) -> String {
        let mut s = format!(
            "{}x{} pixels={} max_channel={}",
            self.width, self.height, self.pixels, self.max_channel
        );
        for t in [0u8, 1, 2, 4, 8, 16] {
            s += &format!(
                " over_{t}={} ({:.4} %)",
                self.pixels_over(t),
                100.0 * self.share_over(t)
            );
        }
        if let Some(f) = self.flip_mean {
            s += &format!(" flip_mean={f:.6}");
        }
        s
    }
}

/// The result of checking one [`Bound`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Verdict {
    /// The bound checked.
    pub bound: Bound,
    /// What was measured for it: the differing pixel count (`exact`), the largest channel
    /// difference, the share of pixels over the threshold, or the mean ꟻLIP error.
    pub measured: f64,
    /// Whether `measured` is within the bound.
    pub passed: bool,
}

impl fmt::Display for Verdict {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let state = if self.passed { "within" } else { "OUTSIDE" };
        match self.bound {
            Bound::Exact => write!(
                f,
                "exact: {} pixels differ (bound 0) — {state}",
                self.measured
            ),
            Bound::MaxChannel(m) => write!(
                f,
                "max_channel: largest channel difference {} (bound {m}) — {state}",
                self.measured
            ),
            Bound::PixelsOver { threshold, share } => write!(
                f,
                "pixels_over: share of pixels over {threshold}/255 is {} (bound {share}) — {state}",
                self.measured
            ),
            Bound::FlipMean(m) => write!(
                f,
                "flip_mean: mean FLIP error {} (bound {m}) — {state}",
                self.measured
            ),
        }
    }
}

/// The largest absolute difference of the four channels.
fn channel_difference(a: &[u8], b: &[u8]) -> u8 {
    a.iter()
        .zip(b)
        .map(|(x, y)| x.abs_diff(*y))
        .max()
        .unwrap_or(0)
}

/// The mean ꟻLIP error of two same-sized images (`nv-flip`, at its default 67 pixels per
/// degree of visual angle: a 0.7 m viewing distance from a 24" 4K monitor).
fn flip_mean(actual: Pixels<'_>, expected: Pixels<'_>) -> f32 {
    let rgb = |p: Pixels<'_>| -> Vec<u8> {
        p.rgba
            .chunks_exact(4)
            .flat_map(|c| [c[0], c[1], c[2]])
            .collect()
    };
    let reference =
        nv_flip::FlipImageRgb8::with_data(expected.width, expected.height, &rgb(expected));
    let test = nv_flip::FlipImageRgb8::with_data(actual.width, actual.height, &rgb(actual));
    let error = nv_flip::flip(reference, test, nv_flip::DEFAULT_PIXELS_PER_DEGREE);
    nv_flip::FlipPool::from_image(&error).mean()
}

/// A false-color picture of the per-pixel difference: black where equal, then dark blue →
/// magenta → orange → yellow with the largest channel difference (on a square-root scale,
/// so that a difference of 1/255 is already plainly visible). Pixels the mask left out are
/// dark gray.
pub fn difference_image(
    actual: Pixels<'_>,
    expected: Pixels<'_>,
    mut selected: impl FnMut(usize) -> bool,
) -> image::RgbaImage {
    const RAMP: [[f32; 3]; 4] = [
        [40.0, 0.0, 120.0],
        [200.0, 30.0, 160.0],
        [250.0, 140.0, 30.0],
        [255.0, 255.0, 160.0],
    ];
    let mut out = image::RgbaImage::new(actual.width, actual.height);
    for (i, (px, (a, b))) in out
        .pixels_mut()
        .zip(
            actual
                .rgba
                .chunks_exact(4)
                .zip(expected.rgba.chunks_exact(4)),
        )
        .enumerate()
    {
        let d = channel_difference(a, b);
        px.0 = if !selected(i) {
            [48, 48, 48, 255]
        } else if d == 0 {
            [0, 0, 0, 255]
        } else {
            let t = (f32::from(d) / 255.0).sqrt() * 3.0;
            let k = (t.floor() as usize).min(2);
            let f = t - k as f32;
            let c = |j: usize| (RAMP[k][j] + (RAMP[k + 1][j] - RAMP[k][j]) * f).round() as u8;
            [c(0), c(1), c(2), 255]
        };
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn img(w: u32, h: u32, f: impl Fn(u32, u32) -> [u8; 4]) -> image::RgbaImage {
        image::RgbaImage::from_fn(w, h, |x, y| image::Rgba(f(x, y)))
    }

    #[test]
    fn histogram_counts_each_pixels_largest_channel_difference() {
        let a = img(4, 1, |_, _| [10, 10, 10, 255]);
        let b = img(4, 1, |x, _| [10 + x as u8, 10, 10 - 2 * x as u8, 255]);
        let c = Comparison::measure((&a).into(), (&b).into()).unwrap();
        assert_eq!(c.max_channel, 6);
        assert_eq!(
            [
                c.pixels_over(0),
                c.pixels_over(2),
                c.pixels_over(4),
                c.pixels_over(6)
            ],
            [3, 2, 1, 0]
        );
        assert!(Comparison::measure((&a).into(), (&img(2, 2, |_, _| [0; 4])).into()).is_none());
    }

    #[test]
    fn difference_image_is_black_only_where_equal() {
        let a = img(3, 1, |_, _| [0, 0, 0, 255]);
        let b = img(3, 1, |x, _| [[0, 1, 255][x as usize], 0, 0, 255]);
        let d = difference_image((&a).into(), (&b).into(), |_| true);
        assert_eq!(d.get_pixel(0, 0).0, [0, 0, 0, 255]);
        assert_ne!(d.get_pixel(1, 0).0, [0, 0, 0, 255]);
        assert_eq!(d.get_pixel(2, 0).0, [255, 255, 160, 255]);
    }
}
