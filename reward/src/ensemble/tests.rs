use super::*;
use crate::ParamVector;
use crate::discriminator::TILE_ROWS;
use crate::training_reward;
use crate::{Anchors, LearnerData, MeanOutput, NormSpace};
use darl_protocol::CodecError;
use darl_protocol::{FileKind, write_file};
use std::path::PathBuf;

/// A plain member with `logit = w · s_0 + b` on 1-wide states and actions.
fn linear_member(w: f32, b: f32, d_expert: f32, d_learner: f32, it: u32) -> Member {
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    let mut d = Discriminator::new(1, 1, &DiscriminatorConfig::plain(&[]), &mut rng).expect("ok");
    // Head layout: W [2, 1] (state weight, action weight), then the bias.
    d.set_params_flat(&[w, 0.0, b]).expect("3 params");
    Member::new(d, d_expert, d_learner, it).expect("valid")
}

fn unit_norm() -> RunningNorm {
    RunningNorm::from_stats(vec![0.0], vec![1.0], 1.0)
}

fn hand_ensemble(c: f32) -> Ensemble {
    let l3 = 3f32.ln();
    let members = vec![
        linear_member(1.0, 0.0, 0.75, 0.25, 0),
        linear_member(1.0, -l3, 0.5, 0.1, 1),
        // Degenerate: D_expert = D_learner.
        linear_member(1.0, 0.0, 0.6, 0.6, 2),
    ];
    Ensemble::new(
        "toy",
        "darl",
        unit_norm(),
        members,
        RewardForm::Normalized {
            c,
            space: NormSpace::Probability,
            learner: LearnerData::Batch,
        },
    )
    .expect("valid")
}

/// Two linear members with every anchor measured (means given by hand).
fn anchored_ensemble(form: RewardForm) -> Result<Ensemble, RewardError> {
    let mo = |prob, logit| MeanOutput { prob, logit };
    let members = vec![
        linear_member(1.0, 0.0, 0.75, 0.25, 0).with_anchors(Anchors {
            expert: mo(0.75, 2.0),
            batch: mo(0.25, -2.0),
            buffer: mo(0.1, -3.0),
        })?,
        linear_member(1.0, -(3f32.ln()), 0.5, 0.1, 1).with_anchors(Anchors {
            expert: mo(0.5, 1.0),
            batch: mo(0.1, -3.0),
            buffer: mo(0.05, -4.0),
        })?,
    ];
    Ensemble::new("toy", "darl", unit_norm(), members, form)
}

#[test]
fn logit_space_and_buffer_anchors_match_hand_computed_eq_8_to_11() {
    let obs = [0.0, -2.0];
    let act = [0.0, 0.0];
    let check = |form: RewardForm, floor: f32, want_pm: [[f32; 2]; 2], want: [f32; 2]| {
        let e = anchored_ensemble(form).expect("valid");
        assert!((e.floor().expect("normalized") - floor).abs() < 1e-7);
        let (mut r, mut pm) = ([0.0; 2], [0.0; 4]);
        e.evaluate(
            &obs,
            &act,
            &mut r,
            Some(&mut pm),
            &mut EnsembleScratch::default(),
        )
        .expect("shapes");
        for (row, w) in pm.chunks(2).zip(&want_pm) {
            for (g, w) in row.iter().zip(w) {
                assert!((g - w).abs() < 1e-6, "{form}: {pm:?} vs {want_pm:?}");
            }
        }
        for (g, w) in r.iter().zip(&want) {
            assert!((g - w).abs() < 1e-5, "{form}: {r:?} vs {want:?}");
        }
    };
    // Logit space: anchors (−2, 2) and (−3, 1), L^min −3, L^max 2. Row s = 0:
    // logits (0, −ln 3) → D̃ (0.5, 0.475) → σ(−0.5), σ(−0.623). Row s = −2: both
    // below their learner anchor → the floor σ(−3).
    let floor_logit = 0.047_425_87;
    check(
        RewardForm::normalized(NormSpace::Logit, LearnerData::Batch),
        floor_logit,
        [[0.377_540_67, 0.349_039_16], [floor_logit, floor_logit]],
        [0.451_440_85, 0.048_587_35],
    );
    // Probability space on buffer anchors (0.1, 0.75) and (0.05, 0.5): D^min 0.05.
    // Row s = 0: D (0.5, 0.25) → (0.480769, 0.361111). Row s = −2: D (0.1192,
    // 0.0432) → (0.070680, floor 0.05).
    check(
        RewardForm::normalized(NormSpace::Probability, LearnerData::Buffer),
        0.05,
        [[0.480_769_23, 0.361_111_1], [0.070_680_07, 0.05]],
        [0.546_349_5, 0.062_237_21],
    );
    // The paper's form reads the plain D_learner_i and ignores the anchors.
    let paper = anchored_ensemble(RewardForm::darl()).expect("valid");
    assert_eq!(
        (paper.d_min(), paper.d_max(), paper.floor()),
        (0.1, 0.75, Some(0.1))
    );
}

