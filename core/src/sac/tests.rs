//! Numeric tests of the fused update: an independent f64 implementation of the losses, finite
//! differences, the unbatched cross-check, determinism, save/load and the non-finite guard.

use candle_core::Tensor;
use rand::{Rng as _, SeedableRng};

use super::*;
use crate::Error;
use crate::rng::Rng;

const B: usize = 4;

fn tiny_cfg() -> SacConfig {
    SacConfig { pol_hidden: 4, critic_hidden: 8, batch_size: B, ..SacConfig::paper() }
}

fn coop_shape() -> TeamShape {
    TeamShape {
        n_agents: 3,
        obs_dim: 3,
        state_dim: 5,
        n_actions: 3,
        team_agents: vec![0, 1],
        n_heads: 2,
        intrinsic: true,
    }
}

fn adv_shape() -> TeamShape {
    TeamShape { team_agents: vec![2], n_heads: 1, intrinsic: false, ..coop_shape() }
}

fn teams(cfg: &SacConfig, seed: u64) -> (Team, Team) {
    let mut rng = Rng::seed_from_u64(seed);
    let coop = Team::new(cfg, &coop_shape(), &mut rng).unwrap();
    let adv = Team::new(cfg, &adv_shape(), &mut rng).unwrap();
    (coop, adv)
}

fn random_batch(seed: u64) -> Batch {
    let sh = coop_shape();
    let mut rng = Rng::seed_from_u64(seed);
    let mut f = |n: usize, scale: f32| (0..n).map(|_| rng.random_range(-scale..scale)).collect::<Vec<f32>>();
    let (n, o, s) = (sh.n_agents, sh.obs_dim, sh.state_dim);
    let mut batch = Batch {
        batch_size: B,
        state: f(B * s, 1.0),
        next_state: f(B * s, 1.0),
        obs: f(n * B * o, 1.0),
        next_obs: f(n * B * o, 1.0),
        actions: vec![],
        reward: f(B, 3.0),
        intr_reward: f(sh.n_heads * 2 * B, 1.5),
        done: vec![0.0, 1.0, 0.0, 0.0],
        next_pos: vec![[0, 0]; n * B],
        env: vec![0; B],
    };
    let mut rng = Rng::seed_from_u64(seed + 1);
    batch.actions = (0..n * B).map(|_| rng.random_range(0..sh.n_actions as u32)).collect();
    batch
}

fn v64(t: &Tensor) -> Vec<f64> {
    t.flatten_all().unwrap().to_vec1::<f32>().unwrap().into_iter().map(f64::from).collect()
}

/// A policy's weights in f64, indexed by hand.
struct P64 {
    tw: Vec<f64>,
    tb: Vec<f64>,
    hw: Vec<f64>,
    hb: Vec<f64>,
    ow: Vec<f64>,
    ob: Vec<f64>,
}

fn p64(p: &PolicyNet) -> P64 {
    P64 {
        tw: v64(p.trunk.weight.as_tensor()),
        tb: v64(p.trunk.bias.as_tensor()),
        hw: v64(p.hidden.weight.as_tensor()),
        hb: v64(p.hidden.bias.as_tensor()),
        ow: v64(p.out.weight.as_tensor()),
        ob: v64(p.out.bias.as_tensor()),
    }
}

/// Logits of agent `t`, head `h`, written as loops: `relu(x W + b)` layer by layer.
fn logits64(p: &P64, sh: &TeamShape, ph: usize, t: usize, h: usize, x: &[f64]) -> Vec<f64> {
    let (o, w, hn, a) = (sh.obs_dim, 4 * ph, sh.n_heads, sh.n_actions);
    let trunk: Vec<f64> = (0..w)
        .map(|j| (p.tb[t * w + j] + (0..o).map(|i| x[i] * p.tw[(t * o + i) * w + j]).sum::<f64>()).max(0.0))
        .collect();
    let hid: Vec<f64> = (0..ph)
        .map(|j| {
            let col = h * ph + j;
            let z = p.hb[t * hn * ph + col] + (0..w).map(|i| trunk[i] * p.hw[(t * w + i) * hn * ph + col]).sum::<f64>();
            z.max(0.0)
        })
        .collect();
    let g = t * hn + h;
    (0..a).map(|j| p.ob[g * a + j] + (0..ph).map(|i| hid[i] * p.ow[(g * ph + i) * a + j]).sum::<f64>()).collect()
}

fn log_softmax64(z: &[f64]) -> Vec<f64> {
    let m = z.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let lse = m + z.iter().map(|v| (v - m).exp()).sum::<f64>().ln();
    z.iter().map(|v| v - lse).collect()
}

