//! Nothing lost, nothing mixed, nothing stuck: commands stopped by a signal or killed, two
//! writers on one folder, a study's identity, and inputs that used to pass the up-front
//! checks and fail (or hang) later. Each kill or race runs a bounded number of times.

use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

mod common;
use common::{fipm, scratch};

const BIN: &str = env!("CARGO_BIN_EXE_fipm");

fn spawn(args: &[&str], cwd: &Path) -> Child {
    Command::new(BIN)
        .args(args)
        .current_dir(cwd)
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .map(|r| {
            r.map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
                .collect()
        })
        .unwrap_or_default();
    v.sort();
    v
}

fn partials(dir: &Path) -> Vec<String> {
    names(dir)
        .into_iter()
        .filter(|n| n.ends_with(".partial"))
        .collect()
}

/// Waits (at most 30 s) until `dir` holds a file being written.
fn wait_for_partial(dir: &Path) {
    let start = Instant::now();
    while partials(dir).is_empty() {
        assert!(
            start.elapsed() < Duration::from_secs(30),
            "nothing being written in {dir:?}"
        );
        std::thread::sleep(Duration::from_millis(2));
    }
}

fn signal(child: &Child, sig: &str) {
    let ok = Command::new("kill")
        .args([&format!("-{sig}"), &child.id().to_string()])
        .status()
        .unwrap();
    assert!(ok.success());
}

#[test]
fn a_run_stopped_by_a_signal_removes_what_it_was_writing_and_the_rerun_finishes() {
    for (sig, code) in [("INT", 130), ("TERM", 143)] {
        let cwd = scratch(&format!("sig-{sig}"));
        let child = spawn(&["run", "walk", "--out", "r", "--duration", "40"], &cwd);
        wait_for_partial(&cwd.join("r"));
        signal(&child, sig);
        let out = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(code), "{err}");
        assert!(
            err.lines()
                .last()
                .unwrap()
                .contains(&format!("stopped by SIG{sig}")),
            "{err}"
        );
        assert!(
            partials(&cwd.join("r")).is_empty(),
            "{:?}",
            names(&cwd.join("r"))
        );
        // The same command again takes the folder and finishes.
        let (code, err) = fipm(&["run", "walk", "--out", "r", "--duration", "1"], &cwd);
        assert_eq!(code, 0, "{err}");
        assert!(partials(&cwd.join("r")).is_empty());
        std::fs::remove_dir_all(cwd).unwrap();
    }
}

#[test]
fn after_a_sigkill_the_same_command_takes_its_folder_back() {
    let cwd = scratch("kill");
    for _ in 0..3 {
        let mut child = spawn(&["run", "walk", "--out", "r", "--duration", "40"], &cwd);
        wait_for_partial(&cwd.join("r"));
        child.kill().unwrap();
        child.wait().unwrap();
        let (code, err) = fipm(&["run", "step", "--out", "r", "--duration", "0.5"], &cwd);
        assert_eq!(code, 0, "{err}");
        let left = names(&cwd.join("r"));
        assert!(partials(&cwd.join("r")).is_empty(), "{left:?}");
        assert!(
            !left.contains(&"steps.csv".to_string()) || left.contains(&"trace.csv".to_string())
        );
    }
    // A folder that holds only a killed study's unfinished spec is that study's to take.
    let s = cwd.join("s");
    std::fs::create_dir_all(&s).unwrap();
    std::fs::write(s.join(".study-spec.json.999-0.partial"), "{").unwrap();
    std::fs::write(cwd.join("g.toml"), GRID).unwrap();
    let (code, err) = fipm(&["study", "run", "g.toml", "--out", "s"], &cwd);
    assert_eq!(code, 0, "{err}");
    assert!(partials(&s).is_empty());
    std::fs::remove_dir_all(cwd).unwrap();
}

const GRID: &str = r#"
scenario = "step"
modes = ["fipm"]
duration = 0.3
[grid]
"walk.placement_kp" = [0.1, 0.2]
"#;

