//! Procedural textures from noise (Perlin 1985; book ch. 10), generated as sRGB `Texture`
//! assets: marble (a sine of x disturbed by turbulence), wood (rings around an axis,
//! wobbled by noise) and clouds (fBm as cover over a sky blue). Each is a pure function of
//! the texel position and the seed, so the same seed gives the same texture.

use super::noise::{Fractal, fbm3, turbulence3};
use glam::Vec3;
use limner_engine::error::{LimnerError, Result};
use limner_engine::texture::{ColorSpace, Texture};

/// Which procedural texture.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Procedural {
    /// White marble with grey-blue veins.
    Marble,
    /// Light and dark wood rings.
    Wood,
    /// White clouds on a blue sky.
    Clouds,
}

/// The color (sRGB in `[0, 1]`) of texture `kind` at `(s, t) ∈ [0, 1]²`.
pub fn procedural_color(kind: Procedural, s: f32, t: f32, gens: &Generators) -> Vec3 {
    let p = Vec3::new(s, t, 0.5);
    match kind {
        Procedural::Marble => {
            let turb = turbulence3(p * 4.0, &gens.fractal, &gens.octaves);
            let v = 0.5 + 0.5 * ((s * 6.0 + turb * 8.0) * std::f32::consts::PI).sin();
            let vein = v.powf(0.35);
            Vec3::new(0.30, 0.32, 0.40).lerp(Vec3::new(0.95, 0.94, 0.92), vein)
        }
        Procedural::Wood => {
            let c = p - Vec3::new(0.5, -0.3, 0.5);
            let wobble = fbm3(p * 3.0, &gens.fractal, &gens.octaves);
            let r = (c.x * c.x + c.y * c.y * 0.05).sqrt() * 18.0 + wobble * 2.0;
            let ring = r.fract();
            let k = (ring * ring * (3.0 - 2.0 * ring)).powf(0.6);
            Vec3::new(0.45, 0.26, 0.12).lerp(Vec3::new(0.78, 0.55, 0.32), k)
        }
        Procedural::Clouds => {
            let n = fbm3(p * 5.0, &gens.fractal, &gens.octaves);
            let cover = ((n + 0.15) * 2.2).clamp(0.0, 1.0);
            let sky = Vec3::new(0.25, 0.45, 0.85).lerp(Vec3::new(0.55, 0.72, 0.95), t);
            sky.lerp(Vec3::ONE, cover)
        }
    }
}

/// The noise generators a texture samples (built once per texture).
#[derive(Debug, Clone)]
pub struct Generators {
    fractal: Fractal,
    octaves: Vec<super::noise::Perlin>,
}

impl Generators {
    /// Five octaves from `seed`.
    pub fn new(seed: u32) -> Self {
        let fractal = Fractal {
            seed,
            ..Fractal::default()
        };
        Self {
            octaves: fractal.octave_generators(),
            fractal,
        }
    }
}

/// A `width × height` sRGB texture of `kind` (sides in 1..=4096).
pub fn procedural_texture(kind: Procedural, width: u32, height: u32, seed: u32) -> Result<Texture> {
    if !(1..=4096).contains(&width) || !(1..=4096).contains(&height) {
        return Err(LimnerError::InvalidSize {
            width,
            height,
            max: 4096,
        });
    }
    let gens = Generators::new(seed);
    let mut data = Vec::with_capacity(width as usize * height as usize * 4);
    for y in 0..height {
        for x in 0..width {
            let (s, t) = (
                (x as f32 + 0.5) / width as f32,
                (y as f32 + 0.5) / height as f32,
            );
            let c = procedural_color(kind, s, t, &gens);
            data.extend(
                c.to_array()
                    .map(|v| (v.clamp(0.0, 1.0) * 255.0 + 0.5) as u8),
            );
            data.push(255);
        }
    }
    Texture::from_rgba8(width, height, &data, ColorSpace::Srgb)
}
