//! Mipmaps: the level of detail from exact pixel footprints picks the level Vulkan's formula
//! gives (textures whose levels are solid colors, so each pixel names its level), minified
//! textures converge on a supersampled reference, anisotropic filtering samples the minor
//! axis' level, camera-written textures get fresh chains, and the GPU backend agrees.

mod common;

use common::srgb_decode;
use limner::engine::{TextureSlot, UvTransform};
use limner::prelude::*;

/// The colors of the levels of a 64×64 texture (7 levels), sRGB bytes.
const LEVEL_COLORS: [[u8; 4]; 7] = [
    [255, 0, 0, 255],
    [0, 255, 0, 255],
    [0, 0, 255, 255],
    [255, 255, 0, 255],
    [0, 255, 255, 255],
    [255, 0, 255, 255],
    [255, 255, 255, 255],
];

const SIDE: u32 = 64;

/// A 64×64 sRGB texture whose level `k` is solid `LEVEL_COLORS[k]`.
fn level_colored(sampler: Sampler) -> Texture {
    let solid = |k: usize| {
        let side = (SIDE >> k).max(1) as usize;
        LEVEL_COLORS[k].repeat(side * side)
    };
    let levels: Vec<Vec<u8>> = (1..7).map(solid).collect();
    let levels: Vec<&[u8]> = levels.iter().map(|l| l.as_slice()).collect();
    Texture::from_rgba8(SIDE, SIDE, &solid(0), ColorSpace::Srgb)
        .unwrap()
        .with_mip_levels(&levels)
        .unwrap()
        .with_sampler(sampler)
}

/// A `size × size` frame filled by a 2 × 2 plane seen straight down by an orthographic
/// camera: `∂u/∂x = ∂v/∂y = 1/size` (times the uv `scale`), so `ρ = 64·scale/size`.
fn plane_scene(app: &mut App, texture: Texture, scale: Vec2) {
    let texture = app.add_texture(texture);
    let plane = app.add_mesh(shapes::plane(2.0, 2.0).unwrap());
    let material = app.add_material(Material {
        base_color_texture: Some(TextureSlot {
            texture,
            tex_coord: 0,
            transform: UvTransform {
                scale,
                ..UvTransform::default()
            },
        }),
        ..Material::unlit(Vec4::ONE)
    });
    app.spawn((Mesh3d(plane), MeshMaterial(material), Transform::IDENTITY));
    common::top_down_ortho(app, 2.0);
}

fn render_plane(
    app: &mut App,
    size: u32,
    texture: Texture,
    scale: Vec2,
    filtering: TextureFiltering,
) -> Frame {
    app.resize(size, size).unwrap();
    app.set_texture_filtering(filtering).unwrap();
    plane_scene(app, texture, scale);
    app.render().unwrap().clone()
}

/// Every pixel of `frame` equals `expected` within `tol`.
fn assert_all(frame: &Frame, expected: [u8; 3], tol: u8, what: &str) {
    for (i, p) in frame.color().chunks_exact(4).enumerate() {
        for c in 0..3 {
            assert!(
                p[c].abs_diff(expected[c]) <= tol,
                "{what}: pixel {i} is {:?}, expected {expected:?} ± {tol}",
                &p[..3]
            );
        }
    }
}

/// The linear blend `(1 − δ)·a + δ·b` of two sRGB colors, encoded.
fn trilinear(a: [u8; 4], b: [u8; 4], delta: f32) -> [u8; 3] {
    std::array::from_fn(|c| {
        common::srgb_encode(srgb_decode(a[c]) * (1.0 - delta) + srgb_decode(b[c]) * delta)
    })
}

fn rgb(c: [u8; 4]) -> [u8; 3] {
    [c[0], c[1], c[2]]
}

/// What the level-selection cases expect at frame size `size` with a uv scale of `scale`
/// (the sampler's mipmap mode `mipmap`), by Vulkan's formulas written out here.
fn expected_level_color(size: u32, scale: f32, mipmap: MipmapMode) -> [u8; 3] {
    let lambda = (SIDE as f32 * scale / size as f32).log2();
    if lambda <= 0.0 {
        return rgb(LEVEL_COLORS[0]);
    }
    let d = lambda.min(6.0);
    match mipmap {
        MipmapMode::None => rgb(LEVEL_COLORS[0]),
        MipmapMode::Nearest => rgb(LEVEL_COLORS[((d + 0.5).ceil() - 1.0) as usize]),
        MipmapMode::Linear => {
            let k = d.floor() as usize;
            trilinear(LEVEL_COLORS[k], LEVEL_COLORS[(k + 1).min(6)], d - k as f32)
        }
    }
}