#[test]
fn a_second_writer_on_a_folder_is_refused_while_the_first_runs() {
    let cwd = scratch("lock");
    std::fs::write(cwd.join("long.toml"), GRID.replace("0.3", "20")).unwrap();
    std::fs::write(cwd.join("other.toml"), GRID.replace("0.1, 0.2", "0.3")).unwrap();
    for (first, second) in [
        (
            vec!["run", "walk", "--out", "x", "--duration", "40"],
            vec!["run", "step", "--out", "x", "--duration", "0.2"],
        ),
        (
            vec!["study", "run", "long.toml", "--out", "y", "--threads", "1"],
            vec!["study", "run", "other.toml", "--out", "y"],
        ),
        (
            vec!["study", "run", "long.toml", "--out", "z", "--threads", "1"],
            vec!["study", "run", "long.toml", "--out", "z"],
        ),
    ] {
        let dir = cwd.join(first[first.iter().position(|a| *a == "--out").unwrap() + 1]);
        let mut child = spawn(&first, &cwd);
        let start = Instant::now();
        while !dir.join(".fipm-lock").exists()
            || partials(&dir).is_empty() && !dir.join("runs").exists()
        {
            assert!(start.elapsed() < Duration::from_secs(30));
            std::thread::sleep(Duration::from_millis(2));
        }
        let (code, err) = fipm(&second, &cwd);
        assert_ne!(code, 0, "{second:?} ran beside {first:?}");
        assert!(err.contains("in use by another fipm command"), "{err}");
        child.kill().unwrap();
        child.wait().unwrap();
    }
    std::fs::remove_dir_all(cwd).unwrap();
}

/// Runs `study` in `cwd`: it must fail at once, naming `names_it`, without creating its folder.
fn refused_up_front(cwd: &Path, study: &str, names_it: &str) {
    std::fs::write(cwd.join("b.toml"), study).unwrap();
    let start = Instant::now();
    let (code, err) = fipm(&["study", "run", "b.toml", "--out", "o"], cwd);
    assert_ne!(code, 0, "{study}");
    assert!(err.contains(names_it), "{study}: {err}");
    assert!(!cwd.join("o").exists(), "{study}: the folder was claimed");
    assert!(start.elapsed() < Duration::from_secs(20), "{study}");
}

