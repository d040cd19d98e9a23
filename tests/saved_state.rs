//! Runs saved to a file and gone on from in another process (`fipm run --save-state-at`,
//! `fipm run --from`): the run that goes on writes the rows, touchdowns and summary the
//! run from the start writes from that tick on, whatever the scenario it goes on in; a
//! state that cannot go on is refused with the reason and the fix, and nothing is written.

use std::path::{Path, PathBuf};
use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_fipm");

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("fipm-saved-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// `fipm ARGS`: exit code and stderr.
fn fipm(args: &[&str]) -> (i32, String) {
    let out = Command::new(BIN)
        .args(args)
        .env(
            "FIPM_MODELS",
            concat!(env!("CARGO_MANIFEST_DIR"), "/models"),
        )
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn ok(args: &[&str]) {
    let (code, err) = fipm(args);
    assert_eq!(code, 0, "fipm {args:?}: {err}");
}

fn lines(dir: &Path, file: &str) -> Vec<String> {
    std::fs::read_to_string(dir.join(file))
        .unwrap()
        .lines()
        .map(String::from)
        .collect()
}

fn summary(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

/// The run in `resumed`, which went on from tick `tick`, wrote what the run in `whole` wrote
/// from that tick on: every row of trace.csv and qpos.csv (the header too), every touchdown
/// after it, and the same summary but for where it went on from.
fn same_from(whole: &Path, resumed: &Path, tick: usize) {
    for file in ["trace.csv", "qpos.csv"] {
        let (a, b) = (lines(whole, file), lines(resumed, file));
        assert_eq!(a[0], b[0], "{file}: header");
        assert_eq!(
            b.len(),
            a.len() - tick,
            "{file}: the rows from tick {tick} on"
        );
        assert!(a[1 + tick..] == b[1..], "{file}: rows differ");
    }
    let (a, b) = (lines(whole, "steps.csv"), lines(resumed, "steps.csv"));
    assert!(b.len() > 1, "touchdowns after the state");
    assert!(
        a.ends_with(&b[1..]),
        "steps.csv: the touchdowns after the state"
    );
    let (mut a, mut b) = (summary(whole), summary(resumed));
    assert_eq!(b["from"]["tick"], tick as u64);
    for s in [&mut a, &mut b] {
        let o = s.as_object_mut().unwrap();
        o.remove("from");
        o.remove("states");
    }
    assert_eq!(a, b, "summary.json");
}

#[test]
fn a_run_that_goes_on_from_a_saved_state_writes_what_the_whole_run_writes() {
    let d = scratch("walk");
    let (whole, resumed) = (d.join("whole"), d.join("resumed"));
    // Sensor noise and the valves' force loop on: their generator and integrators are part
    // of the state.
    let sets = [
        "--set",
        "noise.gyro=0.01",
        "--set",
        "noise.accel=0.05",
        "--set",
        "valve.force_ki=20",
    ];
    let whole_s = whole.to_str().unwrap();
    let mut args = vec!["run", "walk", "--out", whole_s, "--duration", "6"];
    args.extend_from_slice(&["--save-state-at", "2.5,4.25"]);
    args.extend_from_slice(&sets);
    ok(&args);
    let s = summary(&whole);
    let states: Vec<_> = s["states"].as_array().unwrap().iter().collect();
    assert_eq!(states.len(), 2);
    assert_eq!(states[0]["file"], "state-2500ms.fipm");
    assert_eq!(states[1]["tick"], 4250);
    let state = whole.join("state-4250ms.fipm");
    ok(&[
        "run",
        "walk",
        "--out",
        resumed.to_str().unwrap(),
        "--duration",
        "6",
        "--from",
        state.to_str().unwrap(),
    ]);
    same_from(&whole, &resumed, 4250);
    let from = &summary(&resumed)["from"];
    assert_eq!(from["scenario"], "walk");
    assert_eq!(from["controller"], "fipm");
    assert_eq!(from["changed"], serde_json::json!([]));
    // The file's readable part says who saved what.
    let text = std::fs::read(&state).unwrap();
    let header = text.split(|&b| b == b'\n').nth(1).unwrap();
    let header: serde_json::Value = serde_json::from_slice(header).unwrap();
    assert_eq!(header["t"], 4.25);
    assert!(header["config"].as_str().unwrap().contains("force_ki = 20"));
}

#[test]
fn a_state_saved_in_another_process_is_the_same_bytes() {
    // MuJoCo fills a contact from a copy on its stack, and the padding after mjContact's
    // last field carries whatever that stack held: written as is, the same state differed
    // between processes in those bytes. Several runs, each its own process, stepping in
    // place over both feet's contacts.
    let d = scratch("same-bytes");
    let file = |i: usize| {
        let out = d.join(format!("run{i}"));
        ok(&[
            "run",
            "step",
            "--out",
            out.to_str().unwrap(),
            "--duration",
            "2",
            "--save-state-at",
            "0.6,1.5",
        ]);
        ["state-600ms.fipm", "state-1500ms.fipm"].map(|f| std::fs::read(out.join(f)).unwrap())
    };
    let first = file(0);
    for i in 1..4 {
        assert!(file(i) == first, "run {i}'s states differ from run 0's");
    }
}

#[test]
fn a_push_from_a_state_saved_while_stepping_is_the_push_from_the_start() {
    let d = scratch("push");
    let (step, whole, resumed) = (d.join("step"), d.join("whole"), d.join("resumed"));
    ok(&[
        "run",
        "step",
        "--out",
        step.to_str().unwrap(),
        "--duration",
        "5",
        "--save-state-at",
        "1.5",
    ]);
    ok(&[
        "run",
        "push",
        "--out",
        whole.to_str().unwrap(),
        "--duration",
        "5",
        "--set",
        "push.force=120",
    ]);
    let state = step.join("state-1500ms.fipm");
    ok(&[
        "run",
        "push",
        "--out",
        resumed.to_str().unwrap(),
        "--from",
        state.to_str().unwrap(),
        "--set",
        "push.force=120",
    ]);
    same_from(&whole, &resumed, 1500);
    let from = &summary(&resumed)["from"];
    assert_eq!(from["scenario"], "step");
    assert_eq!(from["changed"], serde_json::json!(["push.force"]));
    // The push acted: the robot went on from the state and was pushed.
    let r = &summary(&resumed)["disturbance"]["recovery"];
    assert!(r["excursion"].as_f64().unwrap() > 0.01, "{r}");
}

#[test]
fn the_joint_servos_save_and_go_on_too() {
    let d = scratch("stand");
    let (whole, resumed) = (d.join("whole"), d.join("resumed"));
    ok(&[
        "run",
        "stand",
        "--out",
        whole.to_str().unwrap(),
        "--duration",
        "3",
        "--save-state-at",
        "1.2",
    ]);
    let state = whole.join("state-1200ms.fipm");
    ok(&[
        "run",
        "stand",
        "--out",
        resumed.to_str().unwrap(),
        "--from",
        state.to_str().unwrap(),
    ]);
    for file in ["trace.csv", "qpos.csv"] {
        let (a, b) = (lines(&whole, file), lines(&resumed, file));
        assert!(a[1 + 1200..] == b[1..], "{file}");
    }
    let (mut a, mut b) = (summary(&whole), summary(&resumed));
    for s in [&mut a, &mut b] {
        s.as_object_mut().unwrap().remove("from");
        s.as_object_mut().unwrap().remove("states");
    }
    assert_eq!(a, b);
}

#[test]
fn a_state_that_cannot_go_on_is_refused_with_its_reason_and_nothing_is_written() {
    let d = scratch("refused");
    let saved = d.join("saved");
    ok(&[
        "run",
        "step",
        "--out",
        saved.to_str().unwrap(),
        "--duration",
        "4",
        "--save-state-at",
        "3",
    ]);
    let state = saved.join("state-3000ms.fipm");
    let state = state.to_str().unwrap();
    let cut = d.join("cut.fipm");
    let bytes = std::fs::read(state).unwrap();
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
    let trace = saved.join("trace.csv");
    let dumbbell = concat!(env!("CARGO_MANIFEST_DIR"), "/models/dumbbell.xml");
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (
            vec!["step", "--from", state, "--set", "walk.placement_kp=0.2"],
            "walk.placement_kp may have acted before",
        ),
        (
            vec!["step", "--from", state, "--mode", "ipm"],
            "--mode fipm",
        ),
        (
            vec!["stand", "--from", state],
            "where the robot walks or steps",
        ),
        (
            vec!["step", "--from", state, "--duration", "2"],
            "give a longer --duration",
        ),
        (
            vec!["push", "--from", state],
            "set push.time to 3.002 s or later",
        ),
        (
            vec!["dumbbell", "--from", state],
            "acts (or keeps state) from the start",
        ),
        (
            vec!["step", "--from", state, "--preset", "paper"],
            "--preset with --from",
        ),
        (
            vec!["step", "--from", state, "--model", dumbbell],
            "another model",
        ),
        (
            vec!["step", "--from", trace.to_str().unwrap()],
            "not a state file",
        ),
        (
            vec!["step", "--from", cut.to_str().unwrap()],
            "cut short or damaged",
        ),
        (
            vec!["push", "--save-state-at", "3"],
            "at 1.998 s at the latest",
        ),
        (
            vec!["dumbbell", "--save-state-at", "1"],
            "neither saves a state nor goes on from one",
        ),
        (
            vec!["step", "--save-state-at", "11"],
            "a time within the run",
        ),
        (
            vec!["step", "--save-state-at", "1,1.0004"],
            "asked for twice",
        ),
        (
            vec!["step", "--from", state, "--save-state-at", "2"],
            "before the saved state this run goes on from",
        ),
        (
            vec!["step", "--from", state, "--set", "model.leg_mass_scale=1.1"],
            "model.leg_mass_scale may have acted",
        ),
    ];
    for (i, (args, says)) in cases.into_iter().enumerate() {
        let out = d.join(format!("out{i}"));
        let mut all = vec!["run"];
        all.extend_from_slice(&args);
        all.extend_from_slice(&["--out", out.to_str().unwrap()]);
        let (code, err) = fipm(&all);
        assert_eq!(code, 1, "fipm {all:?}: {err}");
        assert!(
            err.contains(says),
            "fipm {all:?} said {err:?}, not {says:?}"
        );
        assert!(!out.exists(), "fipm {all:?} left {}", out.display());
    }
    // Refused over a folder holding an earlier run: that run's files are left as they were.
    for args in [
        vec!["step", "--from", state, "--set", "walk.placement_kp=0.2"],
        vec!["step", "--from", state, "--model", dumbbell],
        vec!["dumbbell", "--save-state-at", "1"],
    ] {
        let before = std::fs::read(saved.join("trace.csv")).unwrap();
        let mut all = vec!["run"];
        all.extend_from_slice(&args);
        all.extend_from_slice(&["--out", saved.to_str().unwrap()]);
        let (code, err) = fipm(&all);
        assert_eq!(code, 1, "fipm {all:?}: {err}");
        assert_eq!(
            std::fs::read(saved.join("trace.csv")).unwrap(),
            before,
            "{all:?}"
        );
        assert!(saved.join("state-3000ms.fipm").exists(), "{all:?}");
    }
}

#[test]
fn a_longer_run_from_a_state_is_the_longer_run_from_the_start_ipm_and_model_error_too() {
    // The duration decides metrics at the end (the last 2 s's speed): a run that goes on for
    // longer than the saved one must give the longer run's summary. The IPM, a perturbed
    // model (the physics apart from the believed model) and the force loop ride along.
    let d = scratch("longer");
    let (short, long, resumed) = (d.join("short"), d.join("long"), d.join("resumed"));
    let common = [
        "--mode",
        "ipm",
        "--set",
        "model.leg_mass_scale=1.1",
        "--set",
        "valve.force_ki=20",
    ];
    let run = |out: &Path, extra: &[&str]| {
        let mut a = vec!["run", "step", "--out", out.to_str().unwrap()];
        a.extend_from_slice(&common);
        a.extend_from_slice(extra);
        ok(&a);
    };
    run(&short, &["--duration", "6", "--save-state-at", "5"]);
    run(&long, &["--duration", "9"]);
    let state = short.join("state-5000ms.fipm");
    ok(&[
        "run",
        "step",
        "--out",
        resumed.to_str().unwrap(),
        "--from",
        state.to_str().unwrap(),
        "--duration",
        "9",
    ]);
    same_from(&long, &resumed, 5000);
    assert_eq!(summary(&resumed)["mode"], "ipm");
    assert_eq!(
        summary(&resumed)["from"]["changed"],
        serde_json::json!(["sim.duration"])
    );
}

/// `fipm ARGS` that must end within 30 s (a FIFO once blocked for ever, /dev/zero read until
/// memory ran out): exit code and stderr.
fn fipm_soon(args: &[&str]) -> (i32, String) {
    let mut child = Command::new(BIN)
        .args(args)
        .env(
            "FIPM_MODELS",
            concat!(env!("CARGO_MANIFEST_DIR"), "/models"),
        )
        .stdin(std::process::Stdio::null())
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let start = std::time::Instant::now();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed().as_secs() > 30 {
            child.kill().unwrap();
            panic!("fipm {args:?} did not end");
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let out = child.wait_with_output().unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// Issue 37 items 2, 4 and 5: a state's header is inside its digest, `--from` is a regular
/// file of a bounded size, and never inside the run's own `--out`.
#[test]
fn an_edited_header_a_fifo_a_device_and_a_state_inside_its_out_are_refused() {
    let d = scratch("round37");
    let saved = d.join("saved");
    ok(&[
        "run",
        "step",
        "--out",
        saved.to_str().unwrap(),
        "--duration",
        "3",
        "--save-state-at",
        "2",
    ]);
    let state = saved.join("state-2000ms.fipm");
    let bytes = std::fs::read(&state).unwrap();
    let edit = |from: &str, to: &str, name: &str| {
        let at = bytes
            .windows(from.len())
            .position(|w| w == from.as_bytes())
            .unwrap_or_else(|| panic!("{from} not in the state"));
        let mut edited = bytes[..at].to_vec();
        edited.extend_from_slice(to.as_bytes());
        edited.extend_from_slice(&bytes[at + from.len()..]);
        let path = d.join(name);
        std::fs::write(&path, edited).unwrap();
        path
    };
    let fifo = d.join("fifo");
    assert!(
        Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .unwrap()
            .success()
    );
    let cases = [
        (
            edit(
                "\"controller\":\"fipm\"",
                "\"controller\":\"ipm\"",
                "ipm.fipm",
            ),
            "cut short or damaged, or was edited",
        ),
        (
            edit("placement_kp = ", "placement_kp = 9", "kp.fipm"),
            "cut short or damaged, or was edited",
        ),
        (fifo.clone(), "not a regular file"),
        (PathBuf::from("/dev/zero"), "not a regular file"),
    ];
    for (i, (from, says)) in cases.iter().enumerate() {
        let out = d.join(format!("out{i}"));
        let (code, err) = fipm_soon(&[
            "run",
            "step",
            "--from",
            from.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        assert_eq!(code, 1, "--from {from:?}: {err}");
        assert!(
            err.contains(says) && err.contains(from.to_str().unwrap()),
            "--from {from:?}: {err}"
        );
        assert!(!out.exists(), "--from {from:?} left {out:?}");
    }
    // The state is an input of the run that would clear it as its folder's old output.
    let trace = std::fs::read(saved.join("trace.csv")).unwrap();
    let (code, err) = fipm(&[
        "run",
        "step",
        "--out",
        saved.to_str().unwrap(),
        "--from",
        state.to_str().unwrap(),
    ]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("holds the input"), "{err}");
    assert_eq!(std::fs::read(&state).unwrap(), bytes);
    assert_eq!(std::fs::read(saved.join("trace.csv")).unwrap(), trace);
    // The unedited state still goes on.
    ok(&[
        "run",
        "step",
        "--from",
        state.to_str().unwrap(),
        "--out",
        d.join("on").to_str().unwrap(),
    ]);
}
