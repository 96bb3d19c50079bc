//! The `limner` command line: render glTF files (one frame, or an animation as PNGs or a
//! GIF), describe them, profile a scene frame by frame, time the benchmark scene.

use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};
use limner::farm::{FarmError, FrameRange, Shard};
use limner::systems::io::gltf::CameraChoice;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "limner",
    version,
    about = "limner: the classic graphics pipeline as an ECS engine"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

/// Which file, scene, camera and time to render (shared by `render` and `profile`).
#[derive(clap::Args, Clone)]
struct SceneArgs {
    /// With a FILE: the file's scene, its index or name (default: the file's default
    /// scene). Without one: a built-in scene, spinning_cube or spheres.
    #[arg(long)]
    scene: Option<String>,
    /// Camera: the file's camera index, or `auto` for a default camera framing the scene
    /// (default: the file's first camera, else auto).
    #[arg(long, default_value = "file")]
    camera: CameraChoice,
    /// Animation to play: an index in the file's animations, or `all` for every one at
    /// once.
    #[arg(long, default_value = "0", value_parser = parse_animation)]
    animation: AnimationArg,
    /// Shadows from the file's lights (or the default key light): shadow maps with PCF.
    #[arg(long)]
    shadows: bool,
    /// Shadow map size in texels per side (with --shadows).
    #[arg(long, default_value_t = 2048)]
    shadow_size: u32,
    /// Light the scene with this equirectangular environment map (Radiance .hdr or
    /// OpenEXR .exr): image-based lighting of metallic-roughness materials, extra ambient
    /// light for the classic models.
    #[arg(long)]
    environment: Option<PathBuf>,
    /// With --environment: draw the map behind the scene instead of the clear color.
    #[arg(long, requires = "environment")]
    environment_background: bool,
    /// Multisampling: 1 or 4 samples per pixel (Vulkan's standard 4× locations).
    #[arg(long, default_value_t = 1)]
    msaa: u32,
    /// Supersampling: render N×N pixels per frame pixel (1 to 4) and box-filter them.
    #[arg(long, default_value_t = 1)]
    ssaa: u32,
}

