//! The animation of a flight: a GIF with, per run, a 3-D perspective view beside a top view
//! (two runs one above the other, on the same axes), each drone drawn as its X frame tilted by
//! its attitude ([`crate::geometry`]), the cables, the payload, Drone 1's reference path and the
//! last [`TRAIL_S`] seconds of every body's path; the time, the run and its current numbers in the
//! corner. A cable is red while it is slack (T <= 0); after a divergence or a controller failure
//! the run's last state stays on screen with the event in red.
//!
//! Frame k shows time `t_k = k speed / fps` (the sample at or before it). Frames are drawn in
//! parallel (rayon) in chunks, then mapped to a fixed palette (the 6x6x6 colour cube, every
//! colour of [`crate::style`] is on it), reduced to the rectangle that changed since the previous
//! frame (unchanged pixels transparent) and LZW-compressed in parallel: each step is a function of
//! the frame index alone, so the bytes do not depend on the thread count.
//!
//! The checks of `cargo xtask animate`'s output file and frame time are here too
//! ([`output_is_png`], [`frame_time`]).

use crate::error::VizError;
use crate::font::{FAMILY, register};
use crate::geometry::{Camera, P3, Scene, TopView};
use crate::run::Run;
use crate::style;
use plotters::coord::Shift;
use plotters::prelude::*;
use rayon::prelude::*;
use std::borrow::Cow;
use std::path::Path;

/// How long a trail is (s).
pub const TRAIL_S: f64 = 4.0;
/// The most frames of one animation.
pub const MAX_FRAMES: usize = 6000;
/// The fastest playback ([`Options::check`]): simulated seconds per second of animation.
pub const MAX_SPEED: f64 = 100.0;
/// The highest frame rate ([`Options::check`]).
pub const MAX_FPS: f64 = 50.0;
/// The most runs side by side.
pub const MAX_RUNS: usize = 2;
/// Width and height of the 3-D panel (px).
pub const VIEW3D: (u32, u32) = (440, 360);
/// Width and height of the top-view panel (px).
pub const TOP: (u32, u32) = (360, 360);
/// Frames drawn at once (bounds the memory: a chunk of RGB frames).
const CHUNK: usize = 48;
/// The transparent palette index (outside the colour cube's 216 entries).
const TRANSPARENT: u8 = 255;

/// What to animate and how fast.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Options {
    /// Frames per second of the GIF, in (0, 50].
    pub fps: f64,
    /// Simulated seconds per second of the GIF, in (0, 100].
    pub speed: f64,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            fps: 25.0,
            speed: 1.0,
        }
    }
}

impl Options {
    /// Checks the ranges.
    pub fn check(&self) -> Result<(), VizError> {
        if !(self.fps > 0.0 && self.fps <= MAX_FPS) {
            return Err(VizError::BadArgument {
                name: "fps",
                value: self.fps,
                reason: "must be in (0, 50] frames per second",
            });
        }
        if !(self.speed > 0.0 && self.speed <= MAX_SPEED) {
            return Err(VizError::BadArgument {
                name: "speed",
                value: self.speed,
                reason: "must be in (0, 100] simulated seconds per second",
            });
        }
        Ok(())
    }
}

/// The fixed views of an animation: one camera and one top view for every run (same axes).
#[derive(Clone, Debug)]
pub struct Views {
    camera: Camera,
    top: TopView,
    floor_z: f64,
    grid: Vec<(P3, P3)>,
    size: (u32, u32),
}

/// Bounding box of the finite points (clamped to the reference's box +- 3 m, so that a diverging
/// run does not shrink the picture to a dot).
fn bounds(runs: &[Run]) -> (P3, P3) {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    let add = |p: &P3, lo: &mut P3, hi: &mut P3| {
        if p.iter().all(|v| v.is_finite()) {
            for a in 0..3 {
                lo[a] = lo[a].min(p[a]);
                hi[a] = hi[a].max(p[a]);
            }
        }
    };
    for r in runs {
        for p in &r.reference {
            add(p, &mut lo, &mut hi);
        }
    }
    if !lo[0].is_finite() {
        lo = [-1.0; 3];
        hi = [1.0; 3];
    }
    let (rlo, rhi) = (lo.map(|v| v - 3.0), hi.map(|v| v + 3.0));
    for r in runs {
        for p in r.drone.iter().flatten().chain(&r.payload) {
            let c = [0, 1, 2].map(|a| p[a].clamp(rlo[a], rhi[a]));
            add(&c, &mut lo, &mut hi);
        }
    }
    // Room for the rotors around the centres.
    let pad = crate::geometry::ARM_M + 0.05;
    (lo.map(|v| v - pad), hi.map(|v| v + pad))
}