#[test]
fn a_form_needing_anchors_is_refused_without_them_and_reform_keeps_members() {
    let logit = RewardForm::normalized(NormSpace::Logit, LearnerData::Batch);
    let err = Ensemble::new(
        "toy",
        "darl",
        unit_norm(),
        vec![linear_member(1.0, 0.0, 0.75, 0.25, 0)],
        logit,
    )
    .expect_err("no anchors");
    assert!(err.to_string().contains("no logit-space anchors"), "{err}");
    let e = anchored_ensemble(RewardForm::darl()).expect("valid");
    let r = e.with_form(logit).expect("anchors there");
    assert_eq!((r.members(), r.form()), (e.members(), logit));
    assert!(r.provenance().last().expect("line").contains("logit space"));
    // Anchors that contradict D_expert / D_learner are refused.
    let bad = linear_member(1.0, 0.0, 0.75, 0.25, 0).with_anchors(Anchors {
        expert: MeanOutput {
            prob: 0.7,
            logit: 1.0,
        },
        batch: MeanOutput {
            prob: 0.25,
            logit: -1.0,
        },
        buffer: MeanOutput {
            prob: 0.2,
            logit: -1.5,
        },
    });
    assert!(bad.is_err());
}

#[test]
fn reward_matches_hand_computed_eq_8_to_11() {
    let e = hand_ensemble(0.5);
    assert_eq!((e.d_min(), e.d_max()), (0.1, 0.75));
    let l3 = 3f32.ln();
    // s_0 = −ln 3, 0, ln 3, ln 9; the action is ignored by these members.
    let obs = [-l3, 0.0, l3, 9f32.ln()];
    let act = [0.3, -0.7, 0.1, 0.9];
    let mut r = [0.0; 4];
    let mut pm = [0.0; 12];
    e.evaluate(
        &obs,
        &act,
        &mut r,
        Some(&mut pm),
        &mut EnsembleScratch::default(),
    )
    .expect("shapes");
    // D^min = 0.1, D^max = 0.75, span 0.65; the degenerate member sits at
    // D̃ = 0.5 → 0.1 + 0.325 = 0.425.
    // Row 0: D = (0.25, 0.1, ·) → D̃ = (0, 0, ½) → (0.1, 0.1, 0.425), mean 0.208333.
    // Row 1: D = (0.5, 0.25, ·) → D̃ = (½, 0.375, ½) → (0.425, 0.34375, 0.425).
    // Row 2: D = (0.75, 0.5, ·) → D̃ = (1, 1, ½) → (0.75, 0.75, 0.425) → clip c:
    //        (0.5, 0.5, 0.425), mean 0.475. Row 3: D = (0.9, 0.75) clips to D̃ = 1 too.
    let want_pm = [
        [0.1, 0.1, 0.425],
        [0.425, 0.34375, 0.425],
        [0.5, 0.5, 0.425],
        [0.5, 0.5, 0.425],
    ];
    for (row, want) in pm.chunks(3).zip(&want_pm) {
        for (g, w) in row.iter().zip(want) {
            assert!((g - w).abs() < 1e-6, "{row:?} vs {want:?}");
        }
    }
    // −ln(1 − 0.208333), −ln(1 − 0.397917), −ln(1 − 0.475).
    let want = [0.233_614_85, 0.507_359_4, 0.644_357, 0.644_357];
    for (g, w) in r.iter().zip(&want) {
        assert!((g - w).abs() < 1e-5, "{r:?} vs {want:?}");
    }
    // Without the clip (c = 1) row 2 averages (0.75, 0.75, 0.425) = 0.641667.
    let mut r1 = [0.0; 4];
    hand_ensemble(1.0)
        .rewards(&obs, &act, &mut r1)
        .expect("shapes");
    assert!((r1[2] - 1.026_291_6).abs() < 1e-5, "{r1:?}");
    assert!((r1[0] - r[0]).abs() < 1e-6, "rows under c are unchanged");
}