/// Frame sizes and what the level of detail is there: whole levels, magnification, the
/// last level and beyond, fractions below and above one half.
const SIZES: [u32; 9] = [128, 64, 32, 16, 8, 2, 1, 12, 22];

fn sampler(min: FilterMode, mipmap: MipmapMode) -> Sampler {
    Sampler {
        min_filter: Some(min),
        mipmap,
        ..Sampler::default()
    }
}

#[test]
fn the_level_of_detail_formula_picks_the_level() {
    for mipmap in [MipmapMode::Nearest, MipmapMode::Linear, MipmapMode::None] {
        for min in [FilterMode::Nearest, FilterMode::Linear] {
            for size in SIZES {
                let mut app = limner::testing::test_app(size, size).unwrap();
                let texture = level_colored(sampler(min, mipmap));
                let frame = render_plane(
                    &mut app,
                    size,
                    texture,
                    Vec2::ONE,
                    TextureFiltering::default(),
                );
                let expected = expected_level_color(size, 1.0, mipmap);
                assert_all(
                    &frame,
                    expected,
                    1,
                    &format!("{mipmap:?} {min:?} at {size}² (ρ = {})", 64.0 / size as f32),
                );
            }
        }
    }
}

#[test]
fn mipmaps_off_reads_level_zero() {
    for size in [8, 2, 12] {
        let mut app = limner::testing::test_app(size, size).unwrap();
        let filtering = TextureFiltering {
            mipmaps: false,
            ..TextureFiltering::default()
        };
        let frame = render_plane(
            &mut app,
            size,
            level_colored(Sampler::default()),
            Vec2::ONE,
            filtering,
        );
        assert_all(&frame, rgb(LEVEL_COLORS[0]), 0, "mipmaps off");
    }
}

#[test]
fn anisotropic_filtering_samples_the_minor_axis_level() {
    // u scaled by 4: ρx = 4·64/16 = 16, ρy = 4. Isotropic: λ = log₂ 16 = 4. With anisotropy
    // up to η: λ = log₂(16/η), so level 3 at 2×, level 2 at 4× and more (η = ρx/ρy = 4).
    let scale = Vec2::new(4.0, 1.0);
    for (sampler_max, app_max, level) in [(1, 1, 4), (2, 1, 3), (4, 1, 2), (16, 1, 2), (1, 8, 2)] {
        let mut app = limner::testing::test_app(16, 16).unwrap();
        let texture = level_colored(Sampler {
            max_anisotropy: sampler_max,
            ..Sampler::default()
        });
        let filtering = TextureFiltering {
            anisotropy: app_max,
            ..TextureFiltering::default()
        };
        let frame = render_plane(&mut app, 16, texture, scale, filtering);
        assert_all(
            &frame,
            rgb(LEVEL_COLORS[level]),
            0,
            &format!("anisotropy {sampler_max}/{app_max}"),
        );
    }
    // Anisotropy needs every filter linear (as wgpu does): a nearest-mipmap sampler stays
    // isotropic.
    let mut app = limner::testing::test_app(16, 16).unwrap();
    let texture = level_colored(Sampler {
        max_anisotropy: 16,
        ..sampler(FilterMode::Linear, MipmapMode::Nearest)
    });
    let frame = render_plane(&mut app, 16, texture, scale, TextureFiltering::default());
    assert_all(&frame, rgb(LEVEL_COLORS[4]), 0, "nearest mipmaps");
    // More than 16 is refused.
    let mut app = limner::testing::test_app(16, 16).unwrap();
    assert!(
        app.set_texture_filtering(TextureFiltering {
            anisotropy: 17,
            ..TextureFiltering::default()
        })
        .is_err()
    );
}

/// A high-frequency checker (cells of 2 texels, repeated 16 times) on a ground plane that
/// recedes from the camera to the horizon; unlit, so the frame is the texture alone.
fn checker_scene(app: &mut App) {
    let checker = Texture::checker(32, 2, [230, 230, 230, 255], [20, 20, 20, 255]).unwrap();
    let checker = app.add_texture(checker);
    let ground = app.add_mesh(shapes::plane(60.0, 120.0).unwrap());
    let material = app.add_material(Material {
        base_color_texture: Some(TextureSlot {
            texture: checker,
            tex_coord: 0,
            transform: UvTransform {
                scale: Vec2::new(8.0, 16.0),
                ..UvTransform::default()
            },
        }),
        ..Material::unlit(Vec4::ONE)
    });
    app.spawn((
        Mesh3d(ground),
        MeshMaterial(material),
        Transform::from_xyz(0.0, 0.0, -58.0),
    ));
    app.spawn((
        Camera::perspective(0.9, 0.1, 200.0).unwrap(),
        Transform::from_xyz(0.0, 1.5, 0.0).looking_at(Vec3::new(0.0, 0.0, -12.0), Vec3::Y),
    ));
}