impl Views {
    /// The views of `runs`: a camera from azimuth -60 deg, elevation 25 deg fitted to the box of
    /// every body and the reference, and a top view fitted to its x-y extent.
    pub fn new(runs: &[Run]) -> Self {
        let (lo, hi) = bounds(runs);
        let center = [0, 1, 2].map(|a| 0.5 * (lo[a] + hi[a]));
        let diag = ((hi[0] - lo[0]).powi(2) + (hi[1] - lo[1]).powi(2) + (hi[2] - lo[2]).powi(2))
            .sqrt()
            .max(1.0);
        let floor_z = lo[2] - 0.3;
        let (w, h) = (VIEW3D.0 as f64, VIEW3D.1 as f64);
        // Fit: project the box corners with focal 1, then scale them into 88 % of the panel.
        let unit = Camera::looking_at(
            center,
            (-60f64).to_radians(),
            25f64.to_radians(),
            2.2 * diag,
            1.0,
            (0.0, 0.0),
        );
        let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
        for i in 0..8 {
            let c = [
                if i & 1 == 0 { lo[0] } else { hi[0] },
                if i & 2 == 0 { lo[1] } else { hi[1] },
                if i & 4 == 0 { floor_z } else { hi[2] },
            ];
            if let Some((x, y)) = unit.project(c) {
                (x0, x1, y0, y1) = (x0.min(x), x1.max(x), y0.min(y), y1.max(y));
            }
        }
        let focal = if x1 > x0 && y1 > y0 {
            (0.88 * w / (x1 - x0)).min(0.80 * h / (y1 - y0))
        } else {
            w
        };
        let camera = Camera::looking_at(
            center,
            (-60f64).to_radians(),
            25f64.to_radians(),
            2.2 * diag,
            focal,
            (
                0.5 * w - focal * 0.5 * (x0 + x1),
                0.5 * h + 14.0 - focal * 0.5 * (y0 + y1),
            ),
        );
        let span = (hi[0] - lo[0]).max(hi[1] - lo[1]).max(0.5);
        let top = TopView {
            scale: 0.80 * (TOP.0.min(TOP.1) as f64) / span,
            origin: (center[0], center[1]),
            center: (0.5 * TOP.0 as f64, 0.5 * TOP.1 as f64 + 10.0),
        };
        // The floor grid: 1 m lines over the box (0.5 m when the box is small).
        // A box spanning more than 40 lines (a foreign or hand-edited file) gets a coarser step,
        // so the grid stays at most 41 lines per axis whatever the coordinates.
        let base_step = if span < 3.0 { 0.5 } else { 1.0 };
        let step = if span.is_finite() {
            base_step * (span / (40.0 * base_step)).ceil().max(1.0)
        } else {
            f64::INFINITY
        };
        let mut grid = Vec::new();
        if step.is_finite() {
            let (gx0, gx1) = ((lo[0] / step).floor() * step, (hi[0] / step).ceil() * step);
            let (gy0, gy1) = ((lo[1] / step).floor() * step, (hi[1] / step).ceil() * step);
            // Counted, not accumulated: x + step == x for huge coordinates.
            let lines = |a: f64, b: f64| (((b - a) / step).round() as usize).min(80);
            for i in 0..=lines(gx0, gx1) {
                let x = gx0 + i as f64 * step;
                grid.push(([x, gy0, floor_z], [x, gy1, floor_z]));
            }
            for i in 0..=lines(gy0, gy1) {
                let y = gy0 + i as f64 * step;
                grid.push(([gx0, y, floor_z], [gx1, y, floor_z]));
            }
        }
        let rows = runs.len().max(1) as u32;
        Self {
            camera,
            top,
            floor_z,
            grid,
            size: (VIEW3D.0 + TOP.0, VIEW3D.1 * rows),
        }
    }