#[test]
fn degenerate_members_give_finite_constant_rewards() {
    let only = Ensemble::new(
        "toy",
        "darl",
        unit_norm(),
        vec![linear_member(3.0, 0.5, 0.6, 0.6, 0)],
        RewardForm::darl(),
    )
    .expect("valid");
    assert!(only.members()[0].is_degenerate());
    let obs = [-100.0, -1.0, 0.0, 2.0, 100.0];
    let mut r = [0.0; 5];
    only.rewards(&obs, &[0.0; 5], &mut r).expect("shapes");
    // D^min = D^max = 0.6 → D^norm = 0.6 → clipped to 0.5 → ln 2 everywhere.
    for v in r {
        assert!((v - 2f32.ln()).abs() < 1e-6, "{r:?}");
    }
    let mut gap = linear_member(3.0, 0.5, 0.6, 0.6 - 0.5 * DEGENERATE_GAP, 0);
    gap.d_learner = 0.6 - 0.5 * DEGENERATE_GAP;
    assert!(gap.is_degenerate(), "below the gap counts as degenerate");
}

#[test]
fn mean_probability_and_logit_forms() {
    let one = |form| {
        Ensemble::new(
            "toy",
            "gail",
            unit_norm(),
            vec![linear_member(10.0, 0.0, 0.7, 0.3, 0)],
            form,
        )
        .expect("valid")
    };
    // Logits 10 · s_0 = −30, 0, ln 3, 50 (the normalizer clips states at ±10).
    let obs = [-3.0, 0.0, 0.1 * 3f32.ln(), 5.0];
    let mut r = [0.0; 4];
    one(RewardForm::MeanProbability)
        .rewards(&obs, &[0.0; 4], &mut r)
        .expect("ok");
    // A single member gives GAIL's −log(1 − D) = softplus(logit), finite at D ≈ 1.
    for (g, &s) in r.iter().zip(&obs) {
        let want = training_reward(10.0 * s);
        assert!((g - want).abs() < 1e-5 * (1.0 + want), "{r:?}");
    }
    assert!((r[3] - 50.0).abs() < 1e-3 && r[0] < 1e-12);
    one(RewardForm::MeanLogit)
        .rewards(&obs, &[0.0; 4], &mut r)
        .expect("ok");
    for (g, &s) in r.iter().zip(&obs) {
        assert!((g - 10.0 * s).abs() < 1e-5, "{r:?}");
    }
}

#[test]
fn tiled_batches_match_row_by_row_evaluation() {
    let e = Ensemble::synth("hopper", 11, 3, 3, 9).expect("valid");
    let n = 2 * TILE_ROWS + 37;
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let obs: Vec<f32> = (0..n * 11).map(|_| rng.random_range(-2.0..2.0)).collect();
    let act: Vec<f32> = (0..n * 3).map(|_| rng.random_range(-1.0..1.0)).collect();
    let mut all = vec![0.0; n];
    let mut s = EnsembleScratch::default();
    e.rewards_with(&obs, &act, &mut all, &mut s)
        .expect("shapes");
    let mut probs = vec![0.0; n * 3];
    e.member_probabilities(&obs, &act, &mut probs, &mut s)
        .expect("shapes");
    for i in (0..n).step_by(41) {
        let mut one = [0.0];
        e.rewards_with(
            &obs[i * 11..(i + 1) * 11],
            &act[i * 3..(i + 1) * 3],
            &mut one,
            &mut s,
        )
        .expect("shapes");
        assert!(
            (one[0] - all[i]).abs() < 1e-5,
            "row {i}: {} vs {}",
            one[0],
            all[i]
        );
    }
    assert!(
        all.iter()
            .all(|r| r.is_finite() && *r >= 0.0 && *r <= 2f32.ln() + 1e-6)
    );
    assert!(probs.iter().all(|p| (0.0..=1.0).contains(p)));
    assert!(
        e.rewards(&obs[..10], &act[..3], &mut [0.0]).is_err(),
        "short obs refused"
    );
}

