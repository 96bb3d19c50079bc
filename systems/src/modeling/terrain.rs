//! Heightfield terrain (book ch. 10): a square grid in the XZ plane lifted by fractal noise,
//! `y = height · fbm(frequency · (x, z))`. Normals come from the height function's
//! gradient (central differences of the continuous function, a hundredth of a cell apart),
//! not from the grid's faces, so they do not depend on the resolution. Vertices are colored
//! by altitude (water, sand, grass, rock, snow).

use super::noise::{Fractal, fbm2};
use bevy_ecs::prelude::*;
use glam::{Vec2, Vec3, Vec4};
use limner_engine::Mesh;
use limner_engine::error::{LimnerError, Result};

/// A terrain patch; as a component it is (re)built by the Modeling stage when it changes.
#[derive(Component, Debug, Clone, Copy, PartialEq)]
pub struct Terrain {
    /// Side length of the square (finite, > 0), centred at the origin.
    pub size: f32,
    /// Quads per side (1..=1024).
    pub resolution: u32,
    /// Height of the noise's extremes (finite; negative flips the relief).
    pub height: f32,
    /// Noise cells per unit length (finite, > 0).
    pub frequency: f32,
    /// The octaves.
    pub fractal: Fractal,
}

impl Default for Terrain {
    fn default() -> Self {
        Self {
            size: 10.0,
            resolution: 64,
            height: 1.5,
            frequency: 0.3,
            fractal: Fractal::default(),
        }
    }
}

/// Altitude colors from the normalized height `h ∈ [−1, 1]` (linear RGB).
fn altitude_color(h: f32) -> Vec4 {
    let stops = [
        (-1.0, Vec3::new(0.02, 0.08, 0.30)),
        (-0.15, Vec3::new(0.05, 0.20, 0.45)),
        (-0.05, Vec3::new(0.70, 0.62, 0.40)),
        (0.05, Vec3::new(0.12, 0.35, 0.08)),
        (0.35, Vec3::new(0.25, 0.22, 0.15)),
        (0.55, Vec3::new(0.45, 0.43, 0.40)),
        (0.7, Vec3::new(0.95, 0.95, 0.97)),
    ];
    let mut c = stops[0].1;
    for w in stops.windows(2) {
        let ((a, ca), (b, cb)) = (w[0], w[1]);
        if h >= a {
            c = ca.lerp(cb, ((h - a) / (b - a)).clamp(0.0, 1.0));
        }
    }
    c.extend(1.0)
}

impl Terrain {
    /// Checks the parameters.
    pub fn validate(&self) -> Result<()> {
        let bad = |name: &'static str, v: f32, e: &'static str| LimnerError::InvalidParameter {
            name,
            value: v.to_string(),
            expected: e,
        };
        if !(self.size.is_finite() && self.size > 0.0) {
            return Err(bad("size", self.size, "finite and > 0"));
        }
        if !self.height.is_finite() {
            return Err(bad("height", self.height, "finite"));
        }
        if !(self.frequency.is_finite() && self.frequency > 0.0) {
            return Err(bad("frequency", self.frequency, "finite and > 0"));
        }
        if !(1..=1024).contains(&self.resolution) {
            return Err(LimnerError::InvalidParameter {
                name: "resolution",
                value: self.resolution.to_string(),
                expected: "1..=1024 quads per side",
            });
        }
        self.fractal.validate()
    }

    /// The mesh: `(resolution + 1)²` vertices, `2 · resolution²` triangles facing +Y, uvs
    /// spanning the square, vertex colors by altitude.
    pub fn mesh(&self) -> Result<Mesh> {
        self.validate()?;
        let gens = self.fractal.octave_generators();
        let f = |x: f32, z: f32| fbm2(Vec2::new(x, z) * self.frequency, &self.fractal, &gens);
        let n = self.resolution;
        let cell = self.size / n as f32;
        let h = cell * 0.01;
        let half = self.size * 0.5;
        let count = ((n + 1) * (n + 1)) as usize;
        let (mut p, mut nor, mut uv, mut col) = (
            Vec::with_capacity(count),
            Vec::with_capacity(count),
            Vec::with_capacity(count),
            Vec::with_capacity(count),
        );
        for i in 0..=n {
            let z = -half + cell * i as f32;
            for j in 0..=n {
                let x = -half + cell * j as f32;
                let y = f(x, z);
                // Gradient of height · fbm; the normal of y = g(x, z) is (−g_x, 1, −g_z).
                let gx = self.height * (f(x + h, z) - f(x - h, z)) / (2.0 * h);
                let gz = self.height * (f(x, z + h) - f(x, z - h)) / (2.0 * h);
                p.push(Vec3::new(x, self.height * y, z));
                nor.push(Vec3::new(-gx, 1.0, -gz).normalize());
                uv.push(Vec2::new(j as f32 / n as f32, i as f32 / n as f32));
                col.push(altitude_color(y));
            }
        }
        let row = n + 1;
        let mut idx = Vec::with_capacity((n * n * 6) as usize);
        for i in 0..n {
            for j in 0..n {
                let a = i * row + j;
                let (b, c, d) = (a + row, a + row + 1, a + 1);
                // Rows grow towards +Z, columns towards +X: (a, b, d) is counter-clockwise
                // seen from +Y.
                idx.extend_from_slice(&[a, b, d, d, b, c]);
            }
        }
        Mesh::new(p, idx)?
            .with_normals(nor)?
            .with_uvs(uv)?
            .with_colors(col)
    }
}
