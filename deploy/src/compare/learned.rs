//! A comparison's learned rewards: learning one where it is missing, the record
//! of the reward each result was made on (`<out>/learn/<algo>-s<seed>.json`, with
//! records of replaced rewards in `learn/replaced/`), and setting a result made on
//! a stale reward aside so that it is made again.

use super::{
    CompareConfig, RewardUsed, TRANSFERRED, afresh_on_stale_checkpoint, is_learned,
    prune_run_files, read,
};
use anyhow::{Context, Result};
use darl_learner::Algo;
use std::path::{Path, PathBuf};

/// The digest of the reward that `algo` and `seed` have now (what a run made next
/// would use), learned first if it is not there.
pub fn current_reward(
    cfg: &CompareConfig,
    algo: Algo,
    seed: u64,
    progress: bool,
) -> Result<String> {
    let (dir, _) = ensure_learned(cfg, algo, seed, progress)?;
    learned_digest(&dir)
}

/// The digest of the reward in the reward-learning run folder `dir`.
pub fn learned_digest(dir: &Path) -> Result<String> {
    let ens = dir.join("reward.ensemble");
    Ok(darl_reward::Ensemble::load(&ens)
        .with_context(|| format!("reading {}", ens.display()))?
        .digest()?)
}

/// Moves the result of `method` and `seed` to `<out>/runs/replaced/`, named by the
/// reward it was made on, and its run folder to `<runs_dir>/replaced/`, so that
/// [`run`](super::run) makes it again from the start; returns where the result went.
pub fn set_aside(cfg: &CompareConfig, method: &str, seed: u64) -> Result<PathBuf> {
    let tag = match cfg.reward_used(method, seed)? {
        RewardUsed::Missing => anyhow::bail!("{method} seed {seed} has no result to set aside"),
        // The digest comes from a file: into a file name only as the hex it should be.
        RewardUsed::Recorded(d)
            if !d.is_empty() && d.len() <= 16 && d.bytes().all(|b| b.is_ascii_hexdigit()) =>
        {
            d
        }
        RewardUsed::Recorded(_) => "other".into(),
        RewardUsed::Unrecorded => "unrecorded".into(),
    };
    let name = format!("{method}-s{seed}");
    let kept = format!("{name}-{tag}");
    let result = free_path(&cfg.out.join("runs").join("replaced"), &kept, ".json");
    move_into_place(&cfg.run_json(method, seed), &result)?;
    // The transferred policy has no run folder of its own (its policy is GAIL's).
    let folder = cfg.runs_dir.join(&name);
    if method != TRANSFERRED && folder.exists() {
        move_into_place(
            &folder,
            &free_path(&cfg.runs_dir.join("replaced"), &kept, ""),
        )?;
    }
    Ok(result)
}

/// `<dir>/<stem><ext>`, or `<stem>-2<ext>`, `-3`, ... where that is taken: what is
/// kept aside never overwrites what was kept before.
fn free_path(dir: &Path, stem: &str, ext: &str) -> PathBuf {
    (1..)
        .map(|n| {
            let tail = if n == 1 {
                String::new()
            } else {
                format!("-{n}")
            };
            dir.join(format!("{stem}{tail}{ext}"))
        })
        .find(|p| !p.exists())
        .unwrap_or_default()
}