#[derive(Subcommand)]
enum Command {
    /// Compare two images: print the metrics, write the difference image; exit 0 within
    /// the tolerance, 1 outside it, 2 when an image cannot be read (or sizes differ).
    Diff {
        /// The image under test.
        actual: PathBuf,
        /// The reference.
        expected: PathBuf,
        /// Bounds, comma-separated: exact, max_channel:N, pixels_over:THRESHOLD:SHARE,
        /// flip_mean:M (all must hold).
        #[arg(long, default_value = "exact")]
        tolerance: limner::testing::Tolerance,
        /// Write the false-color difference image here (a PNG).
        #[arg(short, long)]
        output: Option<PathBuf>,
    },
    /// Render a glTF 2.0 file (.gltf or .glb) or a built-in scene to a PNG; with --frames,
    /// an animation to a GIF or to a directory of PNGs, optionally one shard of it (a farm
    /// task: see README "Render farms").
    Render {
        /// The .gltf or .glb file (without it, --scene names a built-in scene).
        file: Option<PathBuf>,
        /// Output: a .png for one frame; a .gif, or a directory (one PNG per frame and a
        /// manifest per shard), for several.
        #[arg(short, long)]
        output: PathBuf,
        /// Frame size as WIDTHxHEIGHT.
        #[arg(long, default_value = "1280x720", value_parser = parse_size)]
        size: (u32, u32),
        #[command(flatten)]
        scene: SceneArgs,
        /// Renderer: cpu (the software pipeline) or gpu (wgpu: a GPU, or lavapipe).
        #[arg(long, default_value = "cpu")]
        backend: limner::Backend,
        /// Scene time of frame 0 in seconds.
        #[arg(long, default_value_t = 0.0)]
        time: f32,
        /// Frames to render: N (frames 0..N), A..B (A to B, B excluded) or A..=B.
        #[arg(long, default_value = "1")]
        frames: FrameRange,
        /// Frames per second of the animation (frame k shows time + k/fps).
        #[arg(long, default_value_t = 24.0)]
        fps: f32,
        /// Render only shard I of N of the frames (contiguous chunks), into a directory.
        /// Without it: from SLURM_ARRAY_TASK_ID and SLURM_ARRAY_TASK_COUNT (or _MIN/_MAX),
        /// or from JOB_COMPLETION_INDEX with --shards N; else all frames.
        #[arg(long)]
        shard: Option<Shard>,
        /// The shard count when the index comes from the environment: with Slurm, the
        /// array task id is then the shard index itself (to re-submit some shards).
        #[arg(long)]
        shards: Option<u32>,
        /// Keep the frames already in the directory that are complete and match the
        /// shard's manifest; render only the missing ones.
        #[arg(long)]
        resume: bool,
        /// Triangles of the built-in spheres scene.
        #[arg(long, default_value_t = 102_400)]
        triangles: usize,
        /// Worker threads for the CPU pipeline (default: one per core; frames are the same).
        #[arg(long)]
        threads: Option<usize>,
        /// Tone curve before the sRGB encode: none (clamp), reinhard (x/(1+x)), aces
        /// (Narkowicz's ACES fit) or neutral (Khronos PBR Neutral).
        #[arg(long, default_value = "none")]
        tonemap: limner::engine::ToneMapper,
        /// Exposure in EV: linear color is multiplied by 2^EV before the tone curve.
        #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
        exposure: f32,
        /// Mip-mapped texture sampling: on (trilinear, as each sampler says) or off (level
        /// 0 only).
        #[arg(long, default_value = "on", value_parser = parse_on_off)]
        mipmaps: bool,
    },
    /// Merge and verify a render directory's shard manifests (missing, duplicate and
    /// tampered frames); with --check, re-render a sample here and compare the hashes;
    /// with -o, write the animation as a GIF or a contact sheet as a PNG.
    Assemble {
        /// The render directory (`limner render --frames ... -o DIR/`).
        dir: PathBuf,
        /// Re-render a sample of the frames here and compare their pixel hashes.
        #[arg(long)]
        check: bool,
        /// How many frames --check re-renders (spread over the range, first and last
        /// included; more than the frame count means all).
        #[arg(long, default_value_t = 4)]
        sample: usize,
        /// Once verified, write the animation (.gif) or a contact sheet (.png).
        #[arg(short, long)]
        output: Option<PathBuf>,
        /// Contact sheet: frames per row (default: about square).
        #[arg(long)]
        columns: Option<u32>,
        /// Contact sheet: width of each frame in pixels (at most the frame's width).
        #[arg(long, default_value_t = 160)]
        thumb_width: u32,
        /// Worker threads for the CPU pipeline of --check.
        #[arg(long)]
        threads: Option<usize>,
    },
    /// Describe a glTF file: scenes, node tree, meshes and triangles, materials, textures,
    /// cameras, lights, animations, skins.
    Info {
        /// The .gltf or .glb file.
        file: PathBuf,
    },
    /// Render the built-in `spinning_cube` scene at a given time to a PNG file.
    Demo {
        /// Output PNG path.
        #[arg(short, long, default_value = "demo.png")]
        output: PathBuf,
        /// Frame size as WIDTHxHEIGHT.
        #[arg(long, default_value = "960x540", value_parser = parse_size)]
        size: (u32, u32),
        /// Scene time in seconds.
        #[arg(long, default_value_t = 0.0)]
        time: f32,
        /// Renderer: cpu (the software pipeline) or gpu (wgpu: a GPU, or lavapipe).
        #[arg(long, default_value = "cpu")]
        backend: limner::Backend,
    },
    /// Time the standard benchmark scene (BENCHMARK.md) and print one line per run.
    Bench {
        /// The scene: `spheres`.
        #[arg(default_value = "spheres")]
        scene: String,
        /// Triangles in the scene.
        #[arg(long, default_value_t = 102_400)]
        triangles: usize,
        /// Frame size as WIDTHxHEIGHT.
        #[arg(long, default_value = "1920x1080", value_parser = parse_size)]
        size: (u32, u32),
        /// Timed frames (at least 1).
        #[arg(long, default_value_t = 30)]
        frames: u64,
        /// Untimed frames first (they count for the camera path).
        #[arg(long, default_value_t = 3)]
        warmup: u64,
        /// Renderer: cpu or gpu.
        #[arg(long, default_value = "cpu")]
        backend: limner::Backend,
        /// Worker threads for the CPU pipeline (default: one per core).
        #[arg(long)]
        threads: Option<usize>,
        /// Adds a ground plane under the spheres (the scene shadows are measured on).
        #[arg(long)]
        ground: bool,
        /// Adds the ground plane and a 2048² shadow map to the light (what shadows cost,
        /// against --ground).
        #[arg(long)]
        shadows: bool,
        /// Multisampling: 1 or 4 samples per pixel.
        #[arg(long, default_value_t = 1)]
        msaa: u32,
    },
    /// Render a glTF file or a built-in scene for some frames and report the time of every
    /// system and stage.
    Profile {
        /// A .gltf or .glb file to profile (instead of a built-in scene).
        file: Option<PathBuf>,
        /// Built-in scene: spinning_cube or spheres (the standard benchmark scene); with a
        /// FILE, the file's scene index or name.
        #[arg(long)]
        scene: Option<String>,
        /// With a FILE: camera index or auto.
        #[arg(long, default_value = "file")]
        camera: CameraChoice,
        /// Frames to render and record.
        #[arg(long, default_value_t = 120)]
        frames: u64,
        /// Frame size as WIDTHxHEIGHT.
        #[arg(long, default_value = "1280x720", value_parser = parse_size)]
        size: (u32, u32),
        /// Triangles in the spheres scene.
        #[arg(long, default_value_t = 102_400)]
        triangles: usize,
        /// Worker threads for the parallel stages (default: one per core).
        #[arg(long)]
        threads: Option<usize>,
        /// Renderer: cpu (the software pipeline) or gpu (wgpu: a GPU, or lavapipe).
        #[arg(long, default_value = "cpu")]
        backend: limner::Backend,
        /// Multisampling: 1 or 4 samples per pixel.
        #[arg(long, default_value_t = 1)]
        msaa: u32,
        /// Write a Chrome trace-event JSON file (open it in Perfetto).
        #[arg(long)]
        trace: Option<PathBuf>,
        /// Write per-frame timings as CSV.
        #[arg(long)]
        csv: Option<PathBuf>,
        /// Write a PNG plot of per-stage time for each frame.
        #[arg(long)]
        plot: Option<PathBuf>,
    },
}