fn sample64(p: &[f64], u: f32) -> u32 {
    let p32: Vec<f32> = p.iter().map(|&x| x as f32).collect();
    categorical::sample_categorical(&p32, u)
}

/// A critic's weights in f64.
struct Q64 {
    ew: Vec<f64>,
    eb: Vec<f64>,
    ws: Vec<f64>,
    wo: Vec<f64>,
    b1: Vec<f64>,
    w2: Vec<f64>,
    b2: Vec<f64>,
}

fn q64(q: &Critic) -> Q64 {
    Q64 {
        ew: v64(q.encoder_w.as_tensor()),
        eb: v64(q.encoder_b.as_tensor()),
        ws: v64(q.fc1_state.as_tensor()),
        wo: v64(q.fc1_others.as_tensor()),
        b1: v64(q.fc1_b.as_tensor()),
        w2: v64(q.fc2.weight.as_tensor()),
        b2: v64(q.fc2.bias.as_tensor()),
    }
}

/// Q-values of net `net` from a state row and the others' one-hot row, as loops.
fn qvalues64(q: &Q64, sh: &TeamShape, c: usize, net: usize, state: &[f64], others: &[f64]) -> Vec<f64> {
    let (s, d, a, nn) = (sh.state_dim, sh.others_dim(), sh.n_actions, sh.n_nets());
    let enc: Vec<f64> =
        (0..c).map(|j| (q.eb[j] + (0..s).map(|i| state[i] * q.ew[i * c + j]).sum::<f64>()).max(0.0)).collect();
    let hid: Vec<f64> = (0..c)
        .map(|j| {
            let z = q.b1[net * c + j]
                + (0..d).map(|i| others[i] * q.wo[(net * d + i) * c + j]).sum::<f64>()
                + (0..c).map(|i| enc[i] * q.ws[i * nn * c + net * c + j]).sum::<f64>();
            z.max(0.0)
        })
        .collect();
    (0..a).map(|j| q.b2[net * a + j] + (0..c).map(|i| hid[i] * q.w2[(net * c + i) * a + j]).sum::<f64>()).collect()
}

fn onehot64(sh: &TeamShape, joint: &[u32], i: usize) -> Vec<f64> {
    let mut v = vec![0.0; sh.others_dim()];
    for (p, j) in (0..sh.n_agents).filter(|&j| j != i).enumerate() {
        v[p * sh.n_actions + joint[j] as usize] = 1.0;
    }
    v
}

fn row(x: &[f32], agent: usize, bb: usize, o: usize) -> Vec<f64> {
    x[(agent * B + bb) * o..][..o].iter().map(|&v| f64::from(v)).collect()
}

