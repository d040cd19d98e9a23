//! Configuration files and per-mode values: each walking mode its own `[walk]` values, a
//! file's keys win over a scenario's defaults, one loader for `--config` and a study's
//! `configs`, and files that are not regular files refused at once.

use std::path::Path;
use std::time::{Duration, Instant};

mod common;
use common::{fipm, scratch};

fn ok(args: &[&str], cwd: &Path) -> String {
    let (code, err) = fipm(args, cwd);
    assert_eq!(code, 0, "fipm {args:?}: {err}");
    err
}

fn toml_of(dir: &Path) -> toml::Table {
    std::fs::read_to_string(dir.join("config.toml"))
        .unwrap()
        .parse()
        .unwrap()
}

fn walk_value(dir: &Path, key: &str) -> f64 {
    toml_of(dir)["walk"][key].as_float().unwrap()
}

#[test]
fn each_mode_runs_its_own_walk_values_and_its_config_records_them() {
    let d = scratch("modes");
    // The shipped defaults: the IPM's own placement gains, the FIPM's [walk].
    ok(
        &[
            "run",
            "step",
            "--mode",
            "ipm",
            "--out",
            "i",
            "--duration",
            "0.3",
        ],
        &d,
    );
    ok(
        &[
            "run",
            "step",
            "--mode",
            "fipm",
            "--out",
            "f",
            "--duration",
            "0.3",
        ],
        &d,
    );
    assert_ne!(
        walk_value(&d.join("i"), "placement_kp"),
        walk_value(&d.join("f"), "placement_kp")
    );
    // A file's [walk.MODE] over its [walk]; a --set walk.MODE.KEY over both.
    std::fs::write(
        d.join("c.toml"),
        "[walk]\nankle_dt = 0.3\nplacement_kp = 0.2\n[walk.ipm]\nplacement_kp = 0.05\n[walk.fipm]\nankle_dt = 0.25\n",
    )
    .unwrap();
    let run = |mode: &str, out: &str, extra: &[&str]| {
        let mut args = vec![
            "run",
            "step",
            "--mode",
            mode,
            "--out",
            out,
            "--duration",
            "0.3",
            "--config",
            "c.toml",
        ];
        args.extend(extra);
        ok(&args, &d);
        d.join(out)
    };
    let i = run("ipm", "ci", &[]);
    assert_eq!(walk_value(&i, "placement_kp"), 0.05);
    assert_eq!(walk_value(&i, "ankle_dt"), 0.3);
    let f = run("fipm", "cf", &[]);
    assert_eq!(walk_value(&f, "placement_kp"), 0.2);
    assert_eq!(walk_value(&f, "ankle_dt"), 0.25);
    let s = run(
        "fipm",
        "cs",
        &[
            "--set",
            "walk.fipm.ankle_dt=0.4",
            "--set",
            "walk.ipm.ankle_dt=0.1",
        ],
    );
    assert_eq!(walk_value(&s, "ankle_dt"), 0.4);
    // The run's config.toml has no per-mode tables left: it is the run, in any mode.
    assert!(toml_of(&i)["walk"].get("ipm").is_none());
    ok(
        &[
            "run",
            "step",
            "--mode",
            "ipm",
            "--out",
            "again",
            "--duration",
            "0.3",
            "--config",
            "ci/config.toml",
        ],
        &d,
    );
    assert_eq!(
        std::fs::read(d.join("ci/trace.csv")).unwrap(),
        std::fs::read(d.join("again/trace.csv")).unwrap()
    );
    // Bad per-mode values are named as written.
    for (set, names) in [
        ("walk.ipm.placement_kx=1", "walk.ipm.placement_kx"),
        ("walk.ipm.placement_kp=-1", "walk.ipm.placement_kp = -1"),
        ("walk.fipm.ankle_dt=\"x\"", "walk.fipm.ankle_dt"),
    ] {
        let (code, err) = fipm(&["run", "step", "--out", "bad", "--set", set], &d);
        assert_eq!(code, 1, "{set}: {err}");
        assert!(err.contains(names), "{set}: {err}");
        assert!(!d.join("bad").exists());
    }
    std::fs::remove_dir_all(d).unwrap();
}

