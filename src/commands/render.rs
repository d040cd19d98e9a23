//! `fipm render`: replays a run folder's `qpos.csv` through MuJoCo's renderer into a video.
//!
//! The replay does not simulate: it rebuilds the run's scene (scenario and `config.toml`
//! beside the outputs: the dumbbell, the stones, the snow), sets `qpos` row by row, runs
//! `mj_forward` for the positions, renders offscreen ([`crate::mujoco::render`]) and pipes raw
//! frames into ffmpeg (H.264, bit-exact flags, so the same run gives the same file).

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use anyhow::{Context, Result, bail};
use serde::Serialize;

use crate::config::Config;
use crate::mujoco::render::{Renderer, View};
use crate::mujoco::{Data, Model};

use crate::trace::AtomicFile;

use crate::experiment::folder::RunFolder;
use crate::experiment::models;
use crate::experiment::runner::qpos_columns;
use crate::experiment::scenario::Scenario;

/// How to film a run.
#[derive(Debug, Clone, Copy)]
pub struct RenderSpec {
    /// Frames per second of video (and of simulated time: the video plays in real time).
    pub fps: u32,
    /// Frame size, pixels.
    pub width: i32,
    /// Frame size, pixels.
    pub height: i32,
}

/// What was rendered.
#[derive(Debug, Clone, Serialize)]
pub struct RenderReport {
    /// The video.
    pub file: PathBuf,
    /// Frames written.
    pub frames: usize,
    /// Simulated time covered, s.
    pub duration: f64,
}

/// The run folder's scene, and its coordinates over time.
pub struct Replay {
    /// The run's scenario.
    pub scenario: &'static Scenario,
    /// The scene, built as the run built it.
    pub model: Model,
    /// Sample times, s.
    pub t: Vec<f64>,
    /// qpos at each sample.
    pub qpos: Vec<Vec<f64>>,
    /// The desired velocity at each sample (from `trace.csv`), m/s; NaN for a controller
    /// without that channel.
    pub vx_des: Vec<f64>,
    /// The controller mode the run used (`summary.json`), upper case; empty for stand.
    pub mode: String,
    /// The stance leg at each sample (`trace.csv`'s `stance`: `L`, `R`, or another mark
    /// when neither is, or none for a controller without that channel).
    pub stance: Vec<String>,
}

impl Replay {
    /// Reads `dir` (a folder `fipm run` wrote); `model` overrides the scenario's model file.
    pub fn load(dir: &Path, model: Option<&Path>) -> Result<Self> {
        let folder = RunFolder::new(dir);
        let summary = folder.summary()?;
        let summary_path = folder.file(RunFolder::SUMMARY);
        let scenario: &'static Scenario = summary["scenario"]
            .as_str()
            .unwrap_or("")
            .parse()
            .map_err(|e: String| anyhow::anyhow!("{}: {e}", summary_path.display()))?;
        if !scenario.task.moves_bodies() {
            bail!(
                "{} is a run of the reduced model, which moves no MuJoCo body to render (it writes phase.csv); render a run of the robot",
                dir.display()
            );
        }
        let cfg_path = folder.file(RunFolder::CONFIG);
        if !cfg_path.exists() {
            bail!(
                "{} has no {} (written by fipm since qpos.csv was added); re-run the scenario",
                dir.display(),
                RunFolder::CONFIG
            );
        }
        let cfg = Config::load(Some(&cfg_path), &[])?;
        let path = models::resolve(model, scenario.model_file)?;
        // A folder made with another model replays wrongly, or not at all: say so.
        if let Some(ran) = summary["provenance"]["model_hash"].as_str() {
            let here = models::content_hash(&path)?;
            if here != ran {
                eprintln!(
                    "fipm: warning: {} ran model {} (hash {ran}); replaying it with {} (hash {here}), which differs",
                    dir.display(),
                    summary["provenance"]["model"].as_str().unwrap_or("?"),
                    path.display()
                );
            }
        }
        let model = scenario.prepare_model(&path, &cfg)?;
        let (t, qpos) = read_qpos(&folder.file(RunFolder::QPOS), &model)?;
        // The FIPM's channels; a controller of one's own may have neither (then no v_d and
        // no stance leg in the picture).
        let [t_trace, vx_des, stance] =
            read_columns(&folder.file(RunFolder::TRACE), ["t", "vx_des", "stance"])?;
        let rows = t_trace.map_or(0, |t| t.len());
        let vx_des = vx_des.unwrap_or_else(|| vec!["NaN".into(); rows]);
        let stance = stance.unwrap_or_else(|| vec![String::new(); rows]);
        let vx_des = vx_des
            .iter()
            .map(|v| {
                v.parse::<f64>().with_context(|| {
                    format!(
                        "{}/trace.csv: vx_des = {v:?} is not a number",
                        dir.display()
                    )
                })
            })
            .collect::<Result<Vec<f64>>>()?;
        let mode = summary["mode"].as_str().unwrap_or_default().to_uppercase();
        if vx_des.len() != t.len() {
            bail!(
                "{}: {} has {} rows but {} {}; the folder mixes two runs, re-run it",
                dir.display(),
                RunFolder::TRACE,
                vx_des.len(),
                RunFolder::QPOS,
                t.len()
            );
        }
        Ok(Replay {
            scenario,
            model,
            t,
            qpos,
            vx_des,
            mode,
            stance,
        })
    }