fn parse_on_off(s: &str) -> Result<bool, String> {
    match s {
        "on" => Ok(true),
        "off" => Ok(false),
        _ => Err(format!("expected on or off, got {s:?}")),
    }
}

fn parse_size(s: &str) -> Result<(u32, u32), String> {
    let (w, h) = s
        .split_once(['x', 'X'])
        .ok_or_else(|| format!("expected WIDTHxHEIGHT, got {s:?}"))?;
    let parse = |v: &str| v.trim().parse::<u32>().map_err(|e| format!("{v:?}: {e}"));
    Ok((parse(w)?, parse(h)?))
}

/// The median and 95th percentile (nearest rank) of frame times, in milliseconds.
fn median_p95(mut ms: Vec<f64>) -> (f64, f64) {
    ms.sort_by(f64::total_cmp);
    let rank = |p: f64| ms[((p * ms.len() as f64).ceil() as usize).clamp(1, ms.len()) - 1];
    (rank(0.5), rank(0.95))
}

/// `--animation`: one of the file's animations, or all of them.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum AnimationArg {
    Index(usize),
    All,
}

impl AnimationArg {
    /// The index a single animation plays (0 for `all`, where it is unused).
    fn index(self) -> usize {
        match self {
            AnimationArg::Index(i) => i,
            AnimationArg::All => 0,
        }
    }
}