#[test]
fn the_ipm_walks_the_paper_session_at_its_shipped_values() {
    let d = scratch("ipm-walk");
    let err = ok(&["run", "walk", "--mode", "ipm", "--out", "w"], &d);
    assert!(err.contains("did not fall"), "{err}");
    std::fs::remove_dir_all(d).unwrap();
}

#[test]
fn a_config_files_duration_is_the_runs_length_in_every_scenario() {
    let d = scratch("duration");
    std::fs::write(d.join("c.toml"), "[sim]\nduration = 0.25\n").unwrap();
    for scenario in [
        "stand", "walk", "step", "push", "kick", "dumbbell", "snow", "stones",
    ] {
        ok(
            &["run", scenario, "--config", "c.toml", "--out", scenario],
            &d,
        );
        let s: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(d.join(scenario).join("summary.json")).unwrap(),
        )
        .unwrap();
        let t = common::floats(&d.join(scenario), "trace.csv", "t");
        let last = *t.last().unwrap();
        assert!(
            (last - 0.25).abs() <= 0.0011,
            "{scenario}: ran to {last} s: {s}"
        );
        assert_eq!(
            toml_of(&d.join(scenario))["sim"]["duration"].as_float(),
            Some(0.25),
            "{scenario}"
        );
    }
    // --duration is the user's too, and wins over the file.
    ok(
        &[
            "run",
            "walk",
            "--config",
            "c.toml",
            "--duration",
            "0.1",
            "--out",
            "w2",
        ],
        &d,
    );
    assert_eq!(
        toml_of(&d.join("w2"))["sim"]["duration"].as_float(),
        Some(0.1)
    );
    std::fs::remove_dir_all(d).unwrap();
}

#[test]
fn a_file_that_is_not_a_regular_file_is_refused_at_once() {
    let d = scratch("fifo");
    let fifo = d.join("pipe.toml");
    assert!(
        std::process::Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .unwrap()
            .success()
    );
    std::fs::write(d.join("s.toml"), "scenario = \"step\"\nmodes = [\"fipm\"]\nduration = 0.1\nconfigs = { fipm = \"/dev/zero\" }\n").unwrap();
    let start = Instant::now();
    for args in [
        &["run", "step", "--config", "pipe.toml", "--out", "o"][..],
        &["run", "step", "--config", "/dev/zero", "--out", "o"],
        &["study", "run", "pipe.toml", "--out", "o"],
        &["study", "run", "/dev/zero", "--out", "o"],
        &["study", "run", "s.toml", "--out", "o"],
    ] {
        let (code, err) = fipm(args, &d);
        assert_eq!(code, 1, "{args:?}: {err}");
        assert!(err.contains("not a regular file"), "{args:?}: {err}");
        assert!(!d.join("o").exists());
    }
    assert!(start.elapsed() < Duration::from_secs(20));
    std::fs::remove_dir_all(d).unwrap();
}

#[test]
fn a_studys_configs_load_what_config_loads() {
    let d = scratch("configs");
    ok(
        &[
            "run",
            "step",
            "--mode",
            "ipm",
            "--out",
            "r",
            "--duration",
            "0.3",
            "--set",
            "walk.placement_kp=0.07",
        ],
        &d,
    );
    let (code, toml) = {
        let o = std::process::Command::new(env!("CARGO_BIN_EXE_fipm"))
            .args(["config", "--toml", "--set", "preset=paper"])
            .current_dir(&d)
            .output()
            .unwrap();
        (o.status.code(), String::from_utf8(o.stdout).unwrap())
    };
    assert_eq!(code, Some(0));
    std::fs::write(d.join("paper.toml"), toml).unwrap();
    std::fs::write(
        d.join("s.toml"),
        "scenario = \"step\"\nmodes = [\"ipm\", \"fipm\"]\nduration = 0.3\nconfigs = { ipm = \"r/config.toml\", fipm = \"paper.toml\" }\n",
    )
    .unwrap();
    ok(&["study", "run", "s.toml", "--out", "st"], &d);
    std::fs::remove_dir_all(d).unwrap();
}