    /// Index of the last sample at or before `t`.
    fn sample_at(&self, t: f64) -> usize {
        self.t.partition_point(|&s| s <= t + 1e-9).saturating_sub(1)
    }
}

/// Longest run a video is made of, s: the frames are drawn one by one.
const MAX_RENDER_SECONDS: f64 = 3600.0;

fn read_qpos(path: &Path, model: &Model) -> Result<(Vec<f64>, Vec<Vec<f64>>)> {
    let mut r = csv::Reader::from_path(path)
        .with_context(|| format!("cannot read {}; re-run the scenario", path.display()))?;
    let header: Vec<String> = r
        .headers()
        .with_context(|| format!("{}: no header row; re-run the scenario", path.display()))?
        .iter()
        .map(str::to_string)
        .collect();
    let mut want = vec!["t".to_string()];
    want.extend(qpos_columns(model));
    if header != want {
        bail!(
            "{}: columns {} do not match the model's coordinates {} (was the run made with another --model?)",
            path.display(),
            header.join(","),
            want.join(",")
        );
    }
    let (mut t, mut q) = (Vec::new(), Vec::new());
    for (i, rec) in r.records().enumerate() {
        // A truncated file (a run cut short by a full disk, a copy stopped half-way).
        let rec = rec.with_context(|| {
            format!(
                "{}: row {} is cut short or malformed; re-run the scenario",
                path.display(),
                i + 2
            )
        })?;
        let row: Vec<f64> = rec
            .iter()
            .map(|s| s.parse::<f64>())
            .collect::<Result<_, _>>()
            .with_context(|| format!("{}: row {} is not numbers", path.display(), i + 2))?;
        // The frames follow these times: they must be finite, start at 0 and increase, or a
        // corrupt file renders forever (t = 1e7) or into an empty video (inf, NaN, -5).
        let now = row[0];
        let ok = match t.last() {
            None => now == 0.0,
            Some(&prev) => now.is_finite() && now > prev,
        };
        if !ok {
            bail!(
                "{}: row {}: t = {now} s {}; re-run the scenario",
                path.display(),
                i + 2,
                if t.is_empty() {
                    "(the first row must be at t = 0)"
                } else {
                    "does not follow the previous time"
                }
            );
        }
        if now > MAX_RENDER_SECONDS {
            bail!(
                "{}: row {}: t = {now} s is beyond the {MAX_RENDER_SECONDS} s a video is made of; re-run the scenario",
                path.display(),
                i + 2
            );
        }
        t.push(now);
        q.push(row[1..].to_vec());
    }
    if t.is_empty() {
        bail!("{} has no rows", path.display());
    }
    Ok((t, q))
}

