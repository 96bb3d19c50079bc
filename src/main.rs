//! The `limner` command line: render glTF files (one frame, or an animation as PNGs or a
//! GIF), describe them, profile a scene frame by frame, time the benchmark scene.

use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};
use std::path::PathBuf;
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
    /// Scene of the file: its index or name (default: the file's default scene).
    #[arg(long)]
    scene: Option<String>,
    /// Camera: the file's camera index, or `auto` for a default camera framing the scene
    /// (default: the file's first camera, else auto).
    #[arg(long, default_value = "file")]
    camera: limner::systems::io::gltf::CameraChoice,
    /// Animation to play (index in the file's animations).
    #[arg(long, default_value_t = 0)]
    animation: usize,
    /// Shadows from the file's lights (or the default key light): shadow maps with PCF.
    #[arg(long)]
    shadows: bool,
    /// Shadow map size in texels per side (with --shadows).
    #[arg(long, default_value_t = 2048)]
    shadow_size: u32,
}

#[derive(Subcommand)]
enum Command {
    /// Render a glTF 2.0 file (.gltf or .glb) to a PNG; with --frames, an animation to a
    /// directory of PNGs or a GIF.
    Render {
        /// The .gltf or .glb file.
        file: PathBuf,
        /// Output: a .png for one frame; a directory (PNG per frame) or a .gif with --frames.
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
        /// Scene time of the (first) frame in seconds.
        #[arg(long, default_value_t = 0.0)]
        time: f32,
        /// Frames to render (an animation).
        #[arg(long, default_value_t = 1)]
        frames: u64,
        /// Frames per second of the animation.
        #[arg(long, default_value_t = 24.0)]
        fps: f32,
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
        camera: limner::systems::io::gltf::CameraChoice,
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

fn run(cli: Cli) -> limner::Result<()> {
    match cli.command {
        Command::Bench {
            scene,
            triangles,
            size: (w, h),
            frames,
            warmup,
            backend,
            threads,
        } => {
            if scene != "spheres" {
                return Err(limner::LimnerError::InvalidParameter {
                    name: "scene",
                    value: scene,
                    expected: "spheres (the standard benchmark scene)",
                });
            }
            let mut app = limner::app(w, h, backend)?;
            if let Some(n) = threads {
                app.set_threads(n)?;
            }
            app.set_profiling(false);
            let built = limner::scenes::spheres(&mut app, triangles)?;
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
            println!(
                "backend=limner-{backend} tris={} size={w}x{h} ms_per_frame_median={median:.2} ms_p95={p95:.2}",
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
            size: (w, h),
            scene,
            backend,
            time,
            frames,
            fps,
        } => render(&file, &output, (w, h), &scene, backend, time, frames, fps)?,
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
            trace,
            csv,
            plot,
        } => {
            let mut app = limner::app(w, h, backend)?;
            if let Some(n) = threads {
                app.set_threads(n)?;
            }
            let frames = frames.max(1);
            app.set_profile_capacity(frames as usize);
            let (animated, scene) = match &file {
                Some(path) => {
                    let args = SceneArgs {
                        scene: scene.clone(),
                        camera,
                        animation: 0,
                        shadows: false,
                        shadow_size: 2048,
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
    let scene = match &args.scene {
        None => SceneChoice::Default,
        Some(s) => match s.parse() {
            Ok(i) => SceneChoice::Index(i),
            Err(_) => SceneChoice::Name(s.clone()),
        },
    };
    let options = SpawnOptions {
        scene,
        animation: Some(args.animation),
    };
    limner::systems::io::gltf::load(app, file, &options, args.camera)?;
    if args.shadows {
        let settings = limner::engine::ShadowSettings::with_map_size(args.shadow_size);
        limner::systems::io::gltf::cast_shadows(app, settings)?;
    }
    Ok(())
}

/// `limner render`: one PNG, or `frames` frames at `fps` into a directory or a GIF.
#[allow(clippy::too_many_arguments)]
fn render(
    file: &std::path::Path,
    output: &std::path::Path,
    (w, h): (u32, u32),
    args: &SceneArgs,
    backend: limner::Backend,
    time: f32,
    frames: u64,
    fps: f32,
) -> limner::Result<()> {
    if !(fps > 0.0 && fps.is_finite()) {
        return Err(limner::LimnerError::InvalidParameter {
            name: "fps",
            value: fps.to_string(),
            expected: "finite and > 0",
        });
    }
    let mut app = limner::app(w, h, backend)?;
    load(&mut app, file, args)?;
    app.update(time)?;
    let start = std::time::Instant::now();
    if frames <= 1 {
        app.render()?.save_png(output)?;
        println!(
            "wrote {} ({:.0} ms)",
            output.display(),
            start.elapsed().as_secs_f64() * 1e3
        );
        return Ok(());
    }
    let gif = output
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("gif"));
    let mut writer = if gif {
        Some(limner::engine::GifWriter::create(output, fps)?)
    } else {
        std::fs::create_dir_all(output).map_err(|e| limner::LimnerError::Io {
            path: output.to_owned(),
            message: e.to_string(),
        })?;
        None
    };
    let bar = ProgressBar::new(frames).with_style(
        ProgressStyle::with_template("{msg} [{bar:40}] {pos}/{len} frames ({eta} left)")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    bar.set_message(format!("rendering {}", file.display()));
    for frame in 0..frames {
        if frame > 0 {
            app.update(1.0 / fps)?;
        }
        let image = app.render()?;
        match &mut writer {
            Some(gif) => gif.add(image)?,
            None => image.save_png(output.join(format!("frame_{frame:04}.png")))?,
        }
        bar.inc(1);
    }
    bar.finish_and_clear();
    println!(
        "wrote {frames} frames to {} ({:.1} ms per frame)",
        output.display(),
        start.elapsed().as_secs_f64() * 1e3 / frames as f64
    );
    Ok(())
}

fn main() -> ExitCode {
    match run(Cli::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("limner: {e}");
            ExitCode::FAILURE
        }
    }
}
