//! Supersampling's resolve: the frame rendered at N× its size in each direction is
//! box-filtered down, the N×N pixels of each frame pixel averaged in linear color (before
//! Output's encode) and their depths reduced to the nearest.

use glam::Vec4;
use limner_engine::pipeline::{BlendLayer, ColorBuffer, RowSpan, VisibilityBuffer};
use rayon::prelude::*;
use std::sync::Arc;

/// Output's frame-sized copy of a supersampled frame (kept between frames).
#[derive(Debug, Default)]
pub struct Downsampled {
    /// Linear color per frame pixel; every row's span is the whole row.
    pub color: ColorBuffer,
    /// Nearest depth per frame pixel.
    pub depth: Arc<Vec<f32>>,
    /// The other depth buffer, which the frame no longer shows: written next frame, so
    /// that the one the frame holds is not copied on write.
    spare: Arc<Vec<f32>>,
}

impl Downsampled {
    /// Box-filters `color` and `vis` (`n·width × n·height`) into `width × height`.
    pub fn reduce(
        &mut self,
        color: &ColorBuffer,
        layer: &BlendLayer,
        vis: &VisibilityBuffer,
        n: u32,
        width: u32,
        height: u32,
    ) {
        let (w, big_w, n) = (width as usize, vis.width as usize, n as usize);
        let len = w * height as usize;
        self.color.color.resize(len, color.clear);
        self.color.spans.clear();
        self.color
            .spans
            .resize(height as usize, RowSpan::full(width));
        self.color.clear = color.clear;
        // The frame holds last frame's buffer: write the other one (copied only when a
        // caller keeps a frame from two frames ago).
        std::mem::swap(&mut self.depth, &mut self.spare);
        let depth = Arc::make_mut(&mut self.depth);
        depth.resize(len, 1.0);
        let scale = 1.0 / (n * n) as f32;
        let (big_color, big_depth) = (&color.color, vis.depth());
        // The blended layer (CLEAR where nothing was blended: laying it over changes nothing).
        let over = (layer.layer.len() == big_color.len()).then_some(&layer.layer);
        self.color
            .color
            .par_chunks_mut(w)
            .zip(depth.par_chunks_mut(w))
            .enumerate()
            .for_each(|(y, (out, out_depth))| {
                for (x, (c, d)) in out.iter_mut().zip(out_depth).enumerate() {
                    let (mut sum, mut nearest) = (Vec4::ZERO, 1.0f32);
                    for sy in 0..n {
                        let at = (y * n + sy) * big_w + x * n;
                        for sx in 0..n {
                            sum += match over {
                                Some(layer) => BlendLayer::over(layer[at + sx], big_color[at + sx]),
                                None => big_color[at + sx],
                            };
                            nearest = nearest.min(big_depth[at + sx]);
                        }
                    }
                    *c = sum * scale;
                    *d = nearest;
                }
            });
    }
}