/// The coop team's losses by the formulas of SPEC 4.3/4.4 (exact expectation), in f64 loops.
/// `qf_post` is the critic after its step, which the policy loss uses.
#[allow(clippy::too_many_arguments)]
fn reference_losses(
    cfg: &SacConfig,
    pol: &P64,
    pol_t: &P64,
    adv_t: &P64,
    qf: &Q64,
    qf_t: &Q64,
    qf_post: &Q64,
    batch: &Batch,
    draws: &Draws,
    beta: f64,
) -> (f64, f64, f64) {
    let (sh, ash) = (coop_shape(), adv_shape());
    let (ph, c, a, o, s) = (cfg.pol_hidden, cfg.critic_hidden, sh.n_actions, sh.obs_dim, sh.state_dim);
    let (hn, tn, alpha) = (sh.n_heads, sh.n_team(), cfg.alpha);
    let (mut qf_loss, mut qf_int_loss, mut policy_loss) = (0.0, 0.0, 0.0);
    for bb in 0..B {
        let st: Vec<f64> = batch.state[bb * s..][..s].iter().map(|&v| f64::from(v)).collect();
        let nst: Vec<f64> = batch.next_state[bb * s..][..s].iter().map(|&v| f64::from(v)).collect();
        let batch_joint: Vec<u32> = (0..3).map(|j| batch.actions[j * B + bb]).collect();
        let adv_p: Vec<f64> = log_softmax64(&logits64(adv_t, &ash, ph, 0, 0, &row(&batch.next_obs, 2, bb, o)))
            .iter()
            .map(|l| l.exp())
            .collect();
        let adv_next = sample64(&adv_p, draws.next_other[bb]);
        for h in 0..hn {
            let next_lp: Vec<Vec<f64>> = (0..tn)
                .map(|t| log_softmax64(&logits64(pol_t, &sh, ph, t, h, &row(&batch.next_obs, t, bb, o))))
                .collect();
            let mut next_joint = vec![0, 0, adv_next];
            for t in 0..tn {
                let p: Vec<f64> = next_lp[t].iter().map(|l| l.exp()).collect();
                next_joint[t] = sample64(&p, draws.next_team[(h * tn + t) * B + bb]);
            }
            let lp: Vec<Vec<f64>> =
                (0..tn).map(|t| log_softmax64(&logits64(pol, &sh, ph, t, h, &row(&batch.obs, t, bb, o)))).collect();
            let mut cur_joint = batch_joint.clone();
            for t in 0..tn {
                let p: Vec<f64> = lp[t].iter().map(|l| l.exp()).collect();
                cur_joint[t] = sample64(&p, draws.current[(h * tn + t) * B + bb]);
            }
            for t in 0..tn {
                let mut q_mix = vec![0.0; a];
                for k in 0..2 {
                    let net = (k * hn + h) * tn + t;
                    let qn = qvalues64(qf_t, &sh, c, net, &nst, &onehot64(&sh, &next_joint, t));
                    let v: f64 = (0..a).map(|x| next_lp[t][x].exp() * (qn[x] - alpha * next_lp[t][x])).sum();
                    let (r, g) = if k == 0 {
                        (f64::from(batch.reward[bb]), cfg.gamma_e)
                    } else {
                        (f64::from(batch.intr_reward[(h * tn + t) * B + bb]), cfg.gamma_i)
                    };
                    let y = r + g * (1.0 - f64::from(batch.done[bb])) * v;
                    let q = qvalues64(qf, &sh, c, net, &st, &onehot64(&sh, &batch_joint, t))[batch_joint[t] as usize];
                    let diff = q - y;
                    if k == 0 {
                        qf_loss += diff * diff / B as f64;
                    } else {
                        let ad = diff.abs();
                        qf_int_loss += if ad < 1.0 { 0.5 * ad * ad } else { ad - 0.5 } / B as f64;
                    }
                    let qp = qvalues64(qf_post, &sh, c, net, &st, &onehot64(&sh, &cur_joint, t));
                    let w = if k == 0 { 1.0 } else { beta };
                    for x in 0..a {
                        q_mix[x] += w * qp[x];
                    }
                }
                let z = logits64(pol, &sh, ph, t, h, &row(&batch.obs, t, bb, o));
                let term: f64 = (0..a).map(|x| lp[t][x].exp() * (alpha * lp[t][x] - q_mix[x])).sum();
                let reg = z.iter().map(|v| v * v).sum::<f64>() / (a * B) as f64;
                policy_loss += term / B as f64 + cfg.logit_reg * reg;
            }
        }
    }
    (qf_loss, qf_int_loss, policy_loss)
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * (1.0 + a.abs().max(b.abs()))
}

#[test]
fn losses_match_independent_f64_formulas() {
    let cfg = tiny_cfg();
    let (mut coop, adv) = teams(&cfg, 11);
    let batch = random_batch(5);
    let draws = Draws::new(&coop.shape, 1, B, &mut Rng::seed_from_u64(9));
    let (pol, pol_t, adv_t, qf, qf_t) =
        (p64(&coop.policy), p64(&coop.policy_target), p64(&adv.policy_target), q64(&coop.qf), q64(&coop.qf_target));
    let beta = 0.3;
    let losses = coop.update_with_draws(&batch, Some(OtherTeam { team: &adv, head: 0 }), beta, 0, &draws).unwrap();
    let qf_post = q64(&coop.qf);
    let (qe, qi, pl) = reference_losses(&cfg, &pol, &pol_t, &adv_t, &qf, &qf_t, &qf_post, &batch, &draws, beta);
    assert!(close(losses.qf_loss, qe, 1e-5), "qf_loss {} vs {qe}", losses.qf_loss);
    assert!(close(losses.qf_int_loss, qi, 1e-5), "qf_int_loss {} vs {qi}", losses.qf_int_loss);
    assert!(close(losses.policy_loss, pl, 1e-5), "policy_loss {} vs {pl}", losses.policy_loss);
    assert!(qe > 0.0 && qi > 0.0 && losses.entropy > 0.0);
}

