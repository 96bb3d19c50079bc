//! Stage **Output**: final linear color to sRGB-encoded RGBA8 in the [`Frame`], with depth.

use crate::ROWS_PER_TASK;
use crate::supersampling::Downsampled;
use bevy_ecs::prelude::*;
use bevy_ecs::system::SystemParam;
use glam::Vec4;
use limner_engine::pipeline::{BlendLayer, ColorBuffer, VisibilityBuffer};
use limner_engine::{
    Antialiasing, Frame, OutputEncoding, Profiler, RenderTarget, Stage, ToneMapping, WorkerPool,
};
use std::sync::LazyLock;
use wide::f32x8;

/// The sRGB transfer function (IEC 61966-2-1), linear `[0, 1]` to encoded `[0, 1]`, in f64.
fn srgb_encode_exact(c: f64) -> f64 {
    if c <= 0.003_130_8 {
        c * 12.92
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    }
}

/// Tables for encoding without `powf` per channel: `threshold[b]` is the linear value from
/// which the byte is at least `b + 1` (the inverse transfer function at `(b + ½) / 255`);
/// `start[i]` is the byte of `i / 4096`, a lower bound for every value in that cell.
pub struct SrgbEncoder {
    /// Padded with +∞ so that `threshold[b + 1]` exists for every byte.
    threshold: [f32; 257],
    start: [u8; 4097],
}

impl SrgbEncoder {
    /// Linear value (clamped to `[0, 1]`, NaN as 0) to the rounded sRGB byte. Branch-free:
    /// within one cell of the table the byte rises by at most two.
    #[inline]
    pub fn encode(&self, v: f32) -> u8 {
        let c = if v.is_nan() { 0.0 } else { v.clamp(0.0, 1.0) };
        let b = self.start[(c * 4096.0) as usize] as usize;
        let steps = usize::from(c >= self.threshold[b]) + usize::from(c >= self.threshold[b + 1]);
        (b + steps) as u8
    }
}

/// The shared encoder (its tables are built on first use).
pub fn srgb_encoder() -> &'static SrgbEncoder {
    &SRGB_ENCODER
}

static SRGB_ENCODER: LazyLock<SrgbEncoder> = LazyLock::new(|| {
    let decode = |s: f64| {
        if s <= 0.04045 {
            s / 12.92
        } else {
            ((s + 0.055) / 1.055).powf(2.4)
        }
    };
    let threshold = std::array::from_fn(|b| {
        if b < 255 {
            decode((b as f64 + 0.5) / 255.0) as f32
        } else {
            f32::INFINITY
        }
    });
    let start = std::array::from_fn(|i| (srgb_encode_exact(i as f64 / 4096.0) * 255.0 + 0.5) as u8);
    SrgbEncoder { threshold, start }
});

/// Linear value to a UNORM byte without encoding (for data, and for benchmarks that compare
/// with peers writing linear values).
#[inline]
pub fn linear_to_unorm8(v: f32) -> u8 {
    let c = if v.is_nan() { 0.0 } else { v.clamp(0.0, 1.0) };
    (c * 255.0 + 0.5) as u8
}

/// [`linear_to_unorm8`] on every channel, with streaming stores where the target has them.
pub use crate::streaming::encode_unorm8;

/// [`encode_unorm8`] with plain stores, two pixels per SIMD vector.
pub(crate) fn encode_unorm8_plain(colors: &[Vec4], out: &mut [u8]) {
    let mut pairs = colors.chunks_exact(2);
    let mut bytes = out.chunks_exact_mut(8);
    for (pair, bytes) in (&mut pairs).zip(&mut bytes) {
        let [a, b] = [pair[0].to_array(), pair[1].to_array()];
        let v = f32x8::from([a[0], a[1], a[2], a[3], b[0], b[1], b[2], b[3]]);
        let c = v
            .is_nan()
            .blend(f32x8::ZERO, v)
            .max(f32x8::ZERO)
            .min(f32x8::ONE);
        // In [0.5, 255.5]: truncation is `as u8`'s.
        let scaled = (c * f32x8::splat(255.0) + f32x8::splat(0.5)).fast_trunc_int();
        for (byte, value) in bytes.iter_mut().zip(scaled.to_array()) {
            *byte = value as u8;
        }
    }
    for (c, px) in pairs
        .remainder()
        .iter()
        .zip(bytes.into_remainder().chunks_exact_mut(4))
    {
        px.copy_from_slice(&c.to_array().map(linear_to_unorm8));
    }
}