    /// The frame size (px).
    pub fn size(&self) -> (u32, u32) {
        self.size
    }
}

fn de<E: std::fmt::Display>(e: E) -> VizError {
    VizError::Draw {
        path: "animation frame".into(),
        reason: e.to_string(),
    }
}

fn px(p: (f64, f64)) -> (i32, i32) {
    // Clamped so that a far point cannot overflow the backend's integer coordinates.
    (
        p.0.clamp(-1e5, 1e5).round() as i32,
        p.1.clamp(-1e5, 1e5).round() as i32,
    )
}

/// Draws the polyline of the projected points, broken where a point does not project.
fn polyline<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    pts: impl Iterator<Item = Option<(f64, f64)>>,
    style: ShapeStyle,
) -> Result<(), VizError> {
    let mut cur: Vec<(i32, i32)> = Vec::new();
    for p in pts {
        match p {
            Some(p) => cur.push(px(p)),
            None => {
                if cur.len() > 1 {
                    area.draw(&PathElement::new(std::mem::take(&mut cur), style))
                        .map_err(de)?;
                }
                cur.clear();
            }
        }
    }
    if cur.len() > 1 {
        area.draw(&PathElement::new(cur, style)).map_err(de)?;
    }
    Ok(())
}

/// The scene of `run` at sample `k`.
pub fn scene(run: &Run, k: usize) -> Scene {
    let centers: Vec<P3> = run.drone.iter().map(|d| d[k]).collect();
    let att: Vec<[f64; 3]> = run.attitude.iter().map(|a| a[k]).collect();
    let ten: Vec<f64> = run.tension.iter().map(|t| t[k]).collect();
    Scene::new(&centers, &att, run.payload[k], &ten)
}

/// One view panel of a run at sample `k`: the reference, the trails, the cables, the frames and
/// the payload, each projected by `proj`.
fn draw_view<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    run: &Run,
    k: usize,
    proj: &dyn Fn(P3) -> Option<(f64, f64)>,
    grid: &[(P3, P3)],
) -> Result<(), VizError> {
    for (a, b) in grid {
        polyline(area, [proj(*a), proj(*b)].into_iter(), style::GRID.into())?;
    }
    let stride = (run.len() / 1500).max(1);
    polyline(
        area,
        run.reference.iter().step_by(stride).map(|p| proj(*p)),
        style::REFERENCE.stroke_width(1),
    )?;
    let dt = if run.len() > 1 {
        (run.t[run.len() - 1] - run.t[0]) / (run.len() - 1) as f64
    } else {
        1.0
    };
    let trail = ((TRAIL_S / dt.max(1e-6)) as usize).max(1);
    let k0 = k.saturating_sub(trail);
    for (j, d) in run.drone.iter().enumerate() {
        let c = style::drone(j);
        polyline(
            area,
            d[k0..=k].iter().map(|p| proj(*p)),
            c.mix(1.0).stroke_width(1),
        )?;
    }
    polyline(
        area,
        run.payload[k0..=k].iter().map(|p| proj(*p)),
        style::PAYLOAD.stroke_width(1),
    )?;
    let sc = scene(run, k);
    for (j, &c) in sc.centers.iter().enumerate() {
        let col = if sc.slack(j) {
            style::ALARM.stroke_width(3)
        } else {
            style::CABLE.stroke_width(1)
        };
        polyline(area, [proj(sc.payload), proj(c)].into_iter(), col)?;
    }
    for (j, r) in sc.rotors.iter().enumerate() {
        let c = style::drone(j);
        polyline(
            area,
            [proj(r[0]), proj(r[2])].into_iter(),
            c.stroke_width(3),
        )?;
        polyline(
            area,
            [proj(r[1]), proj(r[3])].into_iter(),
            c.stroke_width(3),
        )?;
        for p in r {
            if let Some(q) = proj(*p) {
                area.draw(&Circle::new(px(q), 4, c.stroke_width(1)))
                    .map_err(de)?;
            }
        }
    }
    if let Some(q) = proj(sc.payload) {
        area.draw(&Circle::new(px(q), 6, style::PAYLOAD.filled()))
            .map_err(de)?;
    }
    Ok(())
}