#[test]
fn critic_gradients_match_finite_differences() {
    // The shared-gradient scaling changes backprop on purpose, so the plain gradient is checked.
    let cfg = SacConfig { scale_shared_grads: false, ..tiny_cfg() };
    let (coop, adv) = teams(&cfg, 21);
    let batch = random_batch(6);
    let draws = Draws::new(&coop.shape, 1, B, &mut Rng::seed_from_u64(2));
    let other = Some(OtherTeam { team: &adv, head: 0 });
    let loss = |team: &Team| {
        let (e, i) = team.critic_loss(&batch, other, &draws).unwrap();
        (e + i).unwrap()
    };
    let grads = loss(&coop).backward().unwrap();
    let mut checked = 0;
    for (name, var) in coop.qf.named_vars() {
        let g = v64(grads.get(var.as_tensor()).unwrap());
        let base = var.as_tensor().flatten_all().unwrap().to_vec1::<f32>().unwrap();
        for idx in [0, base.len() / 2, base.len() - 1] {
            let eps = 3e-3f32;
            let eval = |delta: f32| {
                let mut w = base.clone();
                w[idx] += delta;
                var.set(&Tensor::from_vec(w, var.shape(), var.device()).unwrap()).unwrap();
                f64::from(loss(&coop).to_scalar::<f32>().unwrap())
            };
            let fd = (eval(eps) - eval(-eps)) / (2.0 * f64::from(eps));
            var.set(&Tensor::from_vec(base.clone(), var.shape(), var.device()).unwrap()).unwrap();
            assert!((fd - g[idx]).abs() <= 2e-3 + 2e-2 * g[idx].abs(), "{name}[{idx}]: fd {fd} vs backprop {}", g[idx]);
            checked += 1;
        }
    }
    assert_eq!(checked, 21);
}

#[test]
fn fused_update_matches_unbatched_loops() {
    let cfg = tiny_cfg();
    let (mut coop, mut adv) = teams(&cfg, 31);
    let mut u_coop = unbatched::UnbatchedTeam::from_team(&coop).unwrap();
    let mut u_adv = unbatched::UnbatchedTeam::from_team(&adv).unwrap();
    let mut rng = Rng::seed_from_u64(4);
    for it in 0..3 {
        let batch = random_batch(100 + it);
        let d = Draws::new(&coop.shape, 1, B, &mut rng);
        let a = coop.update_with_draws(&batch, Some(OtherTeam { team: &adv, head: 1 }), 0.2, 0, &d).unwrap();
        let b = u_coop.update_with_draws(&batch, Some((&u_adv, 1)), 0.2, &d).unwrap();
        let d = Draws::new(&adv.shape, 2, B, &mut rng);
        let c = adv.update_with_draws(&batch, Some(OtherTeam { team: &coop, head: 1 }), 0.0, 0, &d).unwrap();
        let e = u_adv.update_with_draws(&batch, Some((&u_coop, 1)), 0.0, &d).unwrap();
        for (x, y) in [(a, b), (c, e)] {
            for ((name, p), (_, q)) in x.metrics().iter().zip(y.metrics()) {
                assert!(close(*p, q, 1e-5), "update {it} {name}: fused {p} vs unbatched {q}");
            }
        }
    }
    // Weights after three steps agree too (Adam, clipping and soft updates included).
    let (sh, ph) = (&coop.shape, cfg.pol_hidden);
    for t in 0..sh.n_team() {
        let p = &coop.policy;
        let mut fused: Vec<f32> = p.trunk.weight.as_tensor().get(t).unwrap().flatten_all().unwrap().to_vec1().unwrap();
        for h in 0..sh.n_heads {
            let hw = p.hidden.weight.as_tensor().get(t).unwrap().narrow(1, h * ph, ph).unwrap();
            fused.extend(hw.flatten_all().unwrap().to_vec1::<f32>().unwrap());
            let ow = p.out.weight.as_tensor().get(t * sh.n_heads + h).unwrap();
            fused.extend(ow.flatten_all().unwrap().to_vec1::<f32>().unwrap());
        }
        let loops = u_coop.policy_weights(t).unwrap();
        assert_eq!(fused.len(), loops.len());
        let worst = fused.iter().zip(&loops).map(|(a, b)| (a - b).abs()).fold(0.0f32, f32::max);
        assert!(worst < 1e-5, "agent {t}: weights differ by {worst}");
    }
}

#[test]
fn same_seed_gives_bit_identical_weights() {
    let run = || {
        let cfg = tiny_cfg();
        let (mut coop, adv) = teams(&cfg, 41);
        let mut rng = Rng::seed_from_u64(8);
        for it in 0..2 {
            coop.update(&random_batch(it), Some(OtherTeam { team: &adv, head: 0 }), 0.1, 0, &mut rng).unwrap();
        }
        coop.to_safetensors().unwrap()
    };
    let (a, b) = (run(), run());
    assert_eq!(a, b);
    let (fresh, _) = teams(&tiny_cfg(), 41);
    assert_ne!(a, fresh.to_safetensors().unwrap(), "the updates must change the weights");
}