/// Renames `from` to `to`, making `to`'s folder first.
fn move_into_place(from: &Path, to: &Path) -> Result<()> {
    if let Some(dir) = to.parent() {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    std::fs::rename(from, to)
        .with_context(|| format!("moving {} to {}", from.display(), to.display()))
}

/// The reward-learning run of `algo` and `seed` and its members, learned now unless
/// its ensemble and `learn.json` are there.
pub(super) fn ensure_learned(
    cfg: &CompareConfig,
    algo: Algo,
    seed: u64,
    progress: bool,
) -> Result<(PathBuf, usize)> {
    let dir = cfg.learn_run(algo, seed)?;
    let ens = dir.join("reward.ensemble");
    // Another process learning this very reward: wait for it, then use what it made.
    crate::launch::RunLock::wait_free(&dir)?;
    if is_learned(&dir) {
        let e = darl_reward::Ensemble::load(&ens)?;
        // The learner writes its reward config into the provenance: a run made with
        // other settings (e.g. before a default changed) is refused, never reused.
        // Parsed, not compared as text: fields added later take their defaults.
        let want = cfg.reward_config(algo)?;
        if let Some(line) = e
            .provenance()
            .iter()
            .find_map(|l| l.strip_prefix("reward config: "))
        {
            let mut found: darl_learner::RewardConfig = serde_json::from_str(line)
                .with_context(|| format!("{}: reading its reward config", ens.display()))?;
            // Kept snapshots change nothing a single-discriminator method exports
            // (GAIL keeps them for GAIL-E's reward, `derive_gail_e`).
            found.keep_snapshots = want.keep_snapshots;
            anyhow::ensure!(
                found == want,
                "{} was learned with {line}, this comparison asks for {}: move it away or \
                 give the comparison another --learn-dir",
                ens.display(),
                serde_json::to_string(&want)?
            );
        }
        // This comparison's record of the reward it uses (a reward learned for another
        // comparison, or one whose record a relearned reward would replace).
        let learned: serde_json::Value = read(&dir.join("learn.json"))?;
        record_learning(cfg, algo, seed, &with_reward_iterations(&dir, learned))?;
        return Ok((dir, e.len()));
    }
    if algo == Algo::GailE
        && let Some(derived) = derive_gail_e(cfg, seed, &dir, progress)?
    {
        return Ok(derived);
    }
    let topo = crate::learn::topology(
        cfg.task,
        algo,
        cfg.scale.learn_scale(),
        Some(cfg.learn_iterations(algo)?),
        seed,
        cfg.demos.clone(),
        cfg.overrides_for(algo),
    )?;
    let s = afresh_on_stale_checkpoint(
        &dir,
        &format!("learning the {algo} reward, seed {seed}"),
        || crate::learn::run(&topo, &dir, progress, cfg.payloads()),
    )?;
    if cfg.prune {
        prune_run_files(&dir, s.audit_ok)?;
    }
    crate::say!(
        "learned {algo} seed {seed}: {} members, eval true return {:.1} ({:.0} s)",
        s.members,
        s.eval_true_return.unwrap_or(f64::NAN),
        s.seconds
    );
    let learned = with_reward_iterations(&dir, serde_json::to_value(&s)?);
    record_learning(cfg, algo, seed, &learned)?;
    Ok((dir, s.members))
}

/// What a GAIL run keeps of its discriminators for GAIL-E (`darl learn` writes it
/// for a single-discriminator method whose topology has `keep_snapshots`).
const SNAPSHOTS: &str = "snapshots.ensemble";

/// Whether GAIL-E's reward of `seed` comes from GAIL's run of that seed
/// ([`derive_gail_e`]) rather than from a run of its own: where GAIL's run is still
/// to learn (this binary keeps its snapshots), or kept them. A GAIL run learned
/// before runs kept them makes GAIL-E learn on its own, as before.
pub(super) fn gail_e_from_gail(cfg: &CompareConfig, seed: u64) -> Result<bool> {
    let gail = cfg.learn_run(Algo::Gail, seed)?;
    Ok(!is_learned(&gail) || gail.join(SNAPSHOTS).exists())
}

/// GAIL-E's reward of `seed`, made in `dir` from the snapshots of GAIL's run of that
/// seed (learned first if need be) instead of from a run of its own: GAIL-E learns
/// exactly as GAIL does and differs only in what it exports, so the reward is the
/// one its own run would export, to the bit
/// ([`RewardLearner::gail_e_from_snapshots`](darl_learner::RewardLearner::gail_e_from_snapshots)),
/// at no cost. `dir` gets the reward, GAIL's policy and metrics (the same run's) and
/// a `learn.json` with `derived_from`. None where GAIL's run has no snapshots
/// ([`gail_e_from_gail`]).
fn derive_gail_e(
    cfg: &CompareConfig,
    seed: u64,
    dir: &Path,
    progress: bool,
) -> Result<Option<(PathBuf, usize)>> {
    if !gail_e_from_gail(cfg, seed)? {
        return Ok(None);
    }
    let (gail, _) = ensure_learned(cfg, Algo::Gail, seed, progress)?;
    let snaps_path = gail.join(SNAPSHOTS);
    if !snaps_path.exists() {
        // Learned meanwhile by a binary that did not keep them.
        return Ok(None);
    }
    let t0 = std::time::Instant::now();
    // Another process deriving it (waiting on GAIL's run as this one did): use its.
    crate::launch::RunLock::wait_free(dir)?;
    let lock = crate::launch::RunLock::acquire(dir)?;
    if is_learned(dir) {
        drop(lock);
        return ensure_learned(cfg, Algo::GailE, seed, progress).map(Some);
    }
    let snaps = darl_reward::Ensemble::load(&snaps_path)
        .with_context(|| format!("reading {}", snaps_path.display()))?;
    let rc = cfg.reward_config(Algo::GailE)?;
    check_snapshots(&snaps, &snaps_path, &gail, &rc)?;
    let mut provenance = Vec::with_capacity(snaps.provenance().len() + 1);
    for line in snaps.provenance() {
        provenance.push(match line.strip_prefix("reward config: ") {
            Some(_) => format!("reward config: {}", serde_json::to_string(&rc)?),
            None => line.clone(),
        });
    }
    provenance.push(format!(
        "derived from {}: GAIL-E learns as GAIL does, only its export differs",
        snaps_path.display()
    ));
    let ens = darl_learner::RewardLearner::gail_e_from_snapshots(&snaps, &rc, provenance)?;
    clear_folder(dir)?;
    // The same run's policy and course; learning_curve.png where GAIL's has one.
    for name in ["policy.bin", "metrics.jsonl", "learning_curve.png"] {
        let from = gail.join(name);
        if from.exists() || name != "learning_curve.png" {
            copy_into_place(&from, &dir.join(name))?;
        }
    }
    let ens_path = dir.join("reward.ensemble");
    ens.save(&ens_path)
        .with_context(|| format!("writing {}", ens_path.display()))?;
    let mut learned: serde_json::Value = read(&gail.join("learn.json"))?;
    let obj = learned
        .as_object_mut()
        .with_context(|| format!("{}: not a JSON object", gail.join("learn.json").display()))?;
    obj.remove("resumed_from");
    for (k, v) in [
        ("algo", Algo::GailE.name().into()),
        ("ensemble", ens_path.display().to_string().into()),
        ("members", ens.len().into()),
        ("reward_digest", ens.digest()?.into()),
        ("seconds", t0.elapsed().as_secs_f64().into()),
        ("derived_from", gail.display().to_string().into()),
    ] {
        obj.insert(k.into(), v);
    }
    // Last: with it the folder is a finished reward-learning run (`is_learned`).
    crate::write_json(&dir.join("learn.json"), &learned)?;
    crate::say!(
        "gail-e seed {seed}: {} members, the snapshots of GAIL's run {}",
        ens.len(),
        gail.display()
    );
    record_learning(
        cfg,
        Algo::GailE,
        seed,
        &with_reward_iterations(dir, learned),
    )?;
    Ok(Some((dir.to_path_buf(), ens.len())))
}

/// Refuses GAIL's snapshots `snaps` (at `path`) unless they come from the run whose
/// reward is in `gail` (the learner writes both with the same provenance, and
/// `darl learn` deletes both before a run) and were learned with GAIL-E's settings
/// `rc` but for the method.
fn check_snapshots(
    snaps: &darl_reward::Ensemble,
    path: &Path,
    gail: &Path,
    rc: &darl_learner::RewardConfig,
) -> Result<()> {
    let reward = gail.join("reward.ensemble");
    let same_run = darl_reward::Ensemble::load(&reward)
        .with_context(|| format!("reading {}", reward.display()))?
        .provenance()
        == snaps.provenance();
    anyhow::ensure!(
        same_run,
        "{} and {} are of different runs: delete {} to learn GAIL's reward again",
        path.display(),
        reward.display(),
        gail.display()
    );
    let line = snaps
        .provenance()
        .iter()
        .find_map(|l| l.strip_prefix("reward config: "))
        .with_context(|| format!("{}: no reward config in its provenance", path.display()))?;
    let mut found: darl_learner::RewardConfig = serde_json::from_str(line)
        .with_context(|| format!("{}: reading its reward config", path.display()))?;
    (found.algo, found.keep_snapshots) = (rc.algo, rc.keep_snapshots);
    anyhow::ensure!(
        found == *rc,
        "{} was learned with {line}, GAIL-E's reward here asks for {}",
        path.display(),
        serde_json::to_string(rc)?
    );
    Ok(())
}

/// Empties `dir` but for its `run.lock` (held by the caller): what an interrupted
/// run of its own left (checkpoints, recording, logs) is not the derived reward's.
fn clear_folder(dir: &Path) -> Result<()> {
    for e in std::fs::read_dir(dir).with_context(|| format!("listing {}", dir.display()))? {
        let path = e?.path();
        if path.file_name().is_some_and(|n| n == "run.lock") {
            continue;
        }
        let gone = if path.is_dir() {
            std::fs::remove_dir_all(&path)
        } else {
            std::fs::remove_file(&path)
        };
        gone.with_context(|| format!("deleting {}", path.display()))?;
    }
    Ok(())
}

/// Copies `from` to `to` through a temporary file, so that a reader of `to` never
/// sees half a file.
fn copy_into_place(from: &Path, to: &Path) -> Result<()> {
    let tmp = to.with_extension("copy.tmp");
    std::fs::copy(from, &tmp)
        .with_context(|| format!("copying {} to {}", from.display(), tmp.display()))?;
    std::fs::rename(&tmp, to).with_context(|| format!("writing {}", to.display()))
}

/// The reward learner's statistics that a diagnosis reads, one object per iteration
/// of Algorithm 2.
const REWARD_ITERATION_KEYS: [&str; 8] = [
    "iteration",
    "bce",
    "mi",
    "acc_expert",
    "acc_learner",
    "d_expert",
    "d_learner",
    "transition_mse",
];

/// `learned` (a `learn.json`) with `reward_iterations`: per iteration of Algorithm 2,
/// [`REWARD_ITERATION_KEYS`] of the `reward` objects of the run's `metrics.jsonl`, so
/// that the comparison's record keeps the learning's course when `runs/` is lost.
/// Unchanged where the run has no metrics file; a line that does not parse (a run
/// killed mid-write) is left out.
fn with_reward_iterations(dir: &Path, mut learned: serde_json::Value) -> serde_json::Value {
    let Ok(text) = std::fs::read_to_string(dir.join("metrics.jsonl")) else {
        return learned;
    };
    let iterations: Vec<serde_json::Value> = text
        .lines()
        .filter_map(|line| serde_json::from_str::<serde_json::Value>(line).ok())
        .filter_map(|round| {
            let r = round.get("reward").filter(|r| r.is_object())?;
            let picked = REWARD_ITERATION_KEYS
                .iter()
                .map(|k| (k.to_string(), r[*k].clone()))
                .collect();
            Some(serde_json::Value::Object(picked))
        })
        .collect();
    if let Some(obj) = learned.as_object_mut() {
        obj.insert("reward_iterations".into(), iterations.into());
    }
    learned
}

/// The record of a comparison's learned reward: `<out>/learn/<algo>-s<seed>.json`.
pub fn learn_record(cfg: &CompareConfig, algo: Algo, seed: u64) -> PathBuf {
    cfg.out.join("learn").join(format!("{algo}-s{seed}.json"))
}

/// Writes `learned` (a `learn.json`) as the comparison's record of the reward of
/// `algo` and `seed`, keeping a record of another reward aside ([`keep_if_replaced`]).
fn record_learning(
    cfg: &CompareConfig,
    algo: Algo,
    seed: u64,
    learned: &serde_json::Value,
) -> Result<()> {
    let file = learn_record(cfg, algo, seed);
    if let Some(dir) = file.parent() {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    if !keep_if_replaced(&file, learned)? && file.exists() {
        return Ok(());
    }
    crate::write_json(&file, learned)
}

/// Whether two learning records describe the same reward: the same digest, or,
/// for a record made before digests were recorded, the same returns to the bit.
fn same_reward(a: &serde_json::Value, b: &serde_json::Value) -> bool {
    match (a["reward_digest"].as_str(), b["reward_digest"].as_str()) {
        (Some(x), Some(y)) => x == y,
        _ => {
            a["eval_true_return"].as_f64() == b["eval_true_return"].as_f64()
                && a["last_true_return"].as_f64() == b["last_true_return"].as_f64()
        }
    }
}

/// The learning record of the reward that `run` (a transfer run's JSON) used, among
/// the comparison's record of `algo` and `seed` and those kept in `replaced/`: the
/// one of the run's digest, or for a run made before digests were recorded, one
/// made before too (where several were, the current one, else the first kept by
/// name). Without a run, the current record. None where no record fits.
pub fn learn_record_of(
    cfg: &CompareConfig,
    algo: Algo,
    seed: u64,
    run: Option<&serde_json::Value>,
) -> Result<Option<serde_json::Value>> {
    let file = learn_record(cfg, algo, seed);
    let mut records = Vec::new();
    if file.exists() {
        records.push(read::<serde_json::Value>(&file)?);
    }
    let prefix = format!("{algo}-s{seed}-");
    if let Ok(rd) = std::fs::read_dir(file.with_file_name("replaced")) {
        let mut kept: Vec<PathBuf> = rd
            .flatten()
            .map(|e| e.path())
            .filter(|p| {
                p.file_name()
                    .and_then(|n| n.to_str())
                    .is_some_and(|n| n.starts_with(&prefix) && n.ends_with(".json"))
            })
            .collect();
        kept.sort();
        for p in kept {
            records.push(read(&p)?);
        }
    }
    let Some(run) = run else {
        return Ok(records.into_iter().next());
    };
    let want = run["reward_digest"].as_str();
    Ok(records
        .into_iter()
        .find(|r| r["reward_digest"].as_str() == want))
}

/// Moves the committed record `file` of a reward-learning run to `replaced/` beside
/// it when it describes another reward than `new` (the rewards themselves are not
/// committed: a fresh checkout learns them again, and on another CPU the same seed
/// learns another reward), so that the transfer runs made on the old one keep the
/// record of what they used; returns whether it did.
fn keep_if_replaced(file: &Path, new: &serde_json::Value) -> Result<bool> {
    let Ok(text) = std::fs::read_to_string(file) else {
        return Ok(false);
    };
    let old: serde_json::Value =
        serde_json::from_str(&text).with_context(|| format!("reading {}", file.display()))?;
    if same_reward(&old, new) {
        return Ok(false);
    }
    let (Some(dir), Some(stem)) = (file.parent(), file.file_stem()) else {
        return Ok(false);
    };
    // Named by the old record's commit; never over an earlier kept record (the same
    // commit can have learned on two CPUs).
    let commit = old["commit"].as_str().unwrap_or("unknown");
    let stem = stem.to_string_lossy();
    let kept = free_path(&dir.join("replaced"), &format!("{stem}-{commit}"), ".json");
    move_into_place(file, &kept)?;
    crate::say!(
        "{} described another reward (eval true return {}, now {}): kept as {}; the \
         transfer runs made before on it used that one",
        file.display(),
        old["eval_true_return"],
        new["eval_true_return"],
        kept.display()
    );
    Ok(true)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_record_keeps_the_reward_learners_statistics_per_iteration() {
        let dir = std::env::temp_dir().join(format!("darl-iterations-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).expect("dir");
        let learned = serde_json::json!({"reward_digest": "0badcafe"});
        // No metrics file: the record as it was.
        assert_eq!(with_reward_iterations(&dir, learned.clone()), learned);
        // Rounds without a reward update, one with, a torn last line.
        std::fs::write(
            dir.join("metrics.jsonl"),
            "{\"iteration\":1,\"reward\":null}\n\
             {\"iteration\":5,\"reward\":{\"iteration\":1,\"bce\":1.25,\"mi\":-0.5,\
             \"acc_expert\":0.9,\"acc_learner\":1.0,\"d_expert\":0.75,\"d_learner\":0.25,\
             \"transition_mse\":null,\"members\":1}}\n{\"iteration\":6,\"rew",
        )
        .expect("metrics");
        let r = with_reward_iterations(&dir, learned);
        assert_eq!(r["reward_digest"], "0badcafe");
        assert_eq!(
            r["reward_iterations"],
            serde_json::json!([{"iteration": 1, "bce": 1.25, "mi": -0.5, "acc_expert": 0.9,
                "acc_learner": 1.0, "d_expert": 0.75, "d_learner": 0.25,
                "transition_mse": null}])
        );
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn a_record_of_another_reward_is_kept_aside_and_found_for_the_runs_made_on_it() {
        let dir = std::env::temp_dir().join(format!("darl-replaced-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let cfg = CompareConfig {
            algos: vec![Algo::Gail],
            transfer_rounds: 100,
            ..CompareConfig::hopper_gravity_for_test(&dir)
        };
        let file = learn_record(&cfg, Algo::Gail, 0);
        let new = serde_json::json!({
            "eval_true_return": 589.75, "last_true_return": 527.5,
            "reward_digest": "0badcafe", "commit": "new"
        });
        // Same digest, or no digest and the same returns to the bit: the same reward,
        // and the record stays as it is.
        let same = serde_json::json!({"reward_digest": "0badcafe", "commit": "old"});
        std::fs::create_dir_all(file.parent().expect("dir")).expect("dir");
        std::fs::write(&file, same.to_string()).expect("write");
        record_learning(&cfg, Algo::Gail, 0, &new).expect("same");
        assert_eq!(read::<serde_json::Value>(&file).expect("record"), same);
        let old_same = serde_json::json!({"eval_true_return": 589.75, "last_true_return": 527.5});
        assert!(same_reward(&old_same, &new));
        // Other returns (a reward learned on another CPU): moved aside, named by its
        // commit, and the new record written.
        let old = serde_json::json!({
            "eval_true_return": 706.2, "last_true_return": 527.5, "commit": "77919c9"
        });
        std::fs::write(&file, old.to_string()).expect("write");
        record_learning(&cfg, Algo::Gail, 0, &new).expect("moved");
        let kept = file.with_file_name("replaced/gail-s0-77919c9.json");
        assert_eq!(read::<serde_json::Value>(&kept).expect("kept"), old);
        assert_eq!(read::<serde_json::Value>(&file).expect("record"), new);
        // A run made before digests were recorded used the old reward; one with a
        // digest, the reward of that digest; a report with no run takes the current.
        let find = |run: Option<serde_json::Value>| {
            learn_record_of(&cfg, Algo::Gail, 0, run.as_ref()).expect("records")
        };
        assert_eq!(
            find(Some(serde_json::json!({"final_return": 1.0}))),
            Some(old)
        );
        assert_eq!(
            find(Some(serde_json::json!({"reward_digest": "0badcafe"}))),
            Some(new.clone())
        );
        assert_eq!(
            find(Some(serde_json::json!({"reward_digest": "12345678"}))),
            None
        );
        assert_eq!(find(None), Some(new.clone()));
        // Replaced again by a reward of the same commit: the first kept record stays.
        let other = serde_json::json!({"eval_true_return": 1.5, "commit": "77919c9"});
        std::fs::write(&file, other.to_string()).expect("write");
        record_learning(&cfg, Algo::Gail, 0, &new).expect("moved");
        assert_eq!(
            read::<serde_json::Value>(&kept).expect("kept")["eval_true_return"],
            706.2
        );
        assert_eq!(
            read::<serde_json::Value>(&file.with_file_name("replaced/gail-s0-77919c9-2.json"))
                .expect("kept too"),
            other
        );
        std::fs::remove_dir_all(&dir).expect("clean up");
    }
}
