//! A role's command line built from its argument struct, so that a launcher starts
//! a role with exactly the flags the role parses (each role's `argv()` is tested to
//! parse back to the same arguments).

use std::ffi::OsString;
use std::fmt::Display;
use std::path::Path;

/// Command-line arguments, flag by flag. Paths stay `OsString`s: a run folder whose
/// name is not UTF-8 reaches the role unchanged.
#[derive(Debug, Default, Clone, PartialEq, Eq)]
pub struct Argv(Vec<OsString>);

impl Argv {
    /// Starts with `words` (a subcommand such as `learner`, or nothing).
    pub fn new(words: &[&str]) -> Self {
        Self(words.iter().map(OsString::from).collect())
    }

    /// `--name value`.
    pub fn flag(&mut self, name: &str, value: impl Display) -> &mut Self {
        self.0.push(format!("--{name}").into());
        self.0.push(value.to_string().into());
        self
    }

    /// `--name value` when there is a value.
    pub fn opt(&mut self, name: &str, value: Option<impl Display>) -> &mut Self {
        if let Some(v) = value {
            self.flag(name, v);
        }
        self
    }

    /// `--name path`.
    pub fn path(&mut self, name: &str, path: &Path) -> &mut Self {
        self.0.push(format!("--{name}").into());
        self.0.push(path.as_os_str().to_owned());
        self
    }

    /// `--name path` when there is a path.
    pub fn opt_path(&mut self, name: &str, path: Option<&Path>) -> &mut Self {
        if let Some(p) = path {
            self.path(name, p);
        }
        self
    }

    /// `--name` when `on`.
    pub fn switch(&mut self, name: &str, on: bool) -> &mut Self {
        if on {
            self.0.push(format!("--{name}").into());
        }
        self
    }

    /// One bare argument (a program name, a subcommand).
    pub fn arg(&mut self, a: impl Into<OsString>) -> &mut Self {
        self.0.push(a.into());
        self
    }

    /// Appends another command line's arguments.
    pub fn extend(&mut self, other: Argv) -> &mut Self {
        self.0.extend(other.0);
        self
    }

    /// The arguments.
    pub fn into_vec(self) -> Vec<OsString> {
        self.0
    }

    /// The arguments, after a program name (for `clap::Parser::parse_from` in tests).
    pub fn with_program(&self, program: &str) -> Vec<OsString> {
        std::iter::once(OsString::from(program))
            .chain(self.0.iter().cloned())
            .collect()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }
}

/// The longest wait a flag in seconds may ask for (about 31 years): past it
/// `std::time::Duration` cannot hold the value everywhere it is added to an instant.
pub const MAX_SECONDS: f64 = 1e9;

/// Parses a flag in seconds (clap's `value_parser`): a finite number in
/// `0..=`[`MAX_SECONDS`], so that it always converts to a `Duration`.
pub fn seconds(s: &str) -> Result<f64, String> {
    let v: f64 = s
        .parse()
        .map_err(|e| format!("{s:?} is not a number: {e}"))?;
    if !(0.0..=MAX_SECONDS).contains(&v) {
        return Err(format!(
            "{s} s: must be between 0 and {MAX_SECONDS:e} seconds"
        ));
    }
    Ok(v)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seconds_refuses_what_no_duration_holds() {
        assert_eq!(seconds("2.5"), Ok(2.5));
        assert_eq!(seconds("0"), Ok(0.0));
        for bad in ["-1", "nan", "inf", "1e300", "soon"] {
            assert!(seconds(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn flags_come_out_in_order_and_absent_values_leave_nothing() {
        let mut a = Argv::new(&["learner"]);
        a.flag("steps", 5)
            .opt("eta", None::<f32>)
            .opt("seed", Some(3))
            .switch("quiet", false)
            .switch("keep", true)
            .path("out", Path::new("/tmp/x y"));
        let v: Vec<String> = a
            .into_vec()
            .into_iter()
            .map(|s| s.into_string().expect("utf8"))
            .collect();
        assert_eq!(
            v,
            [
                "learner", "--steps", "5", "--seed", "3", "--keep", "--out", "/tmp/x y"
            ]
        );
    }
}
