//! The render settings a manifest records, and getting a scene to any frame number.
//!
//! A farm task renders frames `a..b` of an animation without having rendered `0..a`, and
//! `assemble --check` re-renders single frames; both must produce exactly the pixels a
//! single process rendering `0..b` in order produces. [`Timeline`] guarantees it: frame
//! `k` is defined as what one process gets after `update(time)` and `k` updates of
//! `1/fps` (the clock's elapsed time is the same `f64` sum of the same steps whether frames
//! are rendered in between or not). Scenes animated from the elapsed time (glTF
//! animations, `Orbit`) or from the frame number (the spheres camera) seek without
//! rendering; a scene with a `Spin`, which integrates each frame's time step, replays the
//! frames before (rendered and thrown away), since skipping them would change its
//! rounding.

use super::{FarmError, FrameRange, Result};
use crate::engine::{App, Frame};
use crate::scenes::Animated;

/// What is rendered: a glTF file or a built-in scene.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Source {
    /// A `.gltf` or `.glb` file.
    File {
        /// The file (absolute where the task could resolve it, so `assemble` finds it).
        path: std::path::PathBuf,
        /// The file's scene: index or name (`None`: the default scene).
        scene: Option<String>,
        /// `file`, `auto` or a camera index.
        camera: String,
        /// The animation played.
        animation: usize,
        /// Every animation played at once (`--animation all`; `animation` is then unused).
        #[serde(default)]
        all_animations: bool,
    },
    /// One of [`crate::scenes::NAMES`].
    Builtin {
        /// The scene's name.
        name: String,
        /// Triangles of the `spheres` scene.
        triangles: usize,
    },
}

impl std::fmt::Display for Source {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Source::File { path, .. } => write!(f, "{}", path.display()),
            Source::Builtin { name, .. } => write!(f, "scene {name}"),
        }
    }
}

/// Everything that decides a frame's pixels, recorded in every manifest so that
/// `assemble` can tell whether shards belong together and re-render any frame.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Settings {
    /// The scene.
    pub source: Source,
    /// Frame width in pixels.
    pub width: u32,
    /// Frame height in pixels.
    pub height: u32,
    /// `cpu` or `gpu`.
    pub backend: String,
    /// Scene time of frame 0, seconds.
    pub time: f32,
    /// Frames per second.
    pub fps: f32,
    /// The whole range the shards split.
    pub frames: FrameRange,
    /// Shadow maps of this many texels per side for the scene's lights (`render
    /// --shadows`); `None`: the scene's own shadow settings.
    #[serde(default)]
    pub shadows: Option<u32>,
    /// Output's tone curve, a [`ToneMapper`](crate::engine::ToneMapper) name (`render
    /// --tonemap`); `None`: none. Left out of manifests without one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tonemap: Option<String>,
    /// Exposure in EV before the tone curve (`render --exposure`). Left out when 0.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub exposure: f32,
    /// An equirectangular HDR or EXR map lighting the scene (`render --environment`).
    #[serde(default)]
    pub environment: Option<std::path::PathBuf>,
    /// Whether that map is drawn as the background (`--environment-background`).
    #[serde(default)]
    pub environment_background: bool,
    /// Mip-mapped texture sampling (`render --mipmaps on|off`; a manifest without the
    /// field reads as on, the default).
    #[serde(default = "mipmaps_on")]
    pub mipmaps: bool,
    /// Samples per pixel, 1 or 4 (`render --msaa`).
    #[serde(default = "one")]
    pub msaa: u32,
    /// Supersampling per axis, 1 to 4 (`render --ssaa`).
    #[serde(default = "one")]
    pub ssaa: u32,
}

fn is_zero(ev: &f32) -> bool {
    *ev == 0.0
}

/// Lights `app`'s scene with the environment map in `path` (replacing a default one),
/// drawn as the background or not.
pub fn light_with_environment(
    app: &mut App,
    path: &std::path::Path,
    background: bool,
) -> crate::Result<()> {
    let environment = crate::engine::Environment::open(path)?.with_background(background);
    app.world_mut().insert_resource(environment);
    Ok(())
}

fn mipmaps_on() -> bool {
    true
}

/// Settings written before anti-aliasing existed rendered one sample per pixel.
fn one() -> u32 {
    1
}

impl Settings {
    /// Checks what the engine would only find later (or not at all).
    pub fn validate(&self) -> Result<()> {
        if !(self.fps > 0.0 && self.fps.is_finite()) {
            return Err(crate::LimnerError::InvalidParameter {
                name: "fps",
                value: self.fps.to_string(),
                expected: "finite and > 0",
            }
            .into());
        }
        if !(self.time >= 0.0 && self.time.is_finite()) {
            return Err(crate::LimnerError::InvalidParameter {
                name: "time",
                value: self.time.to_string(),
                expected: "finite and >= 0",
            }
            .into());
        }
        self.backend.parse::<crate::Backend>()?;
        self.tone_mapping()?;
        crate::engine::Antialiasing::new(self.msaa, self.ssaa)?;
        Ok(())
    }

    /// The exposure and tone curve these settings ask for.
    pub fn tone_mapping(&self) -> Result<crate::engine::ToneMapping> {
        let operator = match &self.tonemap {
            Some(name) => name.parse()?,
            None => crate::engine::ToneMapper::None,
        };
        crate::engine::ToneMapping::new(operator, self.exposure).map_err(Into::into)
    }