fn parse_animation(s: &str) -> Result<AnimationArg, String> {
    if s == "all" {
        return Ok(AnimationArg::All);
    }
    s.parse()
        .map(AnimationArg::Index)
        .map_err(|_| format!("{s:?}: expected an animation index or `all`"))
}

fn run(cli: Cli) -> Result<(), FarmError> {
    match cli.command {
        Command::Bench {
            scene,
            triangles,
            size: (w, h),
            frames,
            warmup,
            backend,
            threads,
            ground,
            shadows,
            msaa,
        } => {
            if scene != "spheres" {
                return Err(limner::LimnerError::InvalidParameter {
                    name: "scene",
                    value: scene,
                    expected: "spheres (the standard benchmark scene)",
                }
                .into());
            }
            let mut app = limner::app(w, h, backend)?;
            if let Some(n) = threads {
                app.set_threads(n)?;
            }
            app.set_profiling(false);
            app.set_antialiasing(limner::engine::Antialiasing::msaa(msaa)?);
            let built = limner::scenes::spheres(&mut app, triangles)?;
            if ground || shadows {
                limner::scenes::spheres_ground(&mut app)?;
            }
            if shadows {
                limner::scenes::spheres_shadows(&mut app);
            }
            let animated = limner::scenes::Animated::Spheres {
                camera: built.camera,
            };
            let mut times = Vec::new();
            for frame in 0..warmup + frames.max(1) {
                // Timed: move the camera, run the schedule, have the RGBA8 bytes in memory.
                let start = std::time::Instant::now();
                animated.advance(&mut app, frame)?;
                let bytes = app.render()?.color().len();
                let elapsed = start.elapsed().as_secs_f64() * 1e3;
                std::hint::black_box(bytes);
                if frame >= warmup {
                    times.push(elapsed);
                }
            }
            let (median, p95) = median_p95(times);
            let shadows = match (ground, shadows) {
                (_, true) => " ground shadows=2048",
                (true, false) => " ground",
                _ => "",
            };
            let shadows = if msaa > 1 {
                format!("{shadows} msaa={msaa}")
            } else {
                shadows.to_owned()
            };
            println!(
                "backend=limner-{backend} tris={} size={w}x{h}{shadows} ms_per_frame_median={median:.2} ms_p95={p95:.2}",
                built.triangles
            );
        }
        Command::Demo {
            output,
            size: (w, h),
            time,
            backend,
        } => {
            let mut app = limner::app(w, h, backend)?;
            limner::scenes::spinning_cube(&mut app)?;
            app.update(time)?;
            app.render()?.save_png(&output)?;
            println!("wrote {}", output.display());
        }
        Command::Render {
            file,
            output,
            size: (width, height),
            scene,
            backend,
            time,
            frames,
            fps,
            shard,
            shards,
            resume,
            triangles,
            threads,
            tonemap,
            exposure,
            mipmaps,
        } => {
            let settings = limner::farm::scene::Settings {
                source: source(file.as_deref(), &scene, triangles)?,
                width,
                height,
                backend: backend.to_string(),
                time,
                fps,
                frames,
                shadows: scene.shadows.then_some(scene.shadow_size),
                tonemap: (tonemap != limner::engine::ToneMapper::None).then(|| tonemap.to_string()),
                exposure,
                environment: scene.environment.clone(),
                environment_background: scene.environment_background,
                mipmaps,
                msaa: scene.msaa,
                ssaa: scene.ssaa,
            };
            let sharding = Sharding {
                shard,
                shards,
                resume,
            };
            render(&settings, &output, sharding, threads)?
        }
        Command::Assemble {
            dir,
            check,
            sample,
            output,
            columns,
            thumb_width,
            threads,
        } => assemble(
            &dir,
            if check { sample } else { 0 },
            output.as_deref(),
            (columns, thumb_width),
            threads,
        )?,
        // Its own exit codes (0, 1, 2): `main` runs it before `run`.
        Command::Diff { .. } => unreachable!("limner diff is handled in main"),
        Command::Info { file } => {
            let info = limner::systems::io::gltf::GltfFile::open(&file)?.info();
            println!("{}", file.display());
            print!("{info}");
        }
        Command::Profile {
            file,
            scene,
            camera,
            frames,
            size: (w, h),
            triangles,
            threads,
            backend,
            msaa,
            trace,
            csv,
            plot,
        } => {
            let mut app = limner::app(w, h, backend)?;
            if let Some(n) = threads {
                app.set_threads(n)?;
            }
            app.set_antialiasing(limner::engine::Antialiasing::msaa(msaa)?);
            let frames = frames.max(1);
            app.set_profile_capacity(frames as usize);
            let (animated, scene) = match &file {
                Some(path) => {
                    let args = SceneArgs {
                        scene: scene.clone(),
                        camera,
                        animation: AnimationArg::Index(0),
                        shadows: false,
                        shadow_size: 2048,
                        environment: None,
                        environment_background: false,
                        msaa: 1,
                        ssaa: 1,
                    };
                    load(&mut app, path, &args)?;
                    (
                        limner::scenes::Animated::Clock { fps: 30.0 },
                        path.display().to_string(),
                    )
                }
                None => {
                    let name = scene.unwrap_or_else(|| "spinning_cube".into());
                    (limner::scenes::by_name(&name, &mut app, triangles)?, name)
                }
            };
            let bar = ProgressBar::new(frames).with_style(
                ProgressStyle::with_template("{msg} [{bar:40}] {pos}/{len} frames ({eta} left)")
                    .unwrap_or_else(|_| ProgressStyle::default_bar()),
            );
            bar.set_message(format!("profiling {scene} at {w}x{h} ({backend})"));
            for frame in 0..frames {
                animated.advance(&mut app, frame)?;
                app.render()?;
                bar.inc(1);
            }
            bar.finish_and_clear();
            let profile = app.profile();
            if let Some(path) = &trace {
                profile.write_chrome_trace(path)?;
                println!("wrote trace {}", path.display());
            }
            if let Some(path) = &csv {
                profile.write_csv(path)?;
                println!("wrote csv {}", path.display());
            }
            if let Some(path) = &plot {
                profile.write_plot(path)?;
                println!("wrote plot {}", path.display());
            }
            let stats = app.stats();
            println!(
                "{scene} {w}x{h}, {} triangles in, {} rasterized, {} pixels shaded, overdraw {:.2} (last frame)",
                stats.triangles_in,
                stats.triangles_rasterized,
                stats.pixels_shaded,
                stats.overdraw()
            );
            print!("{}", profile.table());
            print!("{}", profile.views_table());
        }
    }
    Ok(())
}

