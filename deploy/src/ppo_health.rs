//! `darl ppo-health`: how PPO's updates went over learning runs, from their
//! `metrics.jsonl`: per window of rounds the training return and episode length, the
//! policy's entropy, the approximate KL of an update (median and largest), the clip
//! fraction and the value function's explained variance. A JSON file for the numbers,
//! a PNG to look at. It reads what the learner wrote; it runs nothing.

use crate::plot::{Curve, CurvePanel, curve_grid};
use anyhow::{Context, Result, bail};
use serde::Serialize;
use std::path::{Path, PathBuf};

/// What to read and where to write.
#[derive(Debug, Clone)]
pub struct Config {
    /// `(label, run folder)`: each folder holds a learner's `metrics.jsonl`.
    pub runs: Vec<(String, PathBuf)>,
    /// Rounds per window (the last window may be shorter).
    pub window: usize,
    /// Folder of `ppo-health.json` and `ppo-health.png`.
    pub out: PathBuf,
    /// Title of the picture.
    pub title: String,
}

/// One round's PPO figures, as the learner logged them (`None` where it logged null:
/// a non-finite value, or no episode ended).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Round {
    /// The round (`iteration`).
    pub round: u64,
    /// Mean true return of the episodes that ended in it.
    pub train_return: Option<f64>,
    /// Their mean length.
    pub train_length: Option<f64>,
    /// Approximate KL(π_old ‖ π) of its update.
    pub approx_kl: Option<f64>,
    /// Fraction of samples whose ratio was clipped.
    pub clip_frac: Option<f64>,
    /// Policy entropy after the update.
    pub entropy: Option<f64>,
    /// Fraction of return variance the value function explained.
    pub explained_variance: Option<f64>,
}

/// One window's summary; each figure is over the window's rounds that logged it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Window {
    /// First round of the window.
    pub first: u64,
    /// Last round of the window.
    pub last: u64,
    /// Median of the rounds' training returns.
    pub median_return: Option<f64>,
    /// Mean of the rounds' mean episode lengths.
    pub mean_length: Option<f64>,
    /// Mean entropy.
    pub mean_entropy: Option<f64>,
    /// Median approximate KL.
    pub median_kl: Option<f64>,
    /// Largest approximate KL, and its round.
    pub max_kl: Option<(f64, u64)>,
    /// Median clip fraction.
    pub median_clip_frac: Option<f64>,
    /// Median explained variance.
    pub median_explained_variance: Option<f64>,
}

/// One run's windows.
#[derive(Debug, Clone, Serialize)]
pub struct RunHealth {
    /// The run's label in the picture.
    pub label: String,
    /// Its folder.
    pub dir: PathBuf,
    /// Rounds read.
    pub rounds: usize,
    /// The windows, in round order.
    pub windows: Vec<Window>,
}

impl RunHealth {
    /// The run's largest approximate KL, and its round.
    pub fn max_kl(&self) -> Option<(f64, u64)> {
        self.windows
            .iter()
            .filter_map(|w| w.max_kl)
            .fold(None, larger)
    }
}

/// The larger of a KL so far and another `(KL, round)`, the earlier round on a tie.
fn larger(m: Option<(f64, u64)>, q: (f64, u64)) -> Option<(f64, u64)> {
    match m {
        Some(m) if m.0 >= q.0 => Some(m),
        _ => Some(q),
    }
}

/// `label=folder`, or a bare folder labelled by its name.
pub fn labelled(arg: &str) -> (String, PathBuf) {
    crate::cli::parse_labelled(arg).unwrap_or_else(|_| {
        let p = PathBuf::from(arg);
        let label = p
            .file_name()
            .map_or_else(|| arg.to_string(), |n| n.to_string_lossy().into_owned());
        (label, p)
    })
}