/// The columns `names` of the CSV file at `path`, as text, in one pass.
fn read_columns<const N: usize>(path: &Path, names: [&str; N]) -> Result<[Option<Vec<String>>; N]> {
    let mut r =
        csv::Reader::from_path(path).with_context(|| format!("cannot read {}", path.display()))?;
    let header = r.headers()?.clone();
    let cols: [Option<usize>; N] = names.map(|name| header.iter().position(|h| h == name));
    let mut out: [Option<Vec<String>>; N] = cols.map(|c| c.map(|_| Vec::new()));
    for rec in r.records() {
        let rec = rec?;
        for (o, c) in out.iter_mut().zip(&cols) {
            if let (Some(o), Some(c)) = (o, c) {
                o.push(rec[*c].to_string());
            }
        }
    }
    Ok(out)
}

/// Draws one frame of `replay` at simulated time `t`.
struct Camera<'r> {
    replay: &'r Replay,
    renderer: Renderer<'r>,
    data: Data<'r>,
    trunk: usize,
    /// Per model geom: the leg it belongs to (`L`, `R`), from its body's name suffix.
    leg: Vec<Option<&'static str>>,
    rgb: Vec<u8>,
}

/// The stance leg's colour (warm) and the swing leg's (cool), RGBA.
const STANCE_RGBA: [f32; 4] = [0.95, 0.55, 0.15, 1.0];
const SWING_RGBA: [f32; 4] = [0.35, 0.65, 1.0, 1.0];

impl<'r> Camera<'r> {
    fn new(replay: &'r Replay, spec: &RenderSpec) -> Result<Self> {
        let renderer = Renderer::new(&replay.model, spec.width, spec.height)?;
        let trunk = replay.model.id::<crate::mujoco::kind::Body>("body")?;
        let m = &replay.model;
        let leg = (0..m.ngeom())
            .map(|g| {
                let body = m.geom_bodyid()[g] as usize;
                let name = m.name_of(crate::mujoco::ObjKind::Body, body)?;
                ["L", "R"]
                    .into_iter()
                    .find(|side| name.ends_with(&format!("_{side}")))
            })
            .collect();
        Ok(Camera {
            replay,
            renderer,
            data: Data::new(&replay.model),
            trunk: replay.model.index_of(trunk)?,
            leg,
            rgb: Vec::new(),
        })
    }

    /// The frame at `t` (rows bottom-up, RGB).
    fn shoot(&mut self, t: f64) -> &[u8] {
        let r = self.replay;
        let i = r.sample_at(t);
        self.data.qpos_mut().copy_from_slice(&r.qpos[i]);
        self.data.forward();
        // Follow the trunk along the walk; height and angle stay put so the floor stays still.
        let x = self.data.xpos_of(self.trunk)[0];
        let view = View {
            lookat: [x, 0.0, 0.55],
            distance: 2.6,
            azimuth: 90.0,
            elevation: -8.0,
        };
        let stance = r.stance[i].as_str();
        let mode = if r.mode.is_empty() {
            String::new()
        } else {
            format!(", {}", r.mode)
        };
        let v_d = if r.vx_des[i].is_nan() {
            String::new()
        } else {
            format!("  v_d = {:+.2} m/s", r.vx_des[i])
        };
        let text = format!(
            "{}{mode}\nt = {:.2} s{v_d}\nstance leg orange, swing blue",
            r.scenario, r.t[i]
        );
        let leg = &self.leg;
        let tint = |g: usize| {
            leg[g].map(|side| {
                // Neither foot the stance one (standing, double support): both carry.
                if side == stance || !matches!(stance, "L" | "R") {
                    STANCE_RGBA
                } else {
                    SWING_RGBA
                }
            })
        };
        self.renderer
            .frame(&mut self.data, &view, &text, &tint, &mut self.rgb);
        &self.rgb
    }
}