/// Spawns a glTF file's scene into `app` with its view set up.
fn load(
    app: &mut limner::engine::App,
    file: &std::path::Path,
    args: &SceneArgs,
) -> limner::Result<()> {
    use limner::systems::io::gltf::{SceneChoice, SpawnOptions};
    let options = SpawnOptions {
        scene: SceneChoice::from_arg(args.scene.as_deref()),
        animation: Some(args.animation.index()),
        all_animations: args.animation == AnimationArg::All,
    };
    limner::systems::io::gltf::load(app, file, &options, args.camera)?;
    if args.shadows {
        let settings = limner::engine::ShadowSettings::with_map_size(args.shadow_size);
        limner::systems::io::gltf::cast_shadows(app, settings)?;
    }
    if let Some(path) = &args.environment {
        limner::farm::scene::light_with_environment(app, path, args.environment_background)?;
    }
    Ok(())
}

/// The scene a `render` draws: FILE (with `--scene` as its scene), or `--scene NAME`.
fn source(
    file: Option<&Path>,
    args: &SceneArgs,
    triangles: usize,
) -> Result<limner::farm::scene::Source, FarmError> {
    use limner::farm::scene::Source;
    let camera = match args.camera {
        CameraChoice::FileOrAuto => "file".to_owned(),
        CameraChoice::Auto => "auto".to_owned(),
        CameraChoice::Index(n) => n.to_string(),
    };
    Ok(match (file, &args.scene) {
        (Some(path), scene) => Source::File {
            // Absolute, so that `assemble --check` finds it from another directory.
            path: std::fs::canonicalize(path).unwrap_or_else(|_| path.to_owned()),
            scene: scene.clone(),
            camera,
            animation: args.animation.index(),
            all_animations: args.animation == AnimationArg::All,
        },
        (None, Some(name)) => {
            if !limner::scenes::NAMES.contains(&name.as_str()) {
                return Err(limner::LimnerError::InvalidParameter {
                    name: "scene",
                    value: name.clone(),
                    expected: "with no FILE, a built-in scene: spinning_cube or spheres",
                }
                .into());
            }
            Source::Builtin {
                name: name.clone(),
                triangles,
            }
        }
        (None, None) => {
            return Err(FarmError::Usage(
                "render needs a FILE (.gltf or .glb) or --scene NAME (spinning_cube, spheres)"
                    .into(),
            ));
        }
    })
}