/// Draws the frame at time `t` of every run into `root` (of [`Views::size`]).
pub fn draw_frame<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    views: &Views,
    runs: &[Run],
    t: f64,
) -> Result<(), VizError> {
    root.fill(&WHITE).map_err(de)?;
    let font = |size: u32, color: RGBColor| (FAMILY, size).into_font().color(&color);
    for (r, run) in runs.iter().enumerate() {
        let k = run.sample_at(t);
        let y0 = (r as u32 * VIEW3D.1) as i32;
        let v3 = root.clone().shrink((0, y0), VIEW3D);
        let vt = root.clone().shrink((VIEW3D.0 as i32, y0), TOP);
        let cam = views.camera;
        draw_view(&v3, run, k, &|p| cam.project(p), &views.grid)?;
        // The shadow of every body on the floor, for depth.
        let fz = views.floor_z;
        for c in run
            .drone
            .iter()
            .map(|d| d[k])
            .chain(std::iter::once(run.payload[k]))
        {
            if let Some(q) = cam.project([c[0], c[1], fz]) {
                v3.draw(&Circle::new(px(q), 3, style::GRID.filled()))
                    .map_err(de)?;
            }
        }
        let top = views.top;
        draw_view(&vt, run, k, &|p| top.project(p), &[])?;
        v3.draw(&Text::new(
            "3-D view",
            (VIEW3D.0 as i32 - 80, 8),
            font(13, BLACK),
        ))
        .map_err(de)?;
        vt.draw(&Text::new(
            "top view (x right, y up)",
            (TOP.0 as i32 - 170, 8),
            font(13, BLACK),
        ))
        .map_err(de)?;
        // The corner: time, run, current numbers, events.
        let now = run.t[k];
        let e1 = {
            let (p, q) = (run.drone[0][k], run.reference[k]);
            ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)).sqrt()
        };
        let tmin = run
            .tension
            .iter()
            .map(|tj| tj[k])
            .fold(f64::INFINITY, f64::min);
        let mut lines = vec![
            (format!("t = {t:6.2} s"), 16, BLACK),
            (run.label(), 13, BLACK),
            (format!("|e1| = {e1:.3} m   T min = {tmin:.2} N"), 13, BLACK),
        ];
        if let Some(v) = run.metrics.get("pos_rmse_m") {
            lines.push((format!("run pos RMSE {v:.3} m"), 13, BLACK));
        }
        let sc = scene(run, k);
        let slack: Vec<String> = (0..run.drones)
            .filter(|&j| sc.slack(j))
            .map(|j| (j + 1).to_string())
            .collect();
        if !slack.is_empty() {
            lines.push((
                format!("SLACK cable {}", slack.join(", ")),
                15,
                style::ALARM,
            ));
        }
        if let Some(ts) = run.stop_time()
            && t >= ts
        {
            let what = if run.metrics.diverged.is_some() {
                "DIVERGED"
            } else {
                "CONTROLLER FAILED"
            };
            lines.push((format!("{what} at t = {ts:.2} s"), 15, style::ALARM));
        } else if k + 1 == run.len() && t > now + 1e-9 && !run.metrics.completed {
            lines.push((format!("stopped at t = {now:.2} s"), 15, style::ALARM));
        }
        let mut y = 6;
        for (text, size, color) in lines {
            v3.draw(&Text::new(text, (8, y), font(size, color)))
                .map_err(de)?;
            y += size as i32 + 5;
        }
        // Panel borders.
        root.draw(&Rectangle::new(
            [
                (0, y0),
                (VIEW3D.0 as i32 + TOP.0 as i32 - 1, y0 + VIEW3D.1 as i32 - 1),
            ],
            style::GRID.stroke_width(1),
        ))
        .map_err(de)?;
        root.draw(&PathElement::new(
            vec![
                (VIEW3D.0 as i32, y0),
                (VIEW3D.0 as i32, y0 + VIEW3D.1 as i32),
            ],
            style::GRID,
        ))
        .map_err(de)?;
    }
    Ok(())
}