    /// Builds the scene into a new app, ready to render any frame through the returned
    /// [`Timeline`]. `threads` fixes the CPU pipeline's workers (frames do not depend on it).
    pub fn build(&self, threads: Option<usize>) -> Result<(App, Timeline)> {
        self.validate()?;
        let backend: crate::Backend = self.backend.parse()?;
        let mut app = crate::app(self.width, self.height, backend)?;
        if let Some(n) = threads {
            app.set_threads(n)?;
        }
        app.set_antialiasing(crate::engine::Antialiasing::new(self.msaa, self.ssaa)?);
        let animated = match &self.source {
            Source::File {
                path,
                scene,
                camera,
                animation,
                all_animations,
            } => {
                use crate::systems::io::gltf::{SceneChoice, SpawnOptions};
                let options = SpawnOptions {
                    scene: SceneChoice::from_arg(scene.as_deref()),
                    animation: Some(*animation),
                    all_animations: *all_animations,
                };
                crate::systems::io::gltf::load(&mut app, path, &options, camera.parse()?)?;
                Animated::Clock { fps: self.fps }
            }
            Source::Builtin { name, triangles } => {
                match crate::scenes::by_name(name, &mut app, *triangles)? {
                    Animated::Clock { .. } => Animated::Clock { fps: self.fps },
                    spheres => spheres,
                }
            }
        };
        if let Some(size) = self.shadows {
            let settings = crate::engine::ShadowSettings::with_map_size(size);
            crate::systems::io::gltf::cast_shadows(&mut app, settings)?;
        }
        let tone = self.tone_mapping()?;
        if !tone.is_identity() {
            app.world_mut().insert_resource(tone);
        }
        if let Some(path) = &self.environment {
            light_with_environment(&mut app, path, self.environment_background)?;
        }
        app.set_texture_filtering(crate::engine::TextureFiltering {
            mipmaps: self.mipmaps,
            ..Default::default()
        })?;
        app.update(self.time)?;
        let world = app.world_mut();
        let replays = world
            .query::<&crate::systems::modeling::Spin>()
            .iter(world)
            .next()
            .is_some();
        Ok((
            app,
            Timeline {
                animated,
                replays,
                next: 0,
            },
        ))
    }
}

/// Moves a built scene from frame to frame, forwards only (see the module docs).
#[derive(Debug, Clone)]
pub struct Timeline {
    animated: Animated,
    replays: bool,
    next: u64,
}

impl Timeline {
    /// Whether frames before the first one rendered must be rendered too (a `Spin`).
    pub fn replays(&self) -> bool {
        self.replays
    }

    /// Renders frame `frame`, which must not come before a frame already rendered.
    pub fn render<'a>(&mut self, app: &'a mut App, frame: u64) -> Result<&'a Frame> {
        if frame < self.next {
            return Err(FarmError::Usage(format!(
                "frame {frame} comes before frame {} already rendered by this scene",
                self.next - 1
            )));
        }
        // `next` moves on with the clock, before rendering: a failed render must not make
        // the next call advance the same frame twice.
        while self.next < frame {
            self.animated.advance(app, self.next)?;
            self.next += 1;
            if self.replays {
                app.render()?;
            }
        }
        self.animated.advance(app, frame)?;
        self.next = frame + 1;
        Ok(app.render()?)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn settings(name: &str) -> Settings {
        Settings {
            source: Source::Builtin {
                name: name.into(),
                triangles: 800,
            },
            width: 32,
            height: 24,
            backend: "cpu".into(),
            time: 0.5,
            fps: 10.0,
            frames: FrameRange { start: 0, end: 8 },
            shadows: None,
            tonemap: None,
            exposure: 0.0,
            environment: None,
            environment_background: false,
            mipmaps: true,
            msaa: 1,
            ssaa: 1,
        }
    }

    #[test]
    fn a_frame_is_the_same_reached_directly_or_after_the_frames_before() {
        for (name, replays) in [("spinning_cube", true), ("spheres", false)] {
            let s = settings(name);
            let (mut app, mut sequential) = s.build(Some(2)).unwrap();
            assert_eq!(sequential.replays(), replays, "{name}");
            let mut frames = Vec::new();
            for k in 0..6 {
                frames.push(sequential.render(&mut app, k).unwrap().color().to_vec());
            }
            assert_ne!(frames[1], frames[5], "{name} does not move");
            let (mut app, mut direct) = s.build(Some(1)).unwrap();
            assert_eq!(
                direct.render(&mut app, 3).unwrap().color(),
                frames[3],
                "{name}"
            );
            assert_eq!(
                direct.render(&mut app, 5).unwrap().color(),
                frames[5],
                "{name}"
            );
            let err = direct.render(&mut app, 4).unwrap_err().to_string();
            assert!(err.contains("frame 4 comes before frame 5"), "{err}");
        }
    }

    fn error(s: &Settings) -> String {
        match s.build(None) {
            Ok(_) => panic!("{s:?} built"),
            Err(e) => e.to_string(),
        }
    }

    #[test]
    fn settings_out_of_range_are_typed_errors() {
        let mut s = settings("spinning_cube");
        s.fps = f32::NAN;
        assert!(error(&s).contains("fps"));
        let mut s = settings("spinning_cube");
        s.time = -1.0;
        assert!(error(&s).contains("time"));
        let mut s = settings("spinning_cube");
        s.backend = "quantum".into();
        assert!(error(&s).contains("quantum"));
        let mut s = settings("teapot");
        s.width = 16;
        assert!(error(&s).contains("teapot"));
        let mut s = settings("spheres");
        s.width = 0;
        assert!(error(&s).contains("invalid size 0x24"), "{}", error(&s));
    }
}