#[test]
fn save_load_round_trip_and_shape_errors() {
    let cfg = tiny_cfg();
    let (a, _) = teams(&cfg, 51);
    let (mut b, _) = teams(&cfg, 52);
    let bytes = a.to_safetensors().unwrap();
    assert_ne!(bytes, b.to_safetensors().unwrap());
    b.load_safetensors(&bytes).unwrap();
    assert_eq!(bytes, b.to_safetensors().unwrap());

    let wide = SacConfig { critic_hidden: 9, ..cfg };
    let mut c = Team::new(&wide, &coop_shape(), &mut Rng::seed_from_u64(1)).unwrap();
    let before = c.to_safetensors().unwrap();
    let err = c.load_safetensors(&bytes).unwrap_err();
    match &err {
        Error::Weights(msg) => {
            assert!(msg.contains("qf.encoder.weight") && msg.contains("[5, 9]") && msg.contains("[5, 8]"), "{msg}")
        }
        other => panic!("expected Error::Weights, got {other:?}"),
    }
    assert_eq!(before, c.to_safetensors().unwrap(), "a failed load must change nothing");
    assert!(matches!(c.load_safetensors(b"not safetensors"), Err(Error::Weights(_))));
}

#[test]
fn nan_reward_is_reported_and_leaves_weights_unchanged() {
    let cfg = tiny_cfg();
    let (mut coop, adv) = teams(&cfg, 61);
    let before = coop.to_safetensors().unwrap();
    let mut batch = random_batch(7);
    batch.reward[2] = f32::NAN;
    let err =
        coop.update(&batch, Some(OtherTeam { team: &adv, head: 0 }), 0.1, 77, &mut Rng::seed_from_u64(0)).unwrap_err();
    assert!(matches!(&err, Error::NonFinite { what, step: 77, .. } if what == "losses/qf_loss"), "{err:?}");
    assert_eq!(before, coop.to_safetensors().unwrap());

    // A NaN in the current policy's output bias reaches only the policy loss (the critic target
    // uses the target policy): the critic step already taken must be undone. (A NaN observation
    // would not do: candle's relu maps NaN to 0.)
    let bias = coop.policy.out.bias.as_tensor();
    coop.policy.out.bias.set(&(bias.ones_like().unwrap() * f64::NAN).unwrap()).unwrap();
    let before = coop.to_safetensors().unwrap();
    let batch = random_batch(7);
    let err =
        coop.update(&batch, Some(OtherTeam { team: &adv, head: 0 }), 0.1, 0, &mut Rng::seed_from_u64(0)).unwrap_err();
    assert!(matches!(&err, Error::NonFinite { what, .. } if what == "losses/policy_loss"), "{err:?}");
    assert_eq!(before, coop.to_safetensors().unwrap());
}

#[test]
fn acting_is_seeded_and_greedy_takes_the_argmax() {
    let (coop, _) = teams(&tiny_cfg(), 71);
    let obs = [0.1, -0.2, 0.3, 0.5, 0.0, -0.4];
    let probs = coop.probs(&obs, 1).unwrap();
    assert_eq!(probs.len(), 6);
    assert!(probs.chunks(3).all(|p| (p.iter().sum::<f32>() - 1.0).abs() < 1e-5));
    let sample = |seed| {
        let mut rng = Rng::seed_from_u64(seed);
        (0..20).flat_map(|_| coop.act(&obs, 1, false, &mut rng).unwrap()).collect::<Vec<u32>>()
    };
    assert_eq!(sample(3), sample(3));
    let greedy = coop.act(&obs, 1, true, &mut Rng::seed_from_u64(0)).unwrap();
    assert_eq!(greedy, probs.chunks(3).map(categorical::argmax).collect::<Vec<_>>());
    assert!(coop.act(&obs, 2, false, &mut Rng::seed_from_u64(0)).is_err());
}