fn check_runs(runs: &[Run]) -> Result<(), VizError> {
    if runs.is_empty() || runs.len() > MAX_RUNS {
        return Err(VizError::Limit {
            what: "runs in one animation (at least 1)".to_string(),
            value: runs.len() as f64,
            limit: MAX_RUNS as f64,
        });
    }
    Ok(())
}

/// The frame at time `t` as PNG bytes (drawn in a scratch directory, for the caller's checked
/// writer: `cargo xtask animate --out FILE.png`).
///
/// # Errors
/// [`VizError`]: bad runs, a frame that cannot be drawn, the scratch file.
pub fn frame_png(runs: &[Run], t: f64) -> Result<Vec<u8>, VizError> {
    let io = |path: &Path| {
        let path = path.to_path_buf();
        move |source| VizError::Io { path, source }
    };
    let scratch = tempfile::tempdir().map_err(io(Path::new("(scratch directory)")))?;
    let tmp = scratch.path().join("frame.png");
    write_frame_png(runs, t, &tmp)?;
    std::fs::read(&tmp).map_err(io(&tmp))
}

/// The frame at time `t` as a PNG file at `path` (the README's still of the star flight).
pub fn write_frame_png(runs: &[Run], t: f64, path: &Path) -> Result<(), VizError> {
    check_runs(runs)?;
    register().map_err(|e| VizError::Draw {
        path: path.to_path_buf(),
        reason: e.to_string(),
    })?;
    let views = Views::new(runs);
    let root = BitMapBackend::new(path, views.size()).into_drawing_area();
    draw_frame(&root, &views, runs, t)?;
    root.present().map_err(|e| VizError::Draw {
        path: path.to_path_buf(),
        reason: e.to_string(),
    })
}

/// The number of frames of `runs` at `opts`: the longest run's duration at `speed`, `fps`, plus
/// the first frame.
pub fn frame_count(runs: &[Run], opts: &Options) -> usize {
    let end = runs
        .iter()
        .filter_map(|r| r.t.last().copied())
        .fold(0.0_f64, f64::max);
    let frames = (end / opts.speed * opts.fps).floor();
    // Saturates instead of overflowing for a non-finite or huge end time (a foreign file); the
    // frame limit of `gif` then refuses it.
    if frames.is_finite() && frames >= 0.0 && frames < (usize::MAX / 2) as f64 {
        frames as usize + 1
    } else {
        usize::MAX
    }
}

/// The palette index of each channel value: the nearest of 0, 51, ..., 255.
fn level(v: u8) -> u8 {
    ((v as u16 + 25) / 51) as u8
}

/// RGB pixels to indices of the 6x6x6 colour cube (index 36 r + 6 g + b).
fn quantize(rgb: &[u8], out: &mut Vec<u8>) {
    out.clear();
    out.extend(
        rgb.chunks_exact(3)
            .map(|p| 36 * level(p[0]) + 6 * level(p[1]) + level(p[2])),
    );
}

/// The GIF's global palette: the colour cube, then black up to 256 entries.
fn palette() -> Vec<u8> {
    let mut p = Vec::with_capacity(768);
    for i in 0..256u32 {
        if i < 216 {
            p.extend([(i / 36) * 51, (i / 6 % 6) * 51, (i % 6) * 51].map(|c| c as u8));
        } else {
            p.extend([0, 0, 0]);
        }
    }
    p
}