/// ffmpeg reading raw RGB frames of `spec`'s size from its stdin, then `args`.
fn ffmpeg(spec: &RenderSpec, fps: u32, args: &[&str], out: &Path) -> Result<std::process::Child> {
    Command::new("ffmpeg")
        .args([
            "-loglevel",
            "error",
            "-y",
            "-f",
            "rawvideo",
            "-pix_fmt",
            "rgb24",
        ])
        .args(["-s", &format!("{}x{}", spec.width, spec.height)])
        .args(["-r", &fps.to_string(), "-i", "-"])
        // OpenGL reads rows bottom-up.
        .args(["-vf", "vflip", "-threads", "1", "-fflags", "+bitexact"])
        .args(["-flags", "+bitexact", "-map_metadata", "-1"])
        .args(args)
        .arg(out)
        .stdin(Stdio::piped())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .context("cannot start ffmpeg; install Debian's ffmpeg (scripts/setup.sh does)")
        .inspect(|c| crate::outdir::partials::register_child(c.id()))
}

/// Feeds `frames` to a started ffmpeg and waits for it.
fn feed(
    mut child: std::process::Child,
    frames: impl IntoIterator<Item = f64>,
    camera: &mut Camera,
    out: &Path,
) -> Result<()> {
    let mut stdin = child.stdin.take().expect("piped");
    // ffmpeg's own words (a full disk, say), read beside the frames so it never blocks.
    let mut err = child.stderr.take().expect("piped");
    let said = std::thread::spawn(move || {
        let mut text = String::new();
        let _ = std::io::Read::read_to_string(&mut err, &mut text);
        text
    });
    let mut fed = Ok(());
    let frames: Vec<f64> = frames.into_iter().collect();
    // A long run films for a while: a line every few seconds says how far, and how long.
    let start = std::time::Instant::now();
    let mut told = start;
    for (k, &t) in frames.iter().enumerate() {
        if told.elapsed().as_secs_f64() >= 3.0 {
            told = std::time::Instant::now();
            let left = start.elapsed().as_secs_f64() / k as f64 * (frames.len() - k) as f64;
            eprintln!(
                "render: frame {k}/{} of {}, about {left:.0} s left",
                frames.len(),
                out.display()
            );
        }
        if let Err(e) = stdin.write_all(camera.shoot(t)) {
            fed = Err(e);
            break;
        }
    }
    drop(stdin);
    let status = child.wait().context("ffmpeg did not finish");
    crate::outdir::partials::forget_child(child.id());
    let status = status?;
    let said = said.join().unwrap_or_default();
    if !status.success() {
        let last = said.lines().last().unwrap_or("no message").trim();
        bail!("ffmpeg failed ({status}) writing {}: {last}", out.display());
    }
    fed.context("cannot feed frames to ffmpeg")
}

fn split_out(file: &Path) -> Result<(&Path, &str)> {
    let dir = match file.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    let name = file
        .file_name()
        .and_then(|n| n.to_str())
        .with_context(|| format!("--out {}: give a file name", file.display()))?;
    Ok((dir, name))
}

/// Checks the finished video holds its `frames`: ffmpeg's MP4 muxer can exit 0 on a full
/// disk and leave a file without its index (seen on a full 8 kB tmpfs), so its exit status
/// alone is not trusted. `ffprobe` comes with Debian's ffmpeg.
fn check_video(path: &Path, frames: usize, file: &Path) -> Result<()> {
    let out = Command::new("ffprobe")
        .args(["-v", "error", "-select_streams", "v:0", "-count_packets"])
        .args(["-show_entries", "stream=nb_read_packets", "-of", "csv=p=0"])
        .arg(path)
        .output()
        .context("cannot start ffprobe; install Debian's ffmpeg (scripts/setup.sh does)")?;
    let text = String::from_utf8_lossy(&out.stdout);
    let found: Option<usize> = text.trim().parse().ok();
    if found != Some(frames) {
        let why = String::from_utf8_lossy(&out.stderr);
        bail!(
            "ffmpeg wrote {} with {} of its {frames} frames ({}); is the disk full? Nothing was kept",
            file.display(),
            found.map_or("none".into(), |n| n.to_string()),
            why.lines().last().unwrap_or("no message").trim()
        );
    }
    Ok(())
}

/// Most frames a video is made of (11 min at the default 30 fps): each is drawn and encoded
/// one by one, so a longer plan would run for hours.
pub const MAX_FRAMES: usize = 20_000;

