//! A textured cube and an orbiting sphere, lit by a point light and a directional light
//! that both cast shadows: 60 frames of animation written as PNG files into
//! `spinning_cube/` in the current directory (or OUTPUT_DIR). Run with
//! `cargo run --release --example spinning_cube [-- OUTPUT_DIR] [-- --fast]`; `--fast`
//! renders 6 small frames (what CI runs).

use std::path::PathBuf;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let fast = args.iter().any(|a| a == "--fast");
    let dir = args
        .iter()
        .find(|a| !a.starts_with("--"))
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("spinning_cube"));
    std::fs::create_dir_all(&dir)?;
    let ((width, height), frames) = if fast {
        ((320, 240), 6)
    } else {
        ((640, 480), 60)
    };

    let mut app = limner::cpu_app(width, height)?;
    limner::scenes::spinning_cube(&mut app)?;

    let start = std::time::Instant::now();
    for frame in 0..frames {
        if frame > 0 {
            app.update(1.0 / 30.0)?;
        }
        app.render()?
            .save_png(dir.join(format!("frame_{frame:03}.png")))?;
    }
    let dir = std::fs::canonicalize(&dir)?;
    println!(
        "wrote {frames} frames ({width}x{height}) to {} in {:.2} s",
        dir.display(),
        start.elapsed().as_secs_f64()
    );
    Ok(())
}
