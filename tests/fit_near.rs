//! scripts/fit_near.py: the joint fit's objective about a fitted point. The study it prints
//! starts at the point, searches only within 1 % of each fitted range about it, is one
//! generation, keeps the fit's objective, and is a study fipm accepts; a point it cannot
//! place is refused, naming the key.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn fit_near(args: &[&str]) -> Output {
    Command::new("/usr/bin/python3")
        .arg("scripts/fit_near.py")
        .args(args)
        .current_dir(root())
        .output()
        .expect("python3 runs scripts/fit_near.py")
}

fn table(path: &Path) -> toml::Table {
    std::fs::read_to_string(path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .parse()
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn num(v: &toml::Value) -> f64 {
    v.as_float()
        .or_else(|| v.as_integer().map(|i| i as f64))
        .expect("a number")
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("fipm-fit-near-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn the_study_about_the_shipped_preset_starts_there_and_stays_within_a_percent() {
    let out = fit_near(&[
        "studies/fit-paper-all.toml",
        "--at",
        "studies/fitted-paper.toml",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let dir = scratch("preset");
    let file = dir.join("near.toml");
    std::fs::write(&file, &out.stdout).unwrap();
    let near = table(&file);
    let fit = table(&root().join("studies/fit-paper-all.toml"));
    let point = table(&root().join("studies/fitted-paper.toml"));

    let ranges = fit["optimize"]["keys"].as_table().unwrap();
    let bounds = near["optimize"]["keys"].as_table().unwrap();
    assert_eq!(
        bounds.keys().collect::<Vec<_>>(),
        ranges.keys().collect::<Vec<_>>(),
        "the same keys as the fit"
    );
    for (key, range) in ranges {
        let (lo, hi) = (num(&range[0]), num(&range[1]));
        let (section, name) = key.split_once('.').unwrap();
        let at = num(&point[section][name]);
        // The start: [set] pins the point, so the study's first candidate is the point.
        assert_eq!(num(&near["set"][key.as_str()]), at, "{key}: the start");
        let b = bounds[key].as_array().unwrap();
        let (blo, bhi) = (num(&b[0]), num(&b[1]));
        let half = 0.01 * (hi - lo);
        let (want_lo, want_hi) = ((at - half).max(lo), (at + half).min(hi));
        let eps = 1e-12 * (hi - lo);
        assert!(
            blo <= at && at <= bhi,
            "{key}: {at} outside its bounds [{blo}, {bhi}]"
        );
        // Inside 1 % of the range, rounded inward to 4 significant digits (as every
        // candidate is rounded), so no candidate lands past them; and nearly all of it.
        assert!(
            blo >= want_lo - eps && bhi <= want_hi + eps,
            "{key}: bounds [{blo}, {bhi}] reach past {at} +/- 1 % of [{lo}, {hi}]"
        );
        assert!(
            bhi - blo >= 0.99 * (want_hi - want_lo),
            "{key}: bounds [{blo}, {bhi}] cover less than {at} +/- 1 % of [{lo}, {hi}]"
        );
        for b in [blo, bhi] {
            assert_eq!(
                format!("{b:.3e}").parse::<f64>().unwrap(),
                b,
                "{key}: bound {b} not at 4 significant digits"
            );
        }
    }
    let o = near["optimize"].as_table().unwrap();
    assert_eq!(o["budget"].as_integer(), Some(32));
    assert_eq!(o["population"].as_integer(), Some(32), "one generation");
    assert_eq!(
        o["objective"], fit["optimize"]["objective"],
        "the fit's objective"
    );
    assert_eq!(o["durations"], fit["optimize"]["durations"]);
    assert_eq!(near["preset"], fit["preset"]);

    // fipm takes it as a study (it checks every key, bound and term by name).
    let status = Command::new(env!("CARGO_BIN_EXE_fipm"))
        .args(["study", "status"])
        .arg(&file)
        .arg("--out")
        .arg(dir.join("out"))
        .current_dir(root())
        .output()
        .unwrap();
    let said = String::from_utf8_lossy(&status.stdout);
    assert!(
        status.status.success() && said.starts_with("new"),
        "fipm study status: {said}{}",
        String::from_utf8_lossy(&status.stderr)
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn about_the_winner_it_starts_at_the_lowest_cost_start() {
    let dir = scratch("winner");
    let fit = table(&root().join("studies/fit-paper-all.toml"));
    let ranges = fit["optimize"]["keys"].as_table().unwrap();
    let keys: Vec<&String> = ranges.keys().collect();
    // Two starts: seed 2's best candidate (cost 1.5, its second) is the lowest of both.
    for (seed, rows) in [
        (1, [(0.25, 3.0), (0.5, 2.0)]),
        (2, [(0.75, 4.0), (0.3, 1.5)]),
    ] {
        let d = dir.join(format!("seed-{seed}"));
        std::fs::create_dir_all(&d).unwrap();
        let mut text = keys
            .iter()
            .map(|k| k.as_str())
            .collect::<Vec<_>>()
            .join(",")
            + ",cost\n";
        for (share, cost) in rows {
            for k in &keys {
                let r = ranges[k.as_str()].as_array().unwrap();
                let (lo, hi) = (num(&r[0]), num(&r[1]));
                text += &format!("{},", lo + share * (hi - lo));
            }
            text += &format!("{cost}\n");
        }
        std::fs::write(d.join("results.csv"), text).unwrap();
    }
    let out = fit_near(&[
        "studies/fit-paper-all.toml",
        "--winner",
        dir.to_str().unwrap(),
        "1",
        "2",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let near: toml::Table = String::from_utf8(out.stdout).unwrap().parse().unwrap();
    for k in &keys {
        let r = ranges[k.as_str()].as_array().unwrap();
        let (lo, hi) = (num(&r[0]), num(&r[1]));
        let want: f64 = format!("{}", lo + 0.3 * (hi - lo)).parse().unwrap();
        assert_eq!(num(&near["set"][k.as_str()]), want, "{k}: seed 2's winner");
    }
    // A start that has not run is named.
    let out = fit_near(&[
        "studies/fit-paper-all.toml",
        "--winner",
        dir.to_str().unwrap(),
        "1",
        "3",
    ]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && out.stdout.is_empty());
    assert!(err.contains("seed-3/results.csv: missing"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_point_it_cannot_place_is_refused_by_name() {
    let dir = scratch("refused");
    let missing = dir.join("missing.toml");
    std::fs::write(&missing, "[walk]\nplacement_kp = 0.1\n").unwrap();
    let outside = dir.join("outside.toml");
    let mut text = std::fs::read_to_string(root().join("studies/fitted-paper.toml")).unwrap();
    text = text.replace("toe_scale = ", "toe_scale = 9");
    std::fs::write(&outside, text).unwrap();
    for (file, says) in [
        (&missing, "no number for 'dumbbell.restitution'"),
        (&outside, "robot.toe_scale = 9"),
    ] {
        let out = fit_near(&["studies/fit-paper-all.toml", "--at", file.to_str().unwrap()]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{}: accepted", file.display());
        assert!(out.stdout.is_empty(), "{}: printed a study", file.display());
        assert!(err.contains(says), "{}: {err}", file.display());
    }
    let _ = std::fs::remove_dir_all(&dir);
}