/// How a directory render is split among farm tasks.
#[derive(Debug, Clone, Copy)]
struct Sharding {
    shard: Option<Shard>,
    shards: Option<u32>,
    resume: bool,
}

fn progress_bar(frames: u64, message: String) -> ProgressBar {
    let bar = ProgressBar::new(frames).with_style(
        ProgressStyle::with_template("{msg} [{bar:40}] {pos}/{len} frames ({eta} left)")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    bar.set_message(message);
    bar
}

/// `limner render`: one PNG, a GIF, or (one shard of) the frames into a directory.
fn render(
    settings: &limner::farm::scene::Settings,
    output: &Path,
    sharding: Sharding,
    threads: Option<usize>,
) -> Result<(), FarmError> {
    settings.validate()?;
    let gif = output
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("gif"));
    let directory = !gif
        && (settings.frames.len() > 1
            || output.is_dir()
            || output.as_os_str().to_string_lossy().ends_with(['/', '\\']));
    if !directory && (sharding.shard.is_some() || sharding.shards.is_some() || sharding.resume) {
        return Err(FarmError::Usage(format!(
            "--shard, --shards and --resume render into a directory, not into {}",
            output.display()
        )));
    }
    let start = std::time::Instant::now();
    if directory {
        return render_shard(settings, output, sharding, threads);
    }
    let (mut app, mut timeline) = settings.build(threads)?;
    if !gif {
        let frame = timeline.render(&mut app, settings.frames.start)?;
        limner::farm::store::write_png(output, frame.width(), frame.height(), frame.color())?;
        println!(
            "wrote {} ({:.0} ms)",
            output.display(),
            start.elapsed().as_secs_f64() * 1e3
        );
        return Ok(());
    }
    let mut writer = limner::engine::GifWriter::create(output, settings.fps)?;
    let bar = progress_bar(
        settings.frames.len(),
        format!("rendering {}", settings.source),
    );
    for frame in settings.frames.iter() {
        writer.add(timeline.render(&mut app, frame)?)?;
        bar.inc(1);
    }
    bar.finish_and_clear();
    println!(
        "wrote {} frames to {} ({:.1} ms per frame)",
        settings.frames.len(),
        output.display(),
        start.elapsed().as_secs_f64() * 1e3 / settings.frames.len() as f64
    );
    Ok(())
}

/// `limner render ... -o DIR/`: this task's shard of the frames, with its manifest.
fn render_shard(
    settings: &limner::farm::scene::Settings,
    dir: &Path,
    sharding: Sharding,
    threads: Option<usize>,
) -> Result<(), FarmError> {
    let (shard, from) = limner::farm::frames::resolve(sharding.shard, sharding.shards, |var| {
        std::env::var(var).ok()
    })?;
    let frames = shard.frames(settings.frames);
    let job = limner::farm::render::ShardJob {
        settings,
        shard,
        dir,
        resume: sharding.resume,
        threads,
    };
    let bar = progress_bar(
        frames.len(),
        format!("shard {shard}: rendering {}", settings.source),
    );
    let start = std::time::Instant::now();
    let result = limner::farm::render::render_shard(&job, |_| bar.inc(1));
    bar.finish_and_clear();
    let report = result?;
    for (frame, why) in &report.replaced {
        eprintln!("frame {frame}: the file there {why}; rendered again");
    }
    let per_frame = if report.rendered.is_empty() {
        String::new()
    } else {
        format!(
            ", {:.1} ms per rendered frame",
            start.elapsed().as_secs_f64() * 1e3 / report.rendered.len() as f64
        )
    };
    println!(
        "shard {shard} (from {from}, contiguous): frames {} of {}: {} rendered, {} reused; \
         wrote {}{per_frame}",
        if frames.is_empty() {
            "none".to_owned()
        } else {
            frames.to_string()
        },
        settings.frames,
        report.rendered.len(),
        report.reused.len(),
        report.manifest.display()
    );
    Ok(())
}

