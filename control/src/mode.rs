//! The walking controller's modes, in one table: each mode's name, its place in the lists
//! every table and study reads, and its own `[walk.MODE]` defaults. The configuration
//! (`config.rs`: which `[walk.MODE]` tables a file may have, and their shipped values), the
//! controllers' registry and a study's default modes all read this file, so a new mode is
//! its row here, what it changes in the walker (`controller/fipm.rs`) and what it changes in
//! the reduced model's laws (`reduced/mod.rs`): three files. A leaf: it reads nothing of the
//! crate, so that both the configuration and the controllers can read it.

use serde::Serialize;

/// Whether the stance ankle helps (the paper's FIPM) or is limp (the point-foot IPM).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Mode {
    /// Footed inverted pendulum: ankle torque by eq. 22 within eq. 16.
    Fipm,
    /// Inverted pendulum: stance ankle torque zero, balance by foot placement only.
    Ipm,
}

impl Mode {
    /// Every mode, in the order the controllers' registry lists them (the FIPM first), and
    /// the order of the `[walk.MODE]` tables in a file.
    pub const ALL: [Mode; 2] = [Mode::Fipm, Mode::Ipm];

    /// Every mode, IPM first: the order of every table, and of a study's default modes
    /// (the paper's baseline before its method). [`Mode::ALL`] reversed, which a test holds.
    pub const BOTH: [Mode; 2] = [Mode::Ipm, Mode::Fipm];

    /// Lower-case name: `--mode`, a study's `modes`, `[walk.MODE]`.
    pub fn label(self) -> &'static str {
        match self {
            Mode::Fipm => "fipm",
            Mode::Ipm => "ipm",
        }
    }

    /// The mode called `name`, if there is one.
    pub(crate) fn named(name: &str) -> Option<Mode> {
        Mode::ALL.into_iter().find(|m| m.label() == name)
    }

    /// The shipped values this mode walks best with where they differ from `[walk]`'s
    /// (which are the FIPM's): its `[walk.MODE]` defaults, empty for none. The IPM: a point
    /// foot (`limp_ankles`: the paper's IPM has none but its placement), and what
    /// `studies/tune-ipm.toml` tuned for it on that foot: its placement gains, step
    /// frequency and height loop (`studies/tuned-ipm.toml`, whose header gives the cost at
    /// these and at the FIPM's); at the FIPM's values it falls in the paper's walk.
    /// tests/config_files.rs keeps these equal to the file's.
    pub(crate) fn own_walk(self) -> toml::Table {
        let mut own = toml::Table::new();
        match self {
            Mode::Fipm => {}
            Mode::Ipm => {
                own.insert("limp_ankles".into(), toml::Value::Boolean(true));
                own.insert("height_wn".into(), toml::Value::Float(22.84));
                own.insert("placement_kp".into(), toml::Value::Float(0.1531));
                own.insert("placement_ki".into(), toml::Value::Float(0.1095));
                own.insert("step_frequency".into(), toml::Value::Float(3.216));
            }
        }
        own
    }
}

impl std::fmt::Display for Mode {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.label())
    }
}

impl std::str::FromStr for Mode {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        Mode::named(s).ok_or_else(|| {
            let labels: Vec<_> = Mode::ALL.iter().map(|m| m.label()).collect();
            format!("unknown mode {s:?}, expected {}", labels.join(" or "))
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn both_lists_every_mode_and_every_label_names_its_mode() {
        let mut both = Mode::BOTH.to_vec();
        both.reverse();
        assert_eq!(both, Mode::ALL);
        for m in Mode::ALL {
            assert_eq!(m.label().parse::<Mode>(), Ok(m));
        }
        assert_eq!(
            "walk".parse::<Mode>(),
            Err("unknown mode \"walk\", expected fipm or ipm".to_string())
        );
    }
}