/// Reads `dir/metrics.jsonl`; a line that is not a learner's round names its file and
/// line number.
pub fn read(dir: &Path) -> Result<Vec<Round>> {
    let path = dir.join("metrics.jsonl");
    let text =
        std::fs::read_to_string(&path).with_context(|| format!("reading {}", path.display()))?;
    let rounds = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
        .map(|(i, l)| {
            let at = || format!("{} line {}", path.display(), i + 1);
            let v: serde_json::Value = serde_json::from_str(l).with_context(at)?;
            let round = v["iteration"]
                .as_u64()
                .with_context(|| format!("{}: no iteration", at()))?;
            if !v["ppo"].is_object() {
                bail!("{}: no ppo statistics (not a learner's metrics?)", at());
            }
            let ppo = |k: &str| v["ppo"][k].as_f64();
            Ok(Round {
                round,
                train_return: v["train_return"].as_f64(),
                train_length: v["train_length"].as_f64(),
                approx_kl: ppo("approx_kl"),
                clip_frac: ppo("clip_frac"),
                entropy: ppo("entropy"),
                explained_variance: ppo("explained_variance"),
            })
        })
        .collect::<Result<Vec<_>>>()?;
    if rounds.is_empty() {
        bail!("{}: no rounds", path.display());
    }
    Ok(rounds)
}

/// Splits `rounds` (in file order) into windows of `window` rounds and summarises each.
pub fn windows(rounds: &[Round], window: usize) -> Vec<Window> {
    rounds
        .chunks(window.max(1))
        .map(|w| {
            let of = |f: fn(&Round) -> Option<f64>| -> Vec<f64> {
                w.iter().filter_map(f).filter(|x| x.is_finite()).collect()
            };
            let kl = of(|r| r.approx_kl);
            let max_kl = w
                .iter()
                .filter_map(|r| Some((r.approx_kl.filter(|x| x.is_finite())?, r.round)))
                .fold(None, larger);
            Window {
                first: w[0].round,
                last: w[w.len() - 1].round,
                median_return: median(of(|r| r.train_return)),
                mean_length: mean(&of(|r| r.train_length)),
                mean_entropy: mean(&of(|r| r.entropy)),
                median_kl: median(kl),
                max_kl,
                median_clip_frac: median(of(|r| r.clip_frac)),
                median_explained_variance: median(of(|r| r.explained_variance)),
            }
        })
        .collect()
}

/// The median (the mean of the middle two of an even count); `None` when empty.
pub fn median(mut xs: Vec<f64>) -> Option<f64> {
    if xs.is_empty() {
        return None;
    }
    xs.sort_by(f64::total_cmp);
    let n = xs.len();
    Some(if n % 2 == 1 {
        xs[n / 2]
    } else {
        (xs[n / 2 - 1] + xs[n / 2]) / 2.0
    })
}

fn mean(xs: &[f64]) -> Option<f64> {
    (!xs.is_empty()).then(|| xs.iter().sum::<f64>() / xs.len() as f64)
}

/// Reads every run, writes `ppo-health.json` and `ppo-health.png` into `cfg.out`.
pub fn run(cfg: &Config) -> Result<Vec<RunHealth>> {
    if cfg.runs.is_empty() {
        bail!("no runs to read: give one or more run folders");
    }
    if cfg.window == 0 {
        bail!("--window must be at least 1 round");
    }
    let runs = cfg
        .runs
        .iter()
        .map(|(label, dir)| {
            let rounds = read(dir)?;
            Ok(RunHealth {
                label: label.clone(),
                dir: dir.clone(),
                rounds: rounds.len(),
                windows: windows(&rounds, cfg.window),
            })
        })
        .collect::<Result<Vec<_>>>()?;
    std::fs::create_dir_all(&cfg.out).with_context(|| format!("creating {}", cfg.out.display()))?;
    crate::write_json(
        &cfg.out.join("ppo-health.json"),
        &serde_json::json!({ "window": cfg.window, "runs": runs }),
    )?;
    plot(cfg, &runs)?;
    Ok(runs)
}