fn temp(name: &str) -> PathBuf {
    std::env::temp_dir().join(format!(
        "darl-reward-{}-{name}.ensemble",
        std::process::id()
    ))
}

#[test]
fn save_load_round_trip_is_bit_identical_and_bad_files_are_refused() {
    let e = Ensemble::synth("hopper", 11, 3, 4, 3).expect("valid");
    let path = temp("roundtrip");
    e.save(&path).expect("write");
    let back = Ensemble::load_for(&path, "hopper", 11, 3).expect("same task");
    assert_eq!(back, e);
    let n = 300;
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    let obs: Vec<f32> = (0..n * 11).map(|_| rng.random_range(-3.0..3.0)).collect();
    let act: Vec<f32> = (0..n * 3).map(|_| rng.random_range(-1.0..1.0)).collect();
    let (mut a, mut b) = (vec![0.0; n], vec![0.0; n]);
    e.rewards(&obs, &act, &mut a).expect("ok");
    back.rewards(&obs, &act, &mut b).expect("ok");
    assert!(a.iter().zip(&b).all(|(x, y)| x.to_bits() == y.to_bits()));
    assert_eq!(back.summary().members, 4);
    assert_eq!(back.summary().iterations, vec![0, 1, 2, 3]);

    let err = Ensemble::load_for(&path, "walker2d", 11, 3).expect_err("other task");
    assert!(matches!(err, RewardError::WrongTask { .. }), "{err}");
    let msg = err.to_string();
    assert!(
        msg.contains("'hopper'") && msg.contains("'walker2d'"),
        "{msg}"
    );
    let err = Ensemble::load_for(&path, "hopper", 17, 6).expect_err("other dims");
    assert!(
        matches!(err, RewardError::WrongDims { found_obs: 11, .. }),
        "{err}"
    );

    let bytes = std::fs::read(&path).expect("read");
    let cut = temp("truncated");
    std::fs::write(&cut, &bytes[..bytes.len() - 17]).expect("write");
    let err = Ensemble::load(&cut).expect_err("truncated");
    assert!(
        matches!(err, RewardError::Codec(CodecError::Checksum { .. })),
        "{err}"
    );
    std::fs::write(&cut, &bytes[..10]).expect("write");
    assert!(matches!(
        Ensemble::load(&cut),
        Err(RewardError::Codec(CodecError::BadHeader { .. }))
    ));

    // A well-formed file whose contents disagree (member dims ≠ ensemble dims).
    let mut forged = e.clone();
    forged.act_dim = 4;
    write_file(&cut, FileKind::Ensemble, &forged).expect("write");
    let err = Ensemble::load(&cut).expect_err("inconsistent");
    assert!(matches!(err, RewardError::Invalid { .. }), "{err}");
    let mut forged = e.clone();
    forged.members.clear();
    write_file(&cut, FileKind::Ensemble, &forged).expect("write");
    assert!(matches!(
        Ensemble::load(&cut),
        Err(RewardError::Invalid { .. })
    ));
    for p in [&path, &cut] {
        std::fs::remove_file(p).expect("cleanup");
    }
}

#[test]
fn construction_refuses_bad_members() {
    let m = linear_member(1.0, 0.0, 0.7, 0.3, 0);
    assert!(Ensemble::new("toy", "darl", unit_norm(), vec![], RewardForm::darl()).is_err());
    assert!(
        Ensemble::new(
            "toy",
            "darl",
            RunningNorm::new(2),
            vec![m.clone()],
            RewardForm::darl()
        )
        .is_err()
    );
    assert!(
        Ensemble::new(
            "toy",
            "darl",
            unit_norm(),
            vec![m.clone()],
            RewardForm::Normalized {
                c: 0.0,
                space: NormSpace::Probability,
                learner: LearnerData::Batch,
            }
        )
        .is_err()
    );
    assert!(Member::new(m.disc.clone(), 1.5, 0.2, 0).is_err());
    assert!(Member::new(m.disc.clone(), f32::NAN, 0.2, 0).is_err());
    assert!(Ensemble::synth("toy", 0, 3, 2, 0).is_err());
}

