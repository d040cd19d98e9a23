//! `fipm render`: a run replayed through MuJoCo's renderer, headless, into a video.

use std::path::Path;
use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_fipm");

fn fipm(args: &[&str], cwd: &Path) -> String {
    let out = Command::new(BIN)
        .args(args)
        .current_dir(cwd)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success(), "fipm {args:?}: {err}");
    err
}

/// ffprobe's count of decoded frames and the stream duration, s.
fn probe(file: &Path) -> (usize, f64) {
    let out = Command::new("ffprobe")
        .args(["-v", "error", "-count_frames", "-select_streams", "v:0"])
        .args([
            "-show_entries",
            "stream=nb_read_frames,duration",
            "-of",
            "csv=p=0",
        ])
        .arg(file)
        .output()
        .expect("ffprobe (Debian's ffmpeg; scripts/setup.sh installs it)");
    let text = String::from_utf8_lossy(&out.stdout);
    let fields: Vec<&str> = text.trim().split(',').collect();
    (fields[1].parse().unwrap(), fields[0].parse().unwrap())
}

#[test]
fn a_2_s_run_renders_to_a_2_s_video_frame_for_frame() {
    let cwd = std::env::temp_dir().join(format!("fipm-render-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&cwd);
    std::fs::create_dir_all(&cwd).unwrap();
    fipm(
        &["run", "dumbbell", "--out", "run", "--duration", "2"],
        &cwd,
    );
    let err = fipm(&["render", "run", "--out", "run.mp4", "--fps", "25"], &cwd);
    // 2 s of 1 ms ticks end at t = 1.999 s: frames at 0, 0.04, ... 1.96 s.
    assert!(err.contains("50 frames"), "{err}");
    let (frames, duration) = probe(&cwd.join("run.mp4"));
    assert_eq!(frames, 50);
    assert!((duration - 2.0).abs() < 1e-6, "{duration}");
    // The same run renders to the same bytes.
    fipm(
        &["render", "run", "--out", "again.mp4", "--fps", "25"],
        &cwd,
    );
    assert!(
        std::fs::read(cwd.join("run.mp4")).unwrap()
            == std::fs::read(cwd.join("again.mp4")).unwrap()
    );
    // Stills: PNG files at the times asked for, nothing half-written.
    fipm(
        &["render", "run", "--out", "stills", "--stills", "0.5:1.5:3"],
        &cwd,
    );
    let mut names: Vec<_> = std::fs::read_dir(cwd.join("stills"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(
        names,
        vec![
            ".fipm-lock",
            ".fipm-outputs",
            "still-000500.png",
            "still-001000.png",
            "still-001500.png"
        ]
    );
    let png = std::fs::read(cwd.join("stills/still-001000.png")).unwrap();
    assert_eq!(&png[1..4], b"PNG");
    // The legs are drawn in the stance and swing colours (orange, blue; the model's own are
    // grey): both hues cover a leg's worth of pixels in the decoded frame.
    let raw = Command::new("ffmpeg")
        .args(["-loglevel", "error", "-i"])
        .arg(cwd.join("stills/still-001000.png"))
        .args(["-f", "rawvideo", "-pix_fmt", "rgb24", "-"])
        .output()
        .unwrap();
    assert!(raw.status.success());
    let (mut orange, mut blue) = (0, 0);
    for p in raw.stdout.chunks(3) {
        let (r, g, b) = (p[0] as i32, p[1] as i32, p[2] as i32);
        orange += (r > g + 30 && g > b + 30) as usize;
        // Bluer and greener than the light-blue trunk (whose green is within 50 of its red).
        blue += (b > r + 60 && g > r + 50) as usize;
    }
    assert!(
        orange > 400 && blue > 400,
        "orange {orange} px, blue {blue} px"
    );
    assert!(!cwd.join("MUJOCO_LOG.TXT").exists());
    std::fs::remove_dir_all(cwd).unwrap();
}

#[test]
fn rendering_a_folder_that_is_not_a_run_says_so_and_writes_nothing() {
    let cwd = std::env::temp_dir().join(format!("fipm-render-bad-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&cwd);
    std::fs::create_dir_all(cwd.join("empty")).unwrap();
    let out = Command::new(BIN)
        .args(["render", "empty", "--out", "x.mp4"])
        .current_dir(&cwd)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1));
    assert!(err.contains("not a finished run folder"), "{err}");
    assert!(!cwd.join("x.mp4").exists());
    std::fs::remove_dir_all(cwd).unwrap();
}

#[test]
fn a_run_names_its_model_and_code_and_render_warns_of_another_model() {
    // summary.json's provenance: the model file, its content hash as the library computes it
    // from the file, the version and (in this checkout) the git revision.
    let cwd = std::env::temp_dir().join(format!("fipm-render-model-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&cwd);
    std::fs::create_dir_all(&cwd).unwrap();
    let models = Path::new(env!("CARGO_MANIFEST_DIR")).join("models");
    let biped = models.join("biped.xml");
    let given = biped.to_str().unwrap();
    fipm(
        &[
            "run",
            "stand",
            "--duration",
            "0.2",
            "--model",
            given,
            "--out",
            "run",
        ],
        &cwd,
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(cwd.join("run/summary.json")).unwrap())
            .unwrap();
    let p = &summary["provenance"];
    assert_eq!(p["model"], given);
    assert_eq!(
        p["model_hash"].as_str().unwrap(),
        fipm::experiment::models::content_hash(&biped).unwrap()
    );
    assert_eq!(p["fipm_version"], env!("CARGO_PKG_VERSION"));
    assert!(
        p["git_revision"].as_str().is_some_and(|r| r.len() >= 12),
        "{p}"
    );
    // The same model replays silently; an edited copy (its include edited) is named.
    let err = fipm(&["render", "run", "--out", "a.mp4", "--fps", "5"], &cwd);
    assert!(!err.contains("warning"), "{err}");
    let copy = cwd.join("models");
    std::fs::create_dir_all(&copy).unwrap();
    for f in ["biped.xml", "robot.xml"] {
        std::fs::copy(models.join(f), copy.join(f)).unwrap();
    }
    let robot = std::fs::read_to_string(copy.join("robot.xml")).unwrap();
    std::fs::write(copy.join("robot.xml"), format!("<!-- edited -->\n{robot}")).unwrap();
    let err = fipm(
        &[
            "render",
            "run",
            "--out",
            "b.mp4",
            "--fps",
            "5",
            "--model",
            "models/biped.xml",
        ],
        &cwd,
    );
    assert!(err.contains("warning") && err.contains("differs"), "{err}");
    std::fs::remove_dir_all(cwd).unwrap();
}