fn log_kl(x: f64) -> f64 {
    x.max(1e-6).log10()
}

/// Six panels, a line per run at each window's last round; the KL panel is on a log
/// scale (values below 1e-6 drawn at 1e-6) with the window's largest KL dashed.
fn plot(cfg: &Config, runs: &[RunHealth]) -> Result<()> {
    type Pick = fn(&Window) -> Option<f64>;
    let panel = |title: &str, pick: Pick, dashed: Option<Pick>| CurvePanel {
        title: title.to_string(),
        curves: runs
            .iter()
            .enumerate()
            .flat_map(|(k, r)| {
                let line = |p: Pick, dashed: bool| Curve {
                    label: k,
                    dashed,
                    points: r
                        .windows
                        .iter()
                        .filter_map(|w| Some((w.last as f64, p(w)?)))
                        .filter(|q| q.1.is_finite())
                        .collect(),
                };
                std::iter::once(line(pick, false)).chain(dashed.map(|p| line(p, true)))
            })
            .collect(),
    };
    let panels = [
        panel("training return (median)", |w| w.median_return, None),
        panel("episode length (mean)", |w| w.mean_length, None),
        panel("policy entropy (mean)", |w| w.mean_entropy, None),
        panel(
            "log10 approx-KL of an update",
            |w| Some(log_kl(w.median_kl?)),
            Some(|w| Some(log_kl(w.max_kl?.0))),
        ),
        panel("clip fraction (median)", |w| w.median_clip_frac, None),
        panel(
            "explained variance (median)",
            |w| w.median_explained_variance,
            None,
        ),
    ];
    let labels: Vec<(&str, usize)> = runs
        .iter()
        .enumerate()
        .map(|(k, r)| (r.label.as_str(), k))
        .collect();
    curve_grid(
        &cfg.out.join("ppo-health.png"),
        &cfg.title,
        &labels,
        ("window median / mean", "window largest"),
        &format!("round (windows of {})", cfg.window),
        &panels,
        3,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A fresh folder under the system's temp dir, unique to this test and process.
    fn scratch(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("darl-ppo-health-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).expect("test io");
        d
    }

    fn round(round: u64, kl: Option<f64>, ret: Option<f64>) -> Round {
        Round {
            round,
            train_return: ret,
            train_length: ret.map(|r| r / 10.0),
            approx_kl: kl,
            clip_frac: kl.map(|k| k * 2.0),
            entropy: Some(round as f64),
            explained_variance: Some(0.5),
        }
    }

    #[test]
    fn a_run_is_labelled_or_named_by_its_folder() {
        assert_eq!(
            labelled("gail s0=runs/x/gail-s0"),
            ("gail s0".to_string(), PathBuf::from("runs/x/gail-s0"))
        );
        assert_eq!(
            labelled("runs/x/darl-s1/"),
            ("darl-s1".to_string(), PathBuf::from("runs/x/darl-s1/"))
        );
    }

    #[test]
    fn median_of_odd_even_and_empty_counts() {
        assert_eq!(median(vec![3.0, 1.0, 2.0]), Some(2.0));
        assert_eq!(median(vec![4.0, 1.0, 3.0, 2.0]), Some(2.5));
        assert_eq!(median(vec![]), None);
    }

    #[test]
    fn windows_summarise_their_own_rounds() {
        let rounds = [
            round(1, Some(0.01), Some(100.0)),
            round(2, Some(0.05), None),
            round(3, Some(0.02), Some(300.0)),
            round(4, Some(0.9), Some(50.0)),
            round(5, None, Some(70.0)),
        ];
        let w = windows(&rounds, 3);
        assert_eq!(w.len(), 2);
        assert_eq!((w[0].first, w[0].last, w[1].first, w[1].last), (1, 3, 4, 5));
        // Round 2 ended no episode: the median is of rounds 1 and 3 only.
        assert_eq!(w[0].median_return, Some(200.0));
        assert_eq!(w[0].mean_length, Some(20.0));
        assert_eq!(w[0].median_kl, Some(0.02));
        assert_eq!(w[0].max_kl, Some((0.05, 2)));
        assert_eq!(w[0].mean_entropy, Some(2.0));
        // Round 5 logged no KL (null: not finite): window 2's KL is round 4's.
        assert_eq!(w[1].median_kl, Some(0.9));
        assert_eq!(w[1].max_kl, Some((0.9, 4)));
        assert_eq!(w[1].median_clip_frac, Some(1.8));
        assert_eq!(w[1].median_return, Some(60.0));
    }

    #[test]
    fn read_takes_a_learner_line_and_names_a_bad_one() {
        let dir = scratch("read");
        let good = r#"{"iteration":7,"train_return":null,"train_length":null,"ppo":{"approx_kl":0.25,"clip_frac":0.4,"entropy":-3.5,"explained_variance":null}}"#;
        std::fs::write(dir.join("metrics.jsonl"), format!("{good}\n")).expect("test io");
        let r = read(&dir).expect("test io");
        assert_eq!(
            r,
            [Round {
                round: 7,
                train_return: None,
                train_length: None,
                approx_kl: Some(0.25),
                clip_frac: Some(0.4),
                entropy: Some(-3.5),
                explained_variance: None,
            }]
        );
        std::fs::write(
            dir.join("metrics.jsonl"),
            format!("{good}\n{{\"iteration\":8}}\n"),
        )
        .expect("test io");
        let e = format!("{:#}", read(&dir).expect_err("an error"));
        assert!(e.contains("metrics.jsonl line 2: no ppo"), "{e}");
        std::fs::write(dir.join("metrics.jsonl"), "{not json\n").expect("test io");
        let e = format!("{:#}", read(&dir).expect_err("an error"));
        assert!(e.contains("metrics.jsonl line 1"), "{e}");
        std::fs::write(dir.join("metrics.jsonl"), "").expect("test io");
        let e = format!("{:#}", read(&dir).expect_err("an error"));
        assert!(e.contains("no rounds"), "{e}");
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn run_writes_the_json_and_the_picture() {
        let dir = scratch("run");
        let run_dir = dir.join("a");
        std::fs::create_dir_all(&run_dir).expect("test io");
        let lines: String = (1..=10)
            .map(|i| {
                format!(
                    "{{\"iteration\":{i},\"train_return\":{},\"train_length\":100,\"ppo\":{{\"approx_kl\":{},\"clip_frac\":0.2,\"entropy\":1.0,\"explained_variance\":0.9}}}}\n",
                    i * 10,
                    0.01 * i as f64
                )
            })
            .collect();
        std::fs::write(run_dir.join("metrics.jsonl"), lines).expect("test io");
        let out = dir.join("out");
        let cfg = Config {
            runs: vec![("a".into(), run_dir)],
            window: 4,
            out: out.clone(),
            title: "test".into(),
        };
        let r = run(&cfg).expect("test io");
        assert_eq!(r[0].rounds, 10);
        assert_eq!(r[0].windows.len(), 3);
        assert_eq!(r[0].windows[2].max_kl, Some((0.1, 10)));
        assert_eq!(r[0].max_kl(), Some((0.1, 10)));
        let json: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(out.join("ppo-health.json")).expect("test io"),
        )
        .expect("test io");
        assert_eq!(json["window"], 4);
        assert_eq!(json["runs"][0]["windows"][0]["median_return"], 25.0);
        assert!(
            std::fs::metadata(out.join("ppo-health.png"))
                .expect("test io")
                .len()
                > 1000
        );
        let empty = Config {
            runs: vec![],
            ..cfg.clone()
        };
        assert!(run(&empty).is_err());
        let zero = Config { window: 0, ..cfg };
        assert!(format!("{:#}", run(&zero).expect_err("an error")).contains("--window"));
        let _ = std::fs::remove_dir_all(&dir);
    }
}