#[test]
fn member_columns_equal_the_row_major_logits_and_refuse_bad_calls() {
    let e = Ensemble::synth("hopper", 11, 3, 4, 3).expect("synth");
    let n = 1030; // two tiles
    let obs: Vec<f32> = (0..n * 11).map(|i| (i as f32 * 0.37).sin() * 3.0).collect();
    let act: Vec<f32> = (0..n * 3).map(|i| (i as f32 * 0.11).cos() * 1.5).collect();
    let mut sc = EnsembleScratch::default();
    let mut rows = vec![0.0; n * 4];
    e.member_logits(&obs, &act, 0..4, &mut rows, &mut sc)
        .expect("logits");
    let mut inputs = MemberInputs::default();
    e.prepare(&obs, &act, &mut inputs).expect("prepare");
    assert_eq!(inputs.rows(), n);
    let mut col = vec![0.0; n];
    for j in 0..4 {
        e.member_logit_column(j, &inputs, &mut col, &mut sc, Some(0))
            .expect("column");
        let want: Vec<f32> = rows.chunks_exact(4).map(|r| r[j]).collect();
        assert_eq!(col, want, "member {j}");
    }
    assert!(
        e.member_logit_column(4, &inputs, &mut col, &mut sc, None)
            .is_err()
    );
    assert!(
        e.member_logit_column(0, &inputs, &mut col, &mut sc, Some(4))
            .is_err()
    );
    assert!(
        e.member_logit_column(0, &inputs, &mut col[1..], &mut sc, None)
            .is_err()
    );
    let other = Ensemble::synth("walker2d", 17, 6, 1, 3).expect("synth");
    let mut wrong = MemberInputs::default();
    other
        .prepare(&vec![0.0; 10 * 17], &[0.0; 60], &mut wrong)
        .expect("prepare");
    assert!(
        e.member_logit_column(0, &wrong, &mut col[..10], &mut sc, None)
            .is_err()
    );
    assert!(e.prepare(&obs[1..], &act, &mut inputs).is_err());
}

#[test]
fn flops_per_pair_counts_every_layer_of_every_member() {
    // Hopper DARL member: E_s 11-128-128-32, E_a 3-128-128-8, D 40-128-128-1.
    let macs = (11 * 128 + 128 * 128 + 128 * 32)
        + (3 * 128 + 128 * 128 + 128 * 8)
        + (40 * 128 + 128 * 128 + 128);
    let e = Ensemble::synth("hopper", 11, 3, 3, 1).expect("synth");
    assert_eq!(e.flops_per_pair(), 3 * 2 * macs);
}

#[test]
fn digest_names_the_reward_not_its_provenance() {
    let e = hand_ensemble(0.5);
    let d = e.digest().expect("digest");
    assert_eq!(d.len(), 8);
    let relabelled = hand_ensemble(0.5).with_provenance(vec!["command: another pid".into()]);
    assert_eq!(relabelled.digest().expect("digest"), d);
    // Any parameter of any member changes it, and so does the form.
    let mut members = hand_ensemble(0.5).members().to_vec();
    members[1] = linear_member(1.0, -(3f32.ln()) + 1e-6, 0.5, 0.1, 1);
    let nudged = Ensemble::new("toy", "darl", unit_norm(), members, e.form()).expect("valid");
    assert_ne!(nudged.digest().expect("digest"), d);
    assert_ne!(hand_ensemble(0.4).digest().expect("digest"), d);
}

#[test]
fn members_see_normalized_states_and_clamped_actions() {
    // logit = s' + a', s' = (s - 1) / √4 by the ensemble's normalizer, a' = clamp(a, ±1).
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    let mut d = Discriminator::new(1, 1, &DiscriminatorConfig::plain(&[]), &mut rng).expect("ok");
    d.set_params_flat(&[1.0, 1.0, 0.0]).expect("3 params");
    let m = Member::new(d, 0.75, 0.25, 0).expect("valid");
    let norm = RunningNorm::from_stats(vec![1.0], vec![4.0], 1.0);
    let e = Ensemble::new("toy", "darl", norm, vec![m], RewardForm::darl()).expect("valid");
    let mut sc = EnsembleScratch::default();
    let mut logits = vec![0.0; 3];
    e.member_logits(
        &[3.0, 1.0, -1.0],
        &[0.0, 2.0, -0.5],
        0..1,
        &mut logits,
        &mut sc,
    )
    .expect("logits");
    let want = [1.0, 1.0, -1.5];
    for (got, want) in logits.iter().zip(want) {
        assert!((got - want).abs() < 1e-6, "{logits:?} vs {want:?}");
    }
}