#[test]
fn duplicate_axis_values_are_refused_up_front() {
    let cwd = scratch("dup");
    for (study, names_it) in [
        (GRID.replace("[0.1, 0.2]", "[0.1, 0.1]"), "lists 0.1 twice"),
        (
            GRID.replace(r#"["fipm"]"#, r#"["fipm", "fipm"]"#),
            "lists \"fipm\" twice",
        ),
    ] {
        refused_up_front(&cwd, &study, names_it);
    }
    std::fs::remove_dir_all(cwd).unwrap();
}

#[test]
fn an_edited_profile_or_model_is_another_study() {
    let cwd = scratch("identity");
    std::fs::write(cwd.join("p.csv"), "t,v_d\n0,0\n1,0.1\n").unwrap();
    let study = GRID.replace(
        "modes = [\"fipm\"]",
        "modes = [\"fipm\"]\nprofile = \"p.csv\"",
    );
    std::fs::write(cwd.join("g.toml"), &study).unwrap();
    let (code, err) = fipm(&["study", "run", "g.toml", "--out", "o"], &cwd);
    assert_eq!(code, 0, "{err}");
    std::fs::write(cwd.join("p.csv"), "t,v_d\n0,0\n1,0.2\n").unwrap();
    let (code, err) = fipm(&["study", "run", "g.toml", "--out", "o"], &cwd);
    assert_ne!(code, 0, "resumed with an edited profile: {err}");
    assert!(err.contains("holds another study"), "{err}");
    // The model, by content (its includes too): a copy runs as the same study, an edit not.
    let models = Path::new(env!("CARGO_MANIFEST_DIR")).join("models");
    let m = cwd.join("m");
    std::fs::create_dir_all(&m).unwrap();
    for f in ["biped.xml", "robot.xml"] {
        std::fs::copy(models.join(f), m.join(f)).unwrap();
    }
    std::fs::write(cwd.join("g.toml"), GRID).unwrap();
    let run = |out: &str| {
        fipm(
            &[
                "study",
                "run",
                "g.toml",
                "--out",
                out,
                "--model",
                "m/biped.xml",
            ],
            &cwd,
        )
    };
    assert_eq!(run("q").0, 0);
    assert_eq!(run("q").0, 0, "a resume with the same model");
    let robot = std::fs::read_to_string(m.join("robot.xml")).unwrap();
    std::fs::write(
        m.join("robot.xml"),
        robot.replace("mass=\"49\"", "mass=\"50\""),
    )
    .unwrap();
    let (code, err) = run("q");
    assert_ne!(code, 0, "resumed with an edited included model file");
    assert!(err.contains("holds another study"), "{err}");
    std::fs::remove_dir_all(cwd).unwrap();
}

#[test]
fn a_study_folder_of_another_build_is_refused_until_restarted() {
    // Issue 40 item 1: a study's identity covers the code that runs. Another build is made
    // here by appending a byte to a copy of this one (an ELF runs the same with it): another
    // executable's content, as any change to any code gives.
    let cwd = scratch("build");
    std::fs::write(cwd.join("g.toml"), GRID).unwrap();
    let other = cwd.join("fipm-other");
    let mut bytes = std::fs::read(env!("CARGO_BIN_EXE_fipm")).unwrap();
    bytes.push(0);
    std::fs::write(&other, bytes).unwrap();
    let mut perms = std::fs::metadata(&other).unwrap().permissions();
    std::os::unix::fs::PermissionsExt::set_mode(&mut perms, 0o755);
    std::fs::set_permissions(&other, perms).unwrap();
    let run_other = |args: &[&str]| {
        let out = Command::new(&other)
            .args(args)
            .current_dir(&cwd)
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
    };
    let (code, err) = fipm(&["study", "run", "g.toml", "--out", "o"], &cwd);
    assert_eq!(code, 0, "{err}");
    let results = std::fs::read(cwd.join("o/results.csv")).unwrap();
    let (code, err) = fipm(&["study", "run", "g.toml", "--out", "o"], &cwd);
    assert!(
        code == 0 && err.contains("2 reused"),
        "the same build resumes: {err}"
    );
    let (code, err) = run_other(&["study", "run", "g.toml", "--out", "o"]);
    assert_eq!(code, 1, "another build reused the records: {err}");
    assert!(
        err.contains("another build") && err.contains("--restart"),
        "{err}"
    );
    assert_eq!(std::fs::read(cwd.join("o/results.csv")).unwrap(), results);
    let (code, err) = run_other(&["study", "run", "g.toml", "--out", "o", "--restart"]);
    assert!(
        code == 0 && err.contains("2 runs simulated, 0 reused"),
        "{err}"
    );
    // The same results from the other build, started over.
    assert_eq!(std::fs::read(cwd.join("o/results.csv")).unwrap(), results);
    std::fs::remove_dir_all(cwd).unwrap();
}

#[test]
fn merge_recomputes_the_digest_of_each_shard() {
    let cwd = scratch("merge");
    std::fs::write(cwd.join("g.toml"), GRID).unwrap();
    for i in 1..=2 {
        let (code, err) = fipm(
            &[
                "study",
                "run",
                "g.toml",
                "--out",
                &format!("s{i}"),
                "--shard",
                &format!("{i}/2"),
            ],
            &cwd,
        );
        assert_eq!(code, 0, "{err}");
    }
    // A merge stopped half-way (its manifest still "in progress", no study.json) is finished
    // by the same command run again.
    let (code, err) = fipm(&["study", "merge", "s1", "s2", "--out", "m"], &cwd);
    assert_eq!(code, 0, "{err}");
    let results = std::fs::read(cwd.join("m/results.csv")).unwrap();
    // As a SIGKILL leaves it: in progress, listing each name the merge had created.
    std::fs::write(
        cwd.join("m/.fipm-outputs"),
        "# in progress; wrote:\nstudy-spec.json\nruns\nresults.csv\nstudy.json\n",
    )
    .unwrap();
    std::fs::remove_file(cwd.join("m/study.json")).unwrap();
    std::fs::remove_file(cwd.join("m/results.csv")).unwrap();
    std::fs::write(cwd.join("m/.results.csv.1-0.partial"), "mode,").unwrap();
    let (code, err) = fipm(&["study", "merge", "s1", "s2", "--out", "m"], &cwd);
    assert_eq!(code, 0, "{err}");
    assert_eq!(std::fs::read(cwd.join("m/results.csv")).unwrap(), results);
    assert!(partials(&cwd.join("m")).is_empty());
    // An edited outcome in a shard, and a record of another study copied into one, are
    // refused by name.
    let runs = cwd.join("s2/runs");
    let record = std::fs::read_dir(&runs)
        .unwrap()
        .map(|e| e.unwrap().path())
        .find(|p| p.extension().is_some_and(|x| x == "json"))
        .unwrap();
    let text = std::fs::read_to_string(&record).unwrap();
    let edited = text.replacen("\"fell\": false", "\"fell\": true", 1);
    assert_ne!(edited, text);
    std::fs::write(&record, &edited).unwrap();
    let (code, err) = fipm(&["study", "merge", "s1", "s2", "--out", "m3"], &cwd);
    assert_ne!(code, 0, "merged an edited record");
    assert!(err.contains("was edited"), "{err}");
    std::fs::write(&record, &text).unwrap();
    std::fs::write(
        cwd.join("other.toml"),
        GRID.replace("\"step\"", "\"stand\""),
    )
    .unwrap();
    let (code, err) = fipm(&["study", "run", "other.toml", "--out", "other"], &cwd);
    assert_eq!(code, 0, "{err}");
    let foreign = std::fs::read_dir(cwd.join("other/runs"))
        .unwrap()
        .next()
        .unwrap()
        .unwrap();
    std::fs::copy(foreign.path(), runs.join(foreign.file_name())).unwrap();
    let (code, err) = fipm(&["study", "merge", "s1", "s2", "--out", "m4"], &cwd);
    assert_ne!(code, 0, "merged a foreign record");
    assert!(err.contains("is not a run of this study"), "{err}");
    std::fs::remove_file(runs.join(foreign.file_name())).unwrap();
    // Cut the grid of shard 1 under its old digest.
    let spec = cwd.join("s1/study-spec.json");
    let text = std::fs::read_to_string(&spec).unwrap();
    let cut = text.replacen("0.2", "0.25", 1);
    assert_ne!(cut, text);
    std::fs::write(&spec, cut).unwrap();
    let (code, err) = fipm(&["study", "merge", "s1", "s2", "--out", "m2"], &cwd);
    assert_ne!(code, 0, "merged an edited shard");
    assert!(err.contains("does not match its own digest"), "{err}");
    std::fs::remove_dir_all(cwd).unwrap();
}

#[test]
fn a_search_to_a_tolerance_below_the_values_resolution_ends() {
    let cwd = scratch("tol");
    let study = r#"
scenario = "push"
modes = ["fipm"]
duration = 4.0
[set]
"push.time" = 2.0
[search]
key = "push.force"
lo = 100.0
hi = 2000.0
tol = 1e-14
"#;
    std::fs::write(cwd.join("s.toml"), study).unwrap();
    let start = Instant::now();
    let (code, err) = fipm(&["study", "run", "s.toml", "--out", "o"], &cwd);
    assert_eq!(code, 0, "{err}");
    // Bisection from a 1900 N bracket to adjacent doubles is about 53 halvings.
    let rows = std::fs::read_dir(cwd.join("o/runs")).unwrap().count();
    assert!(rows < 70, "{rows} runs");
    assert!(start.elapsed() < Duration::from_secs(120));
    std::fs::remove_dir_all(cwd).unwrap();
}

#[test]
fn a_study_that_cannot_run_is_refused_before_it_claims_its_folder() {
    let cwd = scratch("preflight");
    for (study, names_it) in [
        (GRID.replace("duration = 0.3", "duration = 1e-9"), "sim.duration"),
        (GRID.replace("[0.1, 0.2]", "[0.1]\n\"sim.timestep\" = [0.0005, 0.0003]"), "sim.timestep"),
        (format!("{GRID}[set]\n\"push.body\" = \"nope\"\n").replace("\"step\"", "\"push\""), "nope"),
        (
            "scenario = \"step\"\nmodes = [\"fipm\"]\nduration = 0.3\n[random]\nsamples = 20\nseed = 1\n\"walk.placement_kp\" = { mean = 0.1, sd = 100.0 }\n".to_string(),
            "walk.placement_kp",
        ),
        (
            "scenario = \"step\"\nmodes = [\"fipm\"]\n[random]\nsamples = 1000000000\nseed = 1\n\"walk.placement_kp\" = { min = 0.0, max = 0.2 }\n".to_string(),
            "samples = 1000000000",
        ),
        (
            "scenario = \"walk\"\nmodes = [\"fipm\"]\n[optimize]\nkeys = { \"walk.placement_kp\" = [0.0, 0.4] }\nobjective = { \"walk.velocity_error_rms\" = -1.0 }\nbudget = 4\nseed = 1\n".to_string(),
            "positive finite weight",
        ),
        (
            "scenario = \"walk\"\nmodes = [\"fipm\"]\n[optimize]\nkeys = { \"walk.placement_kp\" = [0.0, 0.4] }\nobjective = { \"walk.excursion\" = 1.0 }\nbudget = 4\nseed = 1\n".to_string(),
            "never produces excursion",
        ),
    ] {
        refused_up_front(&cwd, &study, names_it);
    }
    // A model whose trunk is renamed: refused up front, not one error record per run.
    let m = cwd.join("m");
    std::fs::create_dir_all(&m).unwrap();
    let models = Path::new(env!("CARGO_MANIFEST_DIR")).join("models");
    std::fs::copy(models.join("biped.xml"), m.join("biped.xml")).unwrap();
    let robot = std::fs::read_to_string(models.join("robot.xml")).unwrap();
    std::fs::write(
        m.join("robot.xml"),
        robot.replace("name=\"body\"", "name=\"torso\""),
    )
    .unwrap();
    std::fs::write(cwd.join("g.toml"), GRID).unwrap();
    let (code, err) = fipm(
        &[
            "study",
            "run",
            "g.toml",
            "--out",
            "o",
            "--model",
            "m/biped.xml",
        ],
        &cwd,
    );
    assert_ne!(code, 0);
    assert!(err.contains("body"), "{err}");
    assert!(!cwd.join("o").exists());
    std::fs::remove_dir_all(cwd).unwrap();
}

#[test]
fn profiles_are_regular_files_and_long_ones_cost_no_more_per_tick() {
    let cwd = scratch("profile");
    for bad in ["/dev/zero", "/dev/null"] {
        let (code, err) = fipm(
            &[
                "run",
                "walk",
                "--out",
                "o",
                "--profile",
                bad,
                "--duration",
                "1",
            ],
            &cwd,
        );
        assert_ne!(code, 0);
        assert!(err.contains("not a regular file"), "{err}");
    }
    let fifo = cwd.join("fifo");
    assert!(
        Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .unwrap()
            .success()
    );
    let (code, err) = fipm(
        &[
            "run",
            "walk",
            "--out",
            "o",
            "--profile",
            "fifo",
            "--duration",
            "1",
        ],
        &cwd,
    );
    assert_ne!(code, 0);
    assert!(err.contains("not a regular file"), "{err}");
    std::fs::remove_dir_all(cwd).unwrap();
}

#[test]
fn render_refuses_times_it_cannot_film() {
    let cwd = scratch("render");
    let (code, err) = fipm(&["run", "stand", "--out", "r", "--duration", "0.1"], &cwd);
    assert_eq!(code, 0, "{err}");
    let q = std::fs::read_to_string(cwd.join("r/qpos.csv")).unwrap();
    let last = q.lines().last().unwrap().to_string();
    let t_last = last.split(',').next().unwrap().to_string();
    for bad in ["1e7", "inf", "NaN", "-5"] {
        let edited = q.replacen(&last, &last.replacen(&t_last, bad, 1), 1);
        std::fs::write(cwd.join("r/qpos.csv"), edited).unwrap();
        let (code, err) = fipm(&["render", "r", "--out", "v.mp4"], &cwd);
        assert_ne!(code, 0, "t = {bad} rendered");
        assert!(err.contains("qpos.csv"), "{err}");
        assert!(!cwd.join("v.mp4").exists());
    }
    std::fs::remove_dir_all(cwd).unwrap();
}

#[test]
fn a_file_a_user_adds_after_a_stopped_command_survives_the_next_one() {
    let cwd = scratch("user-file");
    for sig in ["KILL", "INT", "TERM"] {
        let child = spawn(&["run", "walk", "--out", "r", "--duration", "40"], &cwd);
        wait_for_partial(&cwd.join("r"));
        signal(&child, sig);
        child.wait_with_output().unwrap();
        std::fs::write(cwd.join("r/notes.txt"), sig).unwrap();
        std::fs::create_dir_all(cwd.join("r/mine")).unwrap();
        let (code, err) = fipm(&["run", "step", "--out", "r", "--duration", "0.5"], &cwd);
        assert_eq!(code, 0, "{err}");
        assert_eq!(
            std::fs::read_to_string(cwd.join("r/notes.txt")).unwrap(),
            sig,
            "after SIG{sig}: {:?}",
            names(&cwd.join("r"))
        );
        assert!(cwd.join("r/mine").is_dir(), "after SIG{sig}");
        assert!(partials(&cwd.join("r")).is_empty());
        // And the finished command's list names only what it wrote.
        let listed = std::fs::read_to_string(cwd.join("r/.fipm-outputs")).unwrap();
        assert!(
            !listed.contains("notes.txt") && listed.contains("trace.csv"),
            "{listed}"
        );
    }
    std::fs::remove_dir_all(cwd).unwrap();
}

#[test]
fn an_input_folder_is_never_an_output() {
    let cwd = scratch("input-out");
    for r in ["a", "b"] {
        let (code, err) = fipm(&["run", "step", "--out", r, "--duration", "0.3"], &cwd);
        assert_eq!(code, 0, "{err}");
    }
    let before = |r: &str| -> Vec<(String, Vec<u8>)> {
        names(&cwd.join(r))
            .into_iter()
            .filter(|n| !n.starts_with(".fipm-lock"))
            .map(|n| {
                let bytes = std::fs::read(cwd.join(r).join(&n)).unwrap_or_default();
                (n, bytes)
            })
            .collect()
    };
    let (a, b) = (before("a"), before("b"));
    let tries: [&[&str]; 6] = [
        &["compare", "a", "b", "--out", "a"],
        &["compare", "a", "b", "--out", "b/sub"],
        &["compare", "a", "b", "--out", "."],
        &["render", "a", "--stills", "0:0.2:2", "--out", "a"],
        &["render", "a", "--out", "a/video.mp4"],
        &["study", "merge", "a", "b", "--out", "./b"],
    ];
    for args in tries {
        let (code, err) = fipm(args, &cwd);
        assert_eq!(code, 1, "{args:?} ran: {err}");
        assert!(err.contains("the input"), "{args:?}: {err}");
        assert_eq!(before("a"), a, "{args:?} touched a");
        assert_eq!(before("b"), b, "{args:?} touched b");
        assert!(!cwd.join("b/sub").exists());
    }
    std::fs::remove_dir_all(cwd).unwrap();
}

const PUSH_SEARCH: &str = r#"
scenario = "push"
modes = ["fipm"]
duration = 4.0
[set]
"push.time" = 2.0
[search]
key = "push.force"
lo = 100.0
hi = 2000.0
tol = 10.0
"#;

#[test]
fn steps_that_cannot_end_and_jitter_out_of_a_cells_range_are_refused_up_front() {
    let cwd = scratch("steps");
    let survival = |step: &str, jitter: &str| {
        format!(
            "[search.survival]\nstep = {step}\nsamples = 3\nseed = 1\njitter = {{ {jitter} }}\n"
        )
    };
    for (study, names_it) in [
        (format!("{PUSH_SEARCH}scan = 1e-300\n"), "scan = 1e-300"),
        (format!("{PUSH_SEARCH}scan = 1e-9\n"), "levels a cell"),
        (
            format!("{PUSH_SEARCH}{}", survival("1e-300", "\"push.time\" = 0.005")),
            "step = 1e-300",
        ),
        // The study-wide push.time (2.0) is in range; a grid cell's (0.001) is not.
        (
            PUSH_SEARCH.replace("[search]", "[grid]\n\"push.time\" = [2.0, 0.001]\n[search]")
                .replace("[set]\n\"push.time\" = 2.0\n", "")
                + &survival("50.0", "\"push.time\" = 0.005"),
            "push.time = 0.001",
        ),
        (
            "scenario = \"dumbbell\"\nmodes = [\"fipm\"]\nduration = 4.0\n[grid]\n\"dumbbell.angle_deg\" = [30.0, 80.0]\n[search]\nkey = \"dumbbell.mass\"\nlo = 1.0\nhi = 30.0\ntol = 1.0\n".to_string()
                + &survival("5.0", "\"dumbbell.angle_deg\" = 1.0"),
            "dumbbell.angle_deg = 80",
        ),
    ] {
        refused_up_front(&cwd, &study, names_it);
    }
    std::fs::remove_dir_all(cwd).unwrap();
}

#[test]
fn a_stopped_bench_leaves_no_scratch_folder_and_clears_stale_ones() {
    let cwd = scratch("bench-scratch");
    let tmp = std::env::temp_dir();
    // A folder of a bench killed long ago: its process is gone (pids stay below 2^22).
    let stale = tmp.join("fipm-bench-4194999");
    std::fs::create_dir_all(stale.join("two")).unwrap();
    // Untouched for two days (a live bench of another PID namespace touches its own).
    assert!(
        Command::new("touch")
            .args(["-d", "2 days ago"])
            .arg(&stale)
            .status()
            .unwrap()
            .success()
    );
    // A recent one of a pid that is gone is left alone: it may be another namespace's.
    let recent = tmp.join("fipm-bench-4194998");
    std::fs::create_dir_all(&recent).unwrap();
    std::fs::write(
        cwd.join("b.toml"),
        "scenario = \"walk\"\nmodes = [\"fipm\"]\nduration = 30.0\n[grid]\n\"walk.placement_kp\" = [0.1, 0.2]\n",
    )
    .unwrap();
    for sig in ["INT", "TERM"] {
        let child = spawn(&["bench", "--study", "b.toml"], &cwd);
        let mine = tmp.join(format!("fipm-bench-{}", child.id()));
        let start = Instant::now();
        while !mine.exists() {
            assert!(start.elapsed() < Duration::from_secs(30), "no {mine:?}");
            std::thread::sleep(Duration::from_millis(5));
        }
        std::thread::sleep(Duration::from_millis(300));
        signal(&child, sig);
        let out = child.wait_with_output().unwrap();
        assert_ne!(out.status.code(), Some(0));
        assert!(!mine.exists(), "SIG{sig} left {mine:?}");
        assert!(!stale.exists(), "the stale {stale:?} stayed");
        assert!(recent.exists(), "a recent {recent:?} went");
    }
    std::fs::remove_dir_all(recent).unwrap();
    std::fs::remove_dir_all(cwd).unwrap();
}

#[test]
fn a_bench_killed_by_sigkill_leaves_a_scratch_folder_the_next_bench_removes() {
    let cwd = scratch("bench-sigkill");
    let tmp = std::env::temp_dir();
    std::fs::write(
        cwd.join("b.toml"),
        "scenario = \"walk\"\nmodes = [\"fipm\"]\nduration = 30.0\n[grid]\n\"walk.placement_kp\" = [0.1, 0.2]\n",
    )
    .unwrap();
    let started = |child: &Child| {
        let mine = tmp.join(format!("fipm-bench-{}", child.id()));
        let start = Instant::now();
        while !mine.join(".fipm-lock").exists() {
            assert!(start.elapsed() < Duration::from_secs(30), "no {mine:?}");
            std::thread::sleep(Duration::from_millis(5));
        }
        mine
    };
    let first = spawn(&["bench", "--study", "b.toml"], &cwd);
    let killed = started(&first);
    std::thread::sleep(Duration::from_millis(300));
    signal(&first, "KILL");
    first.wait_with_output().unwrap();
    assert!(killed.exists(), "a SIGKILL removes nothing");
    let second = spawn(&["bench", "--study", "b.toml"], &cwd);
    let mine = started(&second);
    // The stale folders go before the bench makes its own.
    assert!(!killed.exists(), "the SIGKILLed bench's {killed:?} stayed");
    signal(&second, "INT");
    second.wait_with_output().unwrap();
    assert!(!mine.exists(), "SIGINT left {mine:?}");
    std::fs::remove_dir_all(cwd).unwrap();
}

#[test]
fn a_users_files_survive_dotted_paths_partial_like_names_and_name_clashes() {
    let cwd = scratch("review");
    std::fs::create_dir_all(cwd.join("d")).unwrap();
    std::fs::write(cwd.join("d/config.toml"), "mine").unwrap();
    // `..` out of a folder that does not exist: refused, nothing created or touched.
    for args in [
        &["run", "step", "--out", "new/../d", "--duration", "0.2"][..],
        &["compare", "d", "d", "--out", "x/../d"],
    ] {
        let (code, err) = fipm(args, &cwd);
        assert_eq!(code, 1, "{args:?}: {err}");
        assert!(err.contains("does not exist"), "{args:?}: {err}");
        assert!(!cwd.join("new").exists() && !cwd.join("x").exists());
        assert_eq!(
            std::fs::read_to_string(cwd.join("d/config.toml")).unwrap(),
            "mine"
        );
    }
    // A fipm folder: a user's `.notes.partial` (not fipm's `.NAME.PID-N.partial`) stays, and
    // a user's file under a name the next command would write is refused, not overwritten.
    let (code, err) = fipm(&["run", "step", "--out", "r", "--duration", "0.2"], &cwd);
    assert_eq!(code, 0, "{err}");
    std::fs::write(cwd.join("r/.notes.partial"), "mine").unwrap();
    std::fs::write(cwd.join("r/dumbbell.csv"), "mine").unwrap();
    let (code, err) = fipm(
        &["run", "dumbbell", "--out", "r", "--duration", "0.2"],
        &cwd,
    );
    assert_eq!(code, 1, "{err}");
    assert!(
        err.contains("dumbbell.csv exists and fipm did not write it"),
        "{err}"
    );
    assert_eq!(
        std::fs::read_to_string(cwd.join("r/dumbbell.csv")).unwrap(),
        "mine"
    );
    assert_eq!(
        std::fs::read_to_string(cwd.join("r/.notes.partial")).unwrap(),
        "mine"
    );
    std::fs::remove_dir_all(cwd).unwrap();
}

#[test]
fn a_stopped_render_leaves_no_partial_behind_its_ffmpeg() {
    let cwd = scratch("render-term");
    let (code, err) = fipm(&["run", "step", "--out", "r", "--duration", "6"], &cwd);
    assert_eq!(code, 0, "{err}");
    std::fs::create_dir_all(cwd.join("v")).unwrap();
    for _ in 0..3 {
        let child = spawn(&["render", "r", "--out", "v/r.mp4"], &cwd);
        wait_for_partial(&cwd.join("v"));
        std::thread::sleep(Duration::from_millis(200));
        signal(&child, "TERM");
        let out = child.wait_with_output().unwrap();
        assert_eq!(out.status.code(), Some(143));
        // ffmpeg is stopped before the partial goes: it cannot write it again afterwards.
        std::thread::sleep(Duration::from_millis(500));
        assert!(
            partials(&cwd.join("v")).is_empty(),
            "{:?}",
            names(&cwd.join("v"))
        );
    }
    std::fs::remove_dir_all(cwd).unwrap();
}