/// The frames a video of `replay` at `fps` has, checked against [`MAX_FRAMES`] before anything
/// is drawn or written.
pub fn frames(replay: &Replay, fps: u32) -> Result<usize> {
    let end = *replay.t.last().expect("non-empty");
    let frames = (end * fps as f64).floor() as usize + 1;
    if frames > MAX_FRAMES {
        bail!(
            "--fps {fps}: a video of this run ({end} s) would have {frames} frames, more than the {MAX_FRAMES} fipm makes one of; give --fps {} or less, or film part of it with --stills",
            ((MAX_FRAMES - 1) as f64 / end).floor().max(1.0)
        );
    }
    Ok(frames)
}

/// The path another process opens to write `file`, an open file of this one: through this
/// process's descriptor (/proc/PID/fd/N), so ffmpeg writes the very file fipm created, even
/// if its name were replaced by a link meanwhile.
fn through_fd(file: &std::fs::File) -> PathBuf {
    use std::os::fd::AsRawFd;
    PathBuf::from(format!(
        "/proc/{}/fd/{}",
        std::process::id(),
        file.as_raw_fd()
    ))
}

/// Films the whole of `replay` into `file` (MP4, H.264), in real time at `spec.fps`; a file
/// there already is replaced only if `replace` (`--force`), else refused.
pub fn video(
    replay: &Replay,
    file: &Path,
    spec: &RenderSpec,
    replace: bool,
) -> Result<RenderReport> {
    let (dir, name) = split_out(file)?;
    crate::outdir::refuse_existing_file(file, replace)?;
    let frames = frames(replay, spec.fps)?;
    let mut camera = Camera::new(replay, spec)?;
    let end = *replay.t.last().expect("non-empty");
    let (guard, partial) = AtomicFile::create(dir, name)?;
    let target = through_fd(&partial);
    let args = ["-c:v", "libx264", "-pix_fmt", "yuv420p", "-f", "mp4"];
    let child = ffmpeg(spec, spec.fps, &args, &target)?;
    let times = (0..frames).map(|f| f as f64 / spec.fps as f64);
    feed(child, times, &mut camera, file)?;
    check_video(&target, frames, file)?;
    let file = match replace {
        true => guard.commit(partial)?,
        false => guard.commit_new(partial)?,
    };
    Ok(RenderReport {
        file,
        frames,
        duration: end,
    })
}

impl RenderReport {
    /// `fipm render`'s line for a video of the run folder `run` at `fps`.
    pub fn line(&self, run: &Path, fps: u32) -> String {
        format!(
            "fipm: wrote {}: {} frames, {:.3} s of {} at {fps} fps",
            self.file.display(),
            self.frames,
            self.duration,
            run.display(),
        )
    }
}

/// `fipm render --stills`'s line: the `files` of the run folder `run`, in `dir`.
pub fn stills_line(files: &[PathBuf], run: &Path, dir: &Path) -> String {
    format!(
        "fipm: wrote {} stills of {} into {}",
        files.len(),
        run.display(),
        dir.display()
    )
}

/// Still frames of `replay` at `times` into `dir/still-T.png` (T in ms, zero-padded).
pub fn stills(
    replay: &Replay,
    dir: &Path,
    times: &[f64],
    spec: &RenderSpec,
) -> Result<Vec<PathBuf>> {
    let mut camera = Camera::new(replay, spec)?;
    let end = *replay.t.last().expect("non-empty");
    let mut files = Vec::new();
    for &t in times {
        if !(0.0..=end).contains(&t) {
            bail!("--stills: t = {t} s is outside the run (0 to {end} s)");
        }
        let name = format!("still-{:06}.png", (t * 1000.0).round() as u64);
        let (guard, partial) = AtomicFile::create(dir, &name)?;
        let args = ["-frames:v", "1", "-c:v", "png", "-f", "image2"];
        let child = ffmpeg(spec, 1, &args, &through_fd(&partial))?;
        feed(child, [t], &mut camera, &dir.join(&name))?;
        files.push(guard.commit(partial)?);
    }
    Ok(files)
}
