//! `cargo xtask animate RUN_DIR... [--out FILE] [--fps F] [--speed X] [--at T]`: the animation of
//! one run, or of two side by side (`rollnash_viz::animate`), as a GIF; with `--out FILE.png` one
//! frame, at time `--at` (the README's still).

use crate::outdir;
use rollnash_viz::Run;
use rollnash_viz::animate::{self, Options};
use std::path::PathBuf;

/// Arguments of `cargo xtask animate`.
#[derive(clap::Args)]
pub struct Args {
    /// One or two run directories (each with trajectory.csv and metrics.json).
    #[arg(required = true, num_args = 1..=animate::MAX_RUNS)]
    runs: Vec<PathBuf>,
    /// Output file: .gif (the animation) or .png (one frame at --at). Default:
    /// RUN_DIR/animation.gif of the first run.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Frames per second, in (0, 50].
    #[arg(long, default_value_t = 25.0)]
    fps: f64,
    /// Simulated seconds per second of animation, in (0, 100].
    #[arg(long, default_value_t = 1.0)]
    speed: f64,
    /// The time (s) of the frame a .png output shows (default: the middle of the first run).
    #[arg(long)]
    at: Option<f64>,
}

/// Runs `cargo xtask animate`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let start = std::time::Instant::now();
    let opts = Options {
        fps: args.fps,
        speed: args.speed,
    };
    opts.check()?;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| args.runs[0].join("animation.gif"));
    let png = animate::output_is_png(&out, args.at)
        .map_err(|e| crate::usage_or_error(e.is_usage(), e))?;
    outdir::check_file("--out", &out)?;
    let runs = args
        .runs
        .iter()
        .map(|d| Run::load(d))
        .collect::<Result<Vec<_>, _>>()?;
    if png {
        let t = animate::frame_time(&runs[0], &args.runs[0], args.at)?;
        outdir::write_file(&out, animate::frame_png(&runs, t)?)?;
        println!(
            "animate: frame at t = {t:.2} s written to {} ({:.2} s)",
            out.display(),
            start.elapsed().as_secs_f64()
        );
        return Ok(());
    }
    let frames = animate::frame_count(&runs, &opts);
    let bytes = animate::gif(&runs, &opts)?;
    outdir::write_file(&out, &bytes)?;
    println!(
        "animate: {frames} frames at {} fps ({}x) written to {} ({:.1} MB) in {:.2} s",
        opts.fps,
        opts.speed,
        out.display(),
        bytes.len() as f64 / 1e6,
        start.elapsed().as_secs_f64()
    );
    Ok(())
}