/// Frame `cur` as a GIF frame over `prev`: the rectangle of the pixels that changed, the others
/// transparent (an unchanged frame is one transparent pixel).
fn delta_frame(
    prev: Option<&[u8]>,
    cur: &[u8],
    w: usize,
    h: usize,
    delay: u16,
) -> gif::Frame<'static> {
    let full = |buf: Vec<u8>, left: usize, top: usize, fw: usize, fh: usize, tr| gif::Frame {
        delay,
        dispose: gif::DisposalMethod::Keep,
        transparent: tr,
        left: left as u16,
        top: top as u16,
        width: fw as u16,
        height: fh as u16,
        buffer: Cow::Owned(buf),
        ..gif::Frame::default()
    };
    let Some(prev) = prev else {
        return full(cur.to_vec(), 0, 0, w, h, None);
    };
    let (mut x0, mut x1, mut y0, mut y1) = (w, 0, h, 0);
    for y in 0..h {
        let (a, b) = (&prev[y * w..(y + 1) * w], &cur[y * w..(y + 1) * w]);
        if a == b {
            continue;
        }
        let first = a.iter().zip(b).position(|(p, q)| p != q).unwrap_or(0);
        let last = w
            - 1
            - a.iter()
                .rev()
                .zip(b.iter().rev())
                .position(|(p, q)| p != q)
                .unwrap_or(0);
        x0 = x0.min(first);
        x1 = x1.max(last);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    if x0 > x1 {
        return full(vec![TRANSPARENT], 0, 0, 1, 1, Some(TRANSPARENT));
    }
    let (fw, fh) = (x1 - x0 + 1, y1 - y0 + 1);
    let mut buf = Vec::with_capacity(fw * fh);
    for y in y0..=y1 {
        for x in x0..=x1 {
            let i = y * w + x;
            buf.push(if prev[i] == cur[i] {
                TRANSPARENT
            } else {
                cur[i]
            });
        }
    }
    full(buf, x0, y0, fw, fh, Some(TRANSPARENT))
}

/// The animation of `runs` (one or two) as GIF bytes, looping.
pub fn gif(runs: &[Run], opts: &Options) -> Result<Vec<u8>, VizError> {
    check_runs(runs)?;
    opts.check()?;
    register().map_err(|e| VizError::Draw {
        path: "animation".into(),
        reason: e.to_string(),
    })?;
    let frames = frame_count(runs, opts);
    if frames > MAX_FRAMES {
        return Err(VizError::Limit {
            what: "frames of the animation (duration / speed x fps)".to_string(),
            value: frames as f64,
            limit: MAX_FRAMES as f64,
        });
    }
    let views = Views::new(runs);
    let (w, h) = views.size();
    let (wu, hu) = (w as usize, h as usize);
    // GIF delays are in hundredths of a second.
    let delay = (100.0 / opts.fps).round().clamp(1.0, 65535.0) as u16;
    let gerr = |e: gif::EncodingError| VizError::Draw {
        path: "animation".into(),
        reason: e.to_string(),
    };
    let mut out = Vec::new();
    {
        let mut enc = gif::Encoder::new(&mut out, w as u16, h as u16, &palette()).map_err(gerr)?;
        enc.set_repeat(gif::Repeat::Infinite).map_err(gerr)?;
        let mut prev: Option<Vec<u8>> = None;
        let mut start = 0;
        while start < frames {
            let end = (start + CHUNK).min(frames);
            let indexed: Vec<Vec<u8>> = (start..end)
                .into_par_iter()
                .map(|f| {
                    let mut rgb = vec![255u8; wu * hu * 3];
                    {
                        let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
                        draw_frame(&root, &views, runs, f as f64 * opts.speed / opts.fps)?;
                        root.present().map_err(de)?;
                    }
                    let mut idx = Vec::with_capacity(wu * hu);
                    quantize(&rgb, &mut idx);
                    Ok(idx)
                })
                .collect::<Result<_, VizError>>()?;
            let encoded: Vec<gif::Frame<'static>> = (0..indexed.len())
                .into_par_iter()
                .map(|i| {
                    let p = if i == 0 {
                        prev.as_deref()
                    } else {
                        Some(indexed[i - 1].as_slice())
                    };
                    let mut fr = delta_frame(p, &indexed[i], wu, hu, delay);
                    fr.make_lzw_pre_encoded();
                    fr
                })
                .collect();
            for fr in &encoded {
                enc.write_lzw_pre_encoded_frame(fr).map_err(gerr)?;
            }
            prev = indexed.into_iter().last();
            start = end;
        }
    }
    Ok(out)
}