#[test]
fn a_sweep_refuses_a_value_given_twice() {
    let d = scratch("sweep-dup");
    for values in ["100,100", "0.1,0.10", "0.1,0.2,0.1"] {
        let (code, err) = fipm(
            &[
                "sweep",
                "push",
                "--param",
                "push.force",
                "--values",
                values,
                "--out",
                "o",
                "--duration",
                "0.1",
            ],
            &d,
        );
        assert_eq!(code, 1, "{values}: {err}");
        assert!(err.contains("twice"), "{values}: {err}");
        assert!(!d.join("o").exists());
    }
    std::fs::remove_dir_all(d).unwrap();
}

#[test]
fn the_ipms_shipped_values_are_its_tuning_studys_winner() {
    // studies/tuned-ipm.toml is rewritten by `scripts/reproduce.sh --studies`; the defaults
    // must follow it, or say why not.
    let tuned: toml::Table = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/studies/tuned-ipm.toml"
    ))
    .unwrap()
    .parse()
    .unwrap();
    let defaults = fipm::config::Config::default();
    let mut own = defaults.walk_modes["ipm"].clone();
    // The IPM's point foot is what the mode is, not a tuned value: its tuning ran on it.
    assert_eq!(own.remove("limp_ankles"), Some(toml::Value::Boolean(true)));
    let tuned = tuned["walk"].as_table().unwrap();
    assert_eq!(own.len(), tuned.len(), "{own:?} against {tuned:?}");
    for (k, v) in tuned {
        assert_eq!(own[k].as_float(), v.as_float(), "walk.ipm.{k}");
    }
}

#[test]
fn a_files_sets_keep_its_per_mode_values_over_its_shared_ones() {
    // As sets (a study's `configs`), the file must give what --config gives.
    let d = scratch("file-sets");
    let path = d.join("c.toml");
    std::fs::write(
        &path,
        "[walk]\nplacement_kp = 0.2\nz0 = 0.69\n[walk.ipm]\nplacement_kp = 0.05\n",
    )
    .unwrap();
    let sets: Vec<String> = fipm::config::Config::file_sets(&path)
        .unwrap()
        .into_iter()
        .map(|(k, v)| format!("{k}={v}"))
        .collect();
    let by_sets = fipm::config::Config::load(None, &sets).unwrap();
    let by_file = fipm::config::Config::load(Some(&path), &[]).unwrap();
    for mode in ["ipm", "fipm"] {
        assert_eq!(
            by_sets.for_mode(mode).unwrap().walk,
            by_file.for_mode(mode).unwrap().walk,
            "{mode}"
        );
    }
    assert_eq!(by_sets.for_mode("ipm").unwrap().walk.placement_kp, 0.05);
    std::fs::remove_dir_all(d).unwrap();
}

#[test]
fn a_whole_walk_section_set_is_as_shared_as_its_dotted_keys() {
    // `--set walk={placement_kp = 0.2}` and `--set walk.placement_kp=0.2` are the same set: a
    // later layer's shared key replaces the IPM's own value in both.
    let inline = fipm::config::Config::load(None, &["walk={placement_kp = 0.2}".into()]).unwrap();
    let dotted = fipm::config::Config::load(None, &["walk.placement_kp=0.2".into()]).unwrap();
    for mode in ["ipm", "fipm"] {
        let (a, b) = (
            inline.for_mode(mode).unwrap().walk,
            dotted.for_mode(mode).unwrap().walk,
        );
        assert_eq!(a, b, "{mode}");
        assert_eq!(a.placement_kp, 0.2, "{mode}");
    }
    // The IPM keeps its own values of the keys the section does not name.
    let own = fipm::config::Config::default().walk_modes["ipm"]["placement_ki"]
        .as_float()
        .unwrap();
    assert_eq!(inline.for_mode("ipm").unwrap().walk.placement_ki, own);
}