#[test]
fn replay_buffer_is_a_fifo_ring() {
    let (n, o, s) = (2, 2, 3);
    let mut buf = ReplayBuffer::new(3, n, o, s).unwrap();
    assert_eq!(ReplayBuffer::bytes_per_transition(3, 17, 153, 4), 1658);
    assert_eq!(ReplayBuffer::bytes_per_transition(3, 17, 153, 1), 434);
    for k in 0..5u16 {
        let x = f32::from(k);
        buf.push(&Transition {
            state: &[x; 3],
            obs: &[x, x, x + 0.5, x + 0.5],
            actions: &[u32::from(k % 4), 1],
            coop_reward: x,
            adv_reward: -x,
            next_state: &[x + 1.0; 3],
            next_obs: &[x; 4],
            done: k == 4,
            next_pos: &[[k, 1], [2, k]],
            env: k,
        })
        .unwrap();
    }
    assert_eq!(buf.len(), 3);
    assert_eq!(buf.value_width(), 1);
    assert!(buf.bytes() >= 3 * ReplayBuffer::bytes_per_transition(n, o, s, 1));
    // Slots hold transitions 3, 4, 2 (the oldest two were overwritten).
    let batch = buf.gather(&[0, 1, 2], RewardOf::Adversary);
    assert_eq!(batch.reward, vec![-3.0, -4.0, -2.0]);
    assert_eq!(batch.done, vec![0.0, 1.0, 0.0]);
    assert_eq!(batch.actions, vec![3, 0, 2, 1, 1, 1]);
    assert_eq!(batch.obs[..6], [3.0, 3.0, 4.0, 4.0, 2.0, 2.0]); // agent 0's rows first
    assert_eq!(batch.next_pos[3], [2, 3]); // agent 1, transition 3
    let sampled = buf.sample(64, RewardOf::Coop, &mut Rng::seed_from_u64(1)).unwrap();
    assert!(sampled.reward.iter().all(|r| [2.0, 3.0, 4.0].contains(r)));
    assert_eq!(sampled, buf.sample(64, RewardOf::Coop, &mut Rng::seed_from_u64(1)).unwrap());
}

#[test]
fn adam_and_the_target_update_leave_no_subnormal_value() {
    use super::adam::{Adam, flush_subnormal, track};
    let tiny = f32::MIN_POSITIVE / 8.0; // subnormal
    let values = [tiny, -tiny, 0.5, -0.25, 0.0, f32::NAN, f32::INFINITY];
    let flushed: Vec<f32> =
        flush_subnormal(&Tensor::new(&values, &candle_core::Device::Cpu).unwrap()).unwrap().to_vec1().unwrap();
    assert_eq!(&flushed[..5], &[0.0, 0.0, 0.5, -0.25, 0.0]);
    assert!(flushed[5].is_nan() && flushed[6] == f32::INFINITY, "non-finite values stay visible");

    // A weight on an input that is always zero: only the decay's gradient reaches it.
    let w = candle_core::Var::new(&[tiny, 0.5], &candle_core::Device::Cpu).unwrap();
    let target = candle_core::Var::new(&[tiny * 4.0, 0.5], &candle_core::Device::Cpu).unwrap();
    let mut adam = Adam::new(&[&w], 1e-3, 1e-8, 1e-3).unwrap();
    let zero = w.as_tensor().zeros_like().unwrap();
    for _ in 0..50 {
        adam.step(&[&w], std::slice::from_ref(&zero)).unwrap();
        track(&[&target], &[&w], 0.005).unwrap();
        for t in [w.as_tensor(), target.as_tensor()] {
            let v: Vec<f32> = t.to_vec1().unwrap();
            assert!(v.iter().all(|x| *x == 0.0 || x.abs() >= f32::MIN_POSITIVE), "{v:?}");
            assert!(v[1] > 0.4, "normal weights are stepped as before: {v:?}");
        }
    }
}

/// Adam's step and the soft update as candle ops, one op per term: what the fused passes replaced.
mod op_by_op {
    use candle_core::{Tensor, Var};

    use super::super::adam::flush_subnormal;

    pub struct Adam {
        pub t: i32,
        pub m: Vec<Tensor>,
        pub v: Vec<Tensor>,
    }

    pub fn step(s: &mut Adam, vars: &[&Var], grads: &[Tensor], lr: f64, eps: f64, wd: f64) {
        let (beta1, beta2) = (0.9f64, 0.999f64);
        s.t += 1;
        let bc1 = 1.0 - beta1.powi(s.t);
        let bc2 = 1.0 - beta2.powi(s.t);
        for (i, (var, g)) in vars.iter().zip(grads).enumerate() {
            let p = var.as_tensor();
            let g = if wd != 0.0 { (g + (p * wd).unwrap()).unwrap() } else { g.clone() };
            s.m[i] = flush_subnormal(&((&s.m[i] * beta1).unwrap() + (&g * (1.0 - beta1)).unwrap()).unwrap()).unwrap();
            s.v[i] = ((&s.v[i] * beta2).unwrap() + (g.sqr().unwrap() * (1.0 - beta2)).unwrap()).unwrap();
            let denom = ((s.v[i].sqrt().unwrap() / bc2.sqrt()).unwrap() + eps).unwrap();
            let new_p = (p - ((&s.m[i] / denom).unwrap() * (lr / bc1)).unwrap()).unwrap();
            var.set(&flush_subnormal(&new_p).unwrap()).unwrap();
        }
    }