/// What the earlier stages hand Output: the opaque color (Shading), the blended layer laid
/// over it (Texturing) and the depth (Rasterization).
#[derive(SystemParam)]
pub struct FinishedImage<'w> {
    color: Res<'w, ColorBuffer>,
    blended: Res<'w, BlendLayer>,
    vis: Res<'w, VisibilityBuffer>,
}

/// Encodes the [`ColorBuffer`], with the [`BlendLayer`] laid over it, into the [`Frame`] as
/// the [`OutputEncoding`] says (alpha stays linear), after the [`ToneMapping`]'s exposure
/// and curve where there is one that changes anything, and shows the
/// [`VisibilityBuffer`]'s depth buffer in it (shared, not copied: Rasterization draws the
/// next frame into its other buffer). Only the columns
/// drawn this frame or the last one are encoded: the rest of each row still holds the
/// background (the clear color) from the last frame, which the [`Frame`] remembers
/// ([`Frame::redraw`]).
#[allow(clippy::too_many_arguments)]
pub fn encode_frame(
    target: Res<RenderTarget>,
    encoding: Res<OutputEncoding>,
    tone_mapping: Option<Res<ToneMapping>>,
    pool: Res<WorkerPool>,
    profiler: Res<Profiler>,
    image: FinishedImage,
    aa: Res<Antialiasing>,
    mut frame: ResMut<Frame>,
    mut reduced: Local<Downsampled>,
) {
    let FinishedImage {
        color,
        blended,
        vis,
    } = image;
    frame.resize(target.width(), target.height());
    let width = target.width() as usize;
    let frame = &mut *frame;
    // Supersampling: the N× image box-filtered to the frame's size first.
    // (The blended layer is laid over the color before the filter; none is left to lay.)
    let empty = BlendLayer::default();
    let (color, drawn_spans, blended) = if aa.supersampling() > 1 {
        let n = aa.supersampling();
        pool.install(|| reduced.reduce(&color, &blended, &vis, n, target.width(), target.height()));
        frame.show_depth(&reduced.depth);
        (&reduced.color, &reduced.color.spans, &empty)
    } else {
        frame.show_depth(vis.shared_depth());
        (&*color, &vis.spans, &*blended)
    };
    let srgb = srgb_encoder();
    // Without a curve or exposure the encoders' own clamp is the whole mapping.
    let tone = tone_mapping.map(|t| *t).filter(|t| !t.is_identity());
    let encode = |c: Vec4| {
        let c = match tone {
            None => c,
            Some(t) => t.apply(c.truncate()).extend(c.w),
        };
        let rgb = match *encoding {
            OutputEncoding::Srgb => [srgb.encode(c.x), srgb.encode(c.y), srgb.encode(c.z)],
            OutputEncoding::Linear => [
                linear_to_unorm8(c.x),
                linear_to_unorm8(c.y),
                linear_to_unorm8(c.z),
            ],
        };
        [rgb[0], rgb[1], rgb[2], linear_to_unorm8(c.w)]
    };
    let clear = encode(color.clear);
    pool.install(|| {
        frame.redraw(clear, ROWS_PER_TASK, |rows| {
            let _timing = profiler.task(Stage::Output);
            for row in rows {
                let y = row.y();
                let at = y * width;
                // Outside `drawn` the color buffer holds the clear color (and the depth
                // buffer the frame shows 1.0): the frame sets what does not show it yet.
                let layer = blended.row(y);
                let drawn = color.spans[y].union(drawn_spans[y]).union(layer);
                let span = drawn.range();
                let out = row.draw(drawn);
                let colors = &color.color[at..][span.clone()];
                if !layer.is_empty() {
                    // Rows with blended pixels: each pixel composed, then encoded.
                    let over = &blended.layer[at..];
                    for ((px, &c), x) in out.chunks_exact_mut(4).zip(colors).zip(span) {
                        let c = match layer.range().contains(&x) {
                            true => BlendLayer::over(over[x], c),
                            false => c,
                        };
                        px.copy_from_slice(&encode(c));
                    }
                    continue;
                }
                if *encoding == OutputEncoding::Linear && tone.is_none() {
                    encode_unorm8(colors, out);
                    continue;
                }
                // Runs of one color (flat surfaces) are encoded once.
                let mut last = (Vec4::NAN, [0u8; 4]);
                for (px, &c) in out.chunks_exact_mut(4).zip(colors) {
                    if c != last.0 {
                        last = (c, encode(c));
                    }
                    px.copy_from_slice(&last.1);
                }
            }
        })
    });
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_encoding_matches_the_transfer_function() {
        // Dense sweep plus every byte boundary: the table agrees with rounding the exact
        // function, except within float precision of a boundary.
        for i in 0..=200_000 {
            let c = i as f32 / 200_000.0;
            let exact = srgb_encode_exact(f64::from(c)) * 255.0;
            let got = f64::from(SRGB_ENCODER.encode(c));
            assert!((got - exact).abs() <= 0.5 + 1e-4, "{c}: {got} vs {exact}");
        }
        assert_eq!(SRGB_ENCODER.encode(0.0), 0);
        assert_eq!(SRGB_ENCODER.encode(1.0), 255);
        assert_eq!(SRGB_ENCODER.encode(-3.0), 0);
        assert_eq!(SRGB_ENCODER.encode(7.0), 255);
        assert_eq!(SRGB_ENCODER.encode(f32::NAN), 0);
        assert_eq!(SRGB_ENCODER.encode(0.5), 188);
    }

    #[test]
    fn vector_unorm_encoding_matches_the_scalar_one() {
        let mut values: Vec<f32> = (-100..=1200).map(|i| i as f32 / 1000.0).collect();
        values.extend((0..=255).flat_map(|b| {
            let edge = (b as f32 + 0.5) / 255.0;
            [edge, edge.next_up(), edge.next_down()]
        }));
        values.extend([
            f32::NAN,
            f32::INFINITY,
            f32::NEG_INFINITY,
            -0.0,
            1e30,
            -1e30,
        ]);
        let colors: Vec<Vec4> = values
            .chunks(4)
            .map(|c| Vec4::from_array(std::array::from_fn(|k| c.get(k).copied().unwrap_or(0.3))))
            .chain([Vec4::new(0.2, f32::NAN, 2.0, 0.5)])
            .collect();
        // Every count modulo 4 and every output alignment: the pixels before the first
        // 16-byte boundary and after the last whole group of four take the plain path.
        for skip in 0..4 {
            let colors = &colors[skip..];
            let expected: Vec<u8> = colors
                .iter()
                .flat_map(|c| c.to_array().map(linear_to_unorm8))
                .collect();
            // Byte offsets: whole pixels from a 16-byte boundary, and starts that no whole
            // number of pixels brings to one (those take the plain path throughout).
            for offset in [0, 4, 8, 12, 1, 2, 3, 6] {
                let mut out = vec![7u8; (colors.len() + 4) * 4];
                let at = offset..offset + colors.len() * 4;
                encode_unorm8(colors, &mut out[at.clone()]);
                assert_eq!(
                    out[at.clone()],
                    expected,
                    "from pixel {skip}, offset {offset}"
                );
                assert!(
                    out[..at.start]
                        .iter()
                        .chain(&out[at.end..])
                        .all(|&b| b == 7)
                );
                let mut plain = vec![0u8; colors.len() * 4];
                encode_unorm8_plain(colors, &mut plain);
                assert_eq!(plain, expected, "plain stores, from pixel {skip}");
            }
        }
    }
}