/// An output file or a frame time of `cargo xtask animate` that does not apply; the message names
/// the flag.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum AnimateFlagError {
    /// The output is neither a .gif nor a .png.
    #[error("--out {}: the file must end in .gif (the animation) or .png (one frame)", .0.display())]
    Extension(std::path::PathBuf),
    /// A frame time without a .png output (a usage error).
    #[error("--at is the time of a single frame: give --out FILE.png with it")]
    AtWithoutPng,
    /// A frame time that is negative or not finite.
    #[error("--at {}: must be a time >= 0 s", rollnash_model::fmt_num(*.0))]
    AtNegative(f64),
    /// A frame time outside the first run.
    #[error(
        "--at {}: outside the run {} ({} s to {} s)",
        rollnash_model::fmt_num(*t),
        dir.display(),
        rollnash_model::fmt_num(*start),
        rollnash_model::fmt_num(*end)
    )]
    AtOutside {
        /// The time given (s).
        t: f64,
        /// The run's directory.
        dir: std::path::PathBuf,
        /// The run's first time (s).
        start: f64,
        /// The run's last time (s).
        end: f64,
    },
}

impl AnimateFlagError {
    /// Whether this is a usage error (a flag that does not apply, exit status 2).
    pub fn is_usage(&self) -> bool {
        matches!(self, Self::AtWithoutPng)
    }
}

/// Whether the output file `out` is one PNG frame (`true`) or the GIF (`false`), by its extension
/// (any case), and that a frame time `at` is given only for a PNG and is a time >= 0.
///
/// # Errors
/// [`AnimateFlagError`]: another extension, `at` with a GIF, a negative or non-finite `at`.
pub fn output_is_png(out: &Path, at: Option<f64>) -> Result<bool, AnimateFlagError> {
    let ext = out
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    let png = match ext.as_deref() {
        Some("gif") => false,
        Some("png") => true,
        _ => return Err(AnimateFlagError::Extension(out.to_path_buf())),
    };
    if at.is_some() && !png {
        return Err(AnimateFlagError::AtWithoutPng);
    }
    if let Some(t) = at
        && (!t.is_finite() || t < 0.0)
    {
        return Err(AnimateFlagError::AtNegative(t));
    }
    Ok(png)
}

/// The time of the PNG frame of `run` (read from `dir`): `at`, or the middle of the run's end
/// time (0.5 t_end), within the run's times.
///
/// # Errors
/// [`AnimateFlagError::AtOutside`] for a time outside the run.
pub fn frame_time(run: &Run, dir: &Path, at: Option<f64>) -> Result<f64, AnimateFlagError> {
    let start = run.t.first().copied().unwrap_or(0.0);
    let end = run.t.last().copied().unwrap_or(0.0);
    let t = at.unwrap_or(0.5 * end);
    if t < start || t > end {
        return Err(AnimateFlagError::AtOutside {
            t,
            dir: dir.to_path_buf(),
            start,
            end,
        });
    }
    Ok(t)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn palette_holds_the_style_colours_exactly() {
        let p = palette();
        for c in style::DRONES.iter().chain([
            &style::PAYLOAD,
            &style::REFERENCE,
            &style::ALARM,
            &style::CABLE,
            &style::GRID,
        ]) {
            let mut idx = Vec::new();
            quantize(&[c.0, c.1, c.2], &mut idx);
            let i = idx[0] as usize;
            assert_eq!([p[3 * i], p[3 * i + 1], p[3 * i + 2]], [c.0, c.1, c.2]);
        }
        assert_eq!(p.len(), 768);
    }

    #[test]
    fn delta_frame_is_the_changed_rectangle() {
        let prev = vec![0u8; 4 * 3];
        let mut cur = prev.clone();
        cur[4 + 2] = 7; // row 1, column 2 of a 4-wide frame
        cur[2 * 4 + 1] = 9;
        let f = delta_frame(Some(&prev), &cur, 4, 3, 4);
        assert_eq!((f.left, f.top, f.width, f.height), (1, 1, 2, 2));
        assert_eq!(&*f.buffer, &[TRANSPARENT, 7, 9, TRANSPARENT]);
        let same = delta_frame(Some(&prev), &prev, 4, 3, 4);
        assert_eq!((same.width, same.height), (1, 1));
    }
}