    pub fn track(dest: &[&Var], src: &[&Var], tau: f64) {
        for (d, s) in dest.iter().zip(src) {
            let new = ((d.as_tensor() * (1.0 - tau)).unwrap() + (s.as_tensor() * tau).unwrap()).unwrap();
            d.set(&flush_subnormal(&new).unwrap()).unwrap();
        }
    }
}

#[test]
fn the_fused_adam_step_and_soft_update_equal_the_op_by_op_ones_bit_for_bit() {
    use rand::Rng as _;

    use super::adam::{Adam, track};
    let dev = candle_core::Device::Cpu;
    let mut rng = Rng::seed_from_u64(3);
    let tiny = f32::MIN_POSITIVE / 8.0;
    // Ordinary values, exact and signed zeros, subnormals, values near the flush threshold.
    let mut draw = |n: usize, scale: f32| -> Vec<f32> {
        (0..n)
            .map(|k| match k % 9 {
                0 => 0.0,
                1 => -0.0,
                2 => tiny,
                3 => -tiny * 3.0,
                4 => f32::MIN_POSITIVE * 1.5,
                _ => (rng.random::<f32>() - 0.5) * scale,
            })
            .collect()
    };
    let bits =
        |t: &Tensor| t.flatten_all().unwrap().to_vec1::<f32>().unwrap().iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    for wd in [0.0, 1e-3] {
        let shapes = [vec![7usize, 5], vec![1, 13], vec![4, 3, 2]];
        let make = |vals: Vec<Vec<f32>>| -> Vec<candle_core::Var> {
            shapes
                .iter()
                .zip(vals)
                .map(|(s, v)| candle_core::Var::from_tensor(&Tensor::from_vec(v, s.as_slice(), &dev).unwrap()).unwrap())
                .collect()
        };
        let init: Vec<Vec<f32>> = shapes.iter().map(|s| draw(s.iter().product(), 1.0)).collect();
        let (fused, reference) = (make(init.clone()), make(init));
        let (fused_refs, reference_refs): (Vec<_>, Vec<_>) = (fused.iter().collect(), reference.iter().collect());
        let mut adam = Adam::new(&fused_refs, 1e-3, 1e-8, wd).unwrap();
        let zeros: Vec<Tensor> = reference.iter().map(|v| v.as_tensor().zeros_like().unwrap()).collect();
        let mut old = op_by_op::Adam { t: 0, m: zeros.clone(), v: zeros };
        let target_init: Vec<Vec<f32>> = shapes.iter().map(|s| draw(s.iter().product(), 1.0)).collect();
        let (t_fused, t_reference) = (make(target_init.clone()), make(target_init));
        for _ in 0..30 {
            let grads: Vec<Tensor> = shapes
                .iter()
                .map(|s| Tensor::from_vec(draw(s.iter().product(), 0.1), s.as_slice(), &dev).unwrap())
                .collect();
            adam.step(&fused_refs, &grads).unwrap();
            op_by_op::step(&mut old, &reference_refs, &grads, 1e-3, 1e-8, wd);
            track(&t_fused.iter().collect::<Vec<_>>(), &fused_refs, 0.005).unwrap();
            op_by_op::track(&t_reference.iter().collect::<Vec<_>>(), &reference_refs, 0.005);
            for k in 0..shapes.len() {
                assert_eq!(bits(fused[k].as_tensor()), bits(reference[k].as_tensor()), "weights, decay {wd}");
                assert_eq!(bits(&adam.m[k]), bits(&old.m[k]), "first moments, decay {wd}");
                assert_eq!(bits(&adam.v[k]), bits(&old.v[k]), "second moments, decay {wd}");
                assert_eq!(bits(t_fused[k].as_tensor()), bits(t_reference[k].as_tensor()), "targets, decay {wd}");
            }
        }
    }
}