fn render_checker(width: u32, height: u32, filtering: TextureFiltering, threads: usize) -> Frame {
    let mut app = limner::cpu_app(width, height).unwrap();
    app.set_threads(threads).unwrap();
    app.set_texture_filtering(filtering).unwrap();
    checker_scene(&mut app);
    app.render().unwrap().clone()
}

/// The frame decoded to linear RGB per pixel.
fn linear(frame: &Frame) -> Vec<[f32; 3]> {
    frame
        .color()
        .chunks_exact(4)
        .map(|p| [srgb_decode(p[0]), srgb_decode(p[1]), srgb_decode(p[2])])
        .collect()
}

/// Each 4×4 block of a `4w × 4h` frame averaged in linear color.
fn box_average(frame: &Frame, w: u32, h: u32) -> Vec<[f32; 3]> {
    let fine = linear(frame);
    let mut out = vec![[0.0f32; 3]; (w * h) as usize];
    for y in 0..h * 4 {
        for x in 0..w * 4 {
            let p = fine[(y * w * 4 + x) as usize];
            let o = &mut out[((y / 4) * w + x / 4) as usize];
            for c in 0..3 {
                o[c] += p[c] / 16.0;
            }
        }
    }
    out
}

/// Mean absolute difference per channel, in linear color.
fn mean_error(a: &[[f32; 3]], b: &[[f32; 3]]) -> f32 {
    let sum: f32 = a
        .iter()
        .zip(b)
        .map(|(p, q)| (0..3).map(|c| (p[c] - q[c]).abs()).sum::<f32>())
        .sum();
    sum / (a.len() * 3) as f32
}

#[test]
fn a_receding_checker_is_closer_to_supersampling_with_mipmaps() {
    let (w, h) = (96, 64);
    let off = TextureFiltering {
        mipmaps: false,
        ..TextureFiltering::default()
    };
    // The reference: 16 samples per pixel (4 × 4, box-averaged in linear color) of the
    // texture itself, no mip levels.
    let reference = box_average(&render_checker(w * 4, h * 4, off, 2), w, h);
    let without = mean_error(&linear(&render_checker(w, h, off, 2)), &reference);
    let trilinear = mean_error(
        &linear(&render_checker(w, h, TextureFiltering::default(), 2)),
        &reference,
    );
    let anisotropic = TextureFiltering {
        anisotropy: 16,
        ..TextureFiltering::default()
    };
    let aniso = mean_error(&linear(&render_checker(w, h, anisotropic, 2)), &reference);
    let report = format!(
        "mean error against 16× supersampling (linear, per channel): without mipmaps \
         {without:.4}, trilinear {trilinear:.4}, 16× anisotropic {aniso:.4}"
    );
    eprintln!("{report}");
    assert!(trilinear * 2.0 <= without, "{report}");
    assert!(aniso * 2.0 <= without, "{report}");
}

#[test]
fn mipmapped_frames_are_the_same_at_one_and_two_threads() {
    for filtering in [
        TextureFiltering::default(),
        TextureFiltering {
            anisotropy: 16,
            ..TextureFiltering::default()
        },
    ] {
        let one = render_checker(96, 64, filtering, 1);
        let two = render_checker(96, 64, filtering, 2);
        assert!(one.color() == two.color(), "{filtering:?}");
    }
}