/// `limner assemble`: verify a render directory, then write its GIF or contact sheet.
fn assemble(
    dir: &Path,
    sample: usize,
    output: Option<&Path>,
    (columns, thumb_width): (Option<u32>, u32),
    threads: Option<usize>,
) -> Result<(), FarmError> {
    use limner::farm::sheet::{OutputKind, write_contact_sheet, write_gif};
    let kind = output.map(OutputKind::of).transpose()?;
    let report = limner::farm::assemble::assemble(
        dir,
        limner::farm::assemble::CheckOptions { sample, threads },
    )?;
    println!("{report}");
    if !report.ok() {
        return Err(FarmError::Incomplete {
            dir: dir.to_owned(),
            summary: report.summary(),
        });
    }
    let frames: Vec<PathBuf> = report.frames.values().cloned().collect();
    match (output, kind) {
        (Some(path), Some(OutputKind::Gif)) => {
            write_gif(path, &frames, report.settings.fps)?;
            println!("wrote {} ({} frames)", path.display(), frames.len());
        }
        (Some(path), Some(OutputKind::ContactSheet)) => {
            let (w, h) = write_contact_sheet(path, &frames, columns, thumb_width)?;
            println!(
                "wrote {} (contact sheet of {} frames, {w}x{h})",
                path.display(),
                frames.len()
            );
        }
        _ => {}
    }
    Ok(())
}

/// `limner diff`: exit 0 within the tolerance, 1 outside, 2 on unreadable input.
fn diff(
    actual: &Path,
    expected: &Path,
    tolerance: &limner::testing::Tolerance,
    output: Option<&Path>,
) -> ExitCode {
    use limner::testing::{Comparison, Pixels, difference_image, read_png, write_png};
    let (a, b) = match (read_png(actual), read_png(expected)) {
        (Ok(a), Ok(b)) => (a, b),
        (Err(e), _) | (_, Err(e)) => {
            eprintln!("limner diff: {e}");
            return ExitCode::from(2);
        }
    };
    let Some(comparison) = Comparison::measure((&a).into(), (&b).into()) else {
        eprintln!(
            "limner diff: the images differ in size: {} is {}x{}, {} is {}x{}",
            actual.display(),
            a.width(),
            a.height(),
            expected.display(),
            b.width(),
            b.height()
        );
        return ExitCode::from(2);
    };
    let mut comparison = comparison.with_flip((&a).into(), (&b).into());
    let verdicts = comparison.check(tolerance, Pixels::from(&a), Pixels::from(&b));
    println!("{}", comparison.summary());
    for v in &verdicts {
        println!("{v}");
    }
    if let Some(path) = output {
        let image = difference_image((&a).into(), (&b).into(), |_| true);
        if let Err(e) = write_png(path, (&image).into()) {
            eprintln!("limner diff: {e}");
            return ExitCode::from(2);
        }
        println!("wrote {}", path.display());
    }
    if verdicts.iter().all(|v| v.passed) {
        println!("verdict: within {tolerance}");
        ExitCode::SUCCESS
    } else {
        println!("verdict: outside {tolerance}");
        ExitCode::from(1)
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    if let Command::Diff {
        actual,
        expected,
        tolerance,
        output,
    } = &cli.command
    {
        return diff(actual, expected, tolerance, output.as_deref());
    }
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("limner: {e}");
            ExitCode::FAILURE
        }
    }
}