#[test]
fn imitation_pulls_the_policy_towards_the_labels_and_weight_zero_changes_nothing() {
    fn other(adv: &Team) -> Option<OtherTeam<'_>> {
        Some(OtherTeam { team: adv, head: 0 })
    }
    let cfg = tiny_cfg();
    let batch = random_batch(21);
    // Every row of both team agents labelled with action 2, but agent 1's last row unlabelled.
    let mut labels = vec![2u32; 2 * B];
    labels[2 * B - 1] = u32::MAX;
    let label_prob = |team: &Team| {
        let (o, a) = (coop_shape().obs_dim, coop_shape().n_actions);
        let mut sum = 0.0;
        for bb in 0..B {
            let obs: Vec<f32> = (0..2).flat_map(|t| batch.obs[(t * B + bb) * o..][..o].to_vec()).collect();
            let p = team.probs(&obs, 0).unwrap();
            sum += p[2] + p[a + 2];
        }
        sum
    };
    let (plain, adv) = teams(&cfg, 3);
    let before = label_prob(&plain);
    let update = |weight: f64, plain_update: bool| {
        let (mut coop, adv) = teams(&cfg, 3);
        let mut rng = Rng::seed_from_u64(8);
        let losses = if plain_update {
            coop.update(&batch, other(&adv), 0.0, 0, &mut rng).unwrap()
        } else {
            let im = Imitation { labels: &labels, weight };
            coop.update_imitating(&batch, other(&adv), 0, im, &mut rng).unwrap()
        };
        (coop, losses)
    };
    let (without, l0) = update(0.0, true);
    let (weight0, l1) = update(0.0, false);
    assert_eq!(l0, l1);
    assert_eq!(without.policy_tensors("p").len(), weight0.policy_tensors("p").len());
    for ((_, a), (_, b)) in without.policy_tensors("p").iter().zip(weight0.policy_tensors("p").iter()) {
        assert_eq!(v64(a), v64(b), "weight 0 is the plain update");
    }
    let (taught, l2) = update(50.0, false);
    assert!(l2.policy_loss > l0.policy_loss, "the imitation term is in the loss: {l2:?} {l0:?}");
    let (p_plain, p_taught) = (label_prob(&without), label_prob(&taught));
    assert!(p_taught > p_plain && p_taught > before, "p(label): {before} before, {p_plain} plain, {p_taught} taught");
    // A label list of the wrong length, or a negative weight, is refused before any change.
    let (mut coop, _) = teams(&cfg, 3);
    let short = Imitation { labels: &labels[..B], weight: 1.0 };
    let e = coop.update_imitating(&batch, other(&adv), 0, short, &mut Rng::seed_from_u64(8)).unwrap_err();
    assert!(e.to_string().contains("imitation"), "{e}");
    let negative = Imitation { labels: &labels, weight: -1.0 };
    assert!(coop.update_imitating(&batch, other(&adv), 0, negative, &mut Rng::seed_from_u64(8)).is_err());
}

#[test]
fn without_the_entropy_term_in_its_target_the_critic_loss_is_the_one_alpha_zero_gives() {
    let batch = random_batch(31);
    let draws = Draws::new(&coop_shape(), 1, B, &mut Rng::seed_from_u64(4));
    let loss = |cfg: &SacConfig| {
        let (coop, adv) = teams(cfg, 17);
        let (qf, _) = coop.critic_loss(&batch, Some(OtherTeam { team: &adv, head: 0 }), &draws).unwrap();
        v64(&qf)[0]
    };
    let with = loss(&SacConfig { alpha: 0.3, ..tiny_cfg() });
    let without = loss(&SacConfig { alpha: 0.3, critic_entropy: false, ..tiny_cfg() });
    let zero = loss(&SacConfig { alpha: 0.0, ..tiny_cfg() });
    assert_eq!(without, zero, "alpha enters the critic's loss only through the target's entropy term");
    assert_ne!(with, without);
}

#[test]
fn a_learned_alpha_falls_while_entropy_is_above_its_target_and_is_saved_with_the_learner() {
    let batch = random_batch(41);
    let cfg = SacConfig { alpha: 0.1, target_entropy: Some(0.5), ..tiny_cfg() };
    let (mut coop, adv) = teams(&cfg, 23);
    let mut rng = Rng::seed_from_u64(2);
    for _ in 0..5 {
        let losses = coop.update(&batch, Some(OtherTeam { team: &adv, head: 0 }), 0.0, 0, &mut rng).unwrap();
        // A fresh policy is near uniform: its entropy is above half of ln 3.
        assert!(losses.entropy > 0.5 * 3f64.ln(), "{losses:?}");
    }
    assert!(coop.alpha() < 0.1, "alpha fell: {}", coop.alpha());
    let state = coop.state_to_safetensors().unwrap();
    let (mut other, _) = teams(&cfg, 23);
    other.load_state_safetensors(&state).unwrap();
    assert_eq!(other.alpha().to_bits(), coop.alpha().to_bits(), "the learned alpha resumes bit for bit");
    let refused = SacConfig { alpha: 0.0, target_entropy: Some(0.5), ..tiny_cfg() }.validate().unwrap_err();
    assert!(refused.to_string().contains("target_entropy"), "{refused}");
    assert!(SacConfig { target_entropy: Some(1.5), ..tiny_cfg() }.validate().is_err());
}