#[test]
fn a_texture_written_by_a_camera_gets_a_fresh_chain_every_frame() {
    // A camera clears a 64×64 texture to one color; the frame shows the texture at 8×8
    // (level 3, trilinear). Changing the clear color must change the frame.
    let mut app = limner::testing::test_app(8, 8).unwrap();
    let blank = vec![0u8; (SIDE * SIDE * 4) as usize];
    let screen = Texture::from_rgba8(SIDE, SIDE, &blank, ColorSpace::Srgb).unwrap();
    let screen = app.add_texture(screen);
    let inner = app.spawn((
        Camera::orthographic(2.0, 0.1, 20.0)
            .unwrap()
            .with_clear_color(Vec4::new(1.0, 0.0, 0.0, 1.0))
            .with_target(CameraTarget::Texture(screen)),
        Transform::from_xyz(50.0, 0.0, 5.0).looking_at(Vec3::new(50.0, 0.0, 0.0), Vec3::Y),
    ));
    let plane = app.add_mesh(shapes::plane(2.0, 2.0).unwrap());
    let material = app.add_material(Material {
        base_color_texture: Some(screen.into()),
        ..Material::unlit(Vec4::ONE)
    });
    app.spawn((Mesh3d(plane), MeshMaterial(material), Transform::IDENTITY));
    common::top_down_ortho(&mut app, 2.0);
    let frame = app.render().unwrap().clone();
    assert_all(&frame, [255, 0, 0], 0, "first frame");
    app.world_mut()
        .get_mut::<Camera>(inner)
        .unwrap()
        .clear_color = Vec4::new(0.0, 1.0, 0.0, 1.0);
    let frame = app.render().unwrap().clone();
    assert_all(&frame, [0, 255, 0], 0, "second frame");
}

#[cfg(feature = "gpu")]
mod gpu {
    use super::*;
    use common::gpu;

    #[test]
    fn the_gpu_picks_the_same_levels() {
        for mipmap in [MipmapMode::Nearest, MipmapMode::Linear, MipmapMode::None] {
            for min in [FilterMode::Nearest, FilterMode::Linear] {
                for size in SIZES {
                    let Some(mut app) = gpu::gpu_app(size, size) else {
                        return;
                    };
                    let texture = level_colored(sampler(min, mipmap));
                    let frame = render_plane(
                        &mut app,
                        size,
                        texture,
                        Vec2::ONE,
                        TextureFiltering::default(),
                    );
                    let expected = expected_level_color(size, 1.0, mipmap);
                    // Whole levels exactly; between two levels lavapipe's λ comes from an
                    // approximate log₂ (Vulkan allows it), which moves the blend a little.
                    let lambda = (64.0 / size as f32).log2();
                    let between = mipmap == MipmapMode::Linear
                        && lambda > 0.0
                        && lambda < 6.0
                        && lambda.fract() != 0.0;
                    assert_all(
                        &frame,
                        expected,
                        if between { 8 } else { 0 },
                        &format!("GPU {mipmap:?} {min:?} at {size}²"),
                    );
                }
            }
        }
    }

    /// A smooth 128×128 texture (sines of period 32 texels), so each level has detail.
    fn smooth_texture() -> Texture {
        let side = 128u32;
        let data: Vec<u8> = (0..side * side)
            .flat_map(|i| {
                let (x, y) = ((i % side) as f32, (i / side) as f32);
                let t = std::f32::consts::TAU / 32.0;
                let r = 128.0 + 90.0 * (x * t).sin();
                let g = 128.0 + 90.0 * (y * t).cos();
                let b = 128.0 + 60.0 * ((x + y) * t).sin();
                [r as u8, g as u8, b as u8, 255]
            })
            .collect();
        Texture::from_rgba8(side, side, &data, ColorSpace::Srgb).unwrap()
    }

    #[test]
    fn cpu_and_gpu_agree_on_a_mipmapped_plane() {
        // 128 texels over 32 and 16 pixels: λ = 2 and 3, levels of the CPU's chain sampled
        // bilinearly on both backends (trilinear with a blend weight of zero).
        for size in [32, 16] {
            let Some((cpu, gpu_frame)) = gpu::both(size, size, |app| {
                plane_scene(app, smooth_texture(), Vec2::ONE)
            }) else {
                return;
            };
            gpu::assert_close(&format!("mipmapped_plane_{size}"), &cpu, &gpu_frame);
        }
    }

    #[test]
    fn cpu_and_gpu_checkers_differ_only_where_levels_blend() {
        // In perspective the GPU's level of detail differs a little from the exact one (its
        // derivatives are differences over 2×2 quads, lavapipe's log₂ is approximate), and
        // the checker's levels differ by up to its whole contrast: bounded, not the
        // cross-check tolerance (measured: 0.7 % of pixels over 8/255, at most 17).
        let Some((cpu, gpu_frame)) = gpu::both(96, 64, checker_scene) else {
            return;
        };
        let tolerance: limner::testing::Tolerance = "pixels_over:8:0.02".parse().unwrap();
        gpu::assert_within("mipmapped_checker", &cpu, &gpu_frame, &tolerance);
    }
}
